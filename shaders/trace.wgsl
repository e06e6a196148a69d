// Ray queries (`rrm.trace`): one invocation per ray, closest hit against the mesh's BVH.
// Directions need not be unit length: they are normalised here and t is scaled back.

struct QueryRay {
    o: vec3<f32>,
    tmax: f32,        // along the given direction, as the caller measures t
    d: vec3<f32>,
    _pad: u32,
}

struct QueryHit {
    t: f32,           // along the given direction; -1 for a miss (the host turns it into inf)
    prim: u32,        // face index, NO_PRIM for a miss
    u: f32,           // barycentric weight of v1
    v: f32,           // barycentric weight of v2
}

struct Query {
    count: u32,       // rays in this batch
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<storage, read> q_rays: array<QueryRay>;
@group(0) @binding(1) var<storage, read_write> q_hits: array<QueryHit>;
@group(0) @binding(2) var<uniform> query: Query;

// Workgroups take the rays interleaved (linear_id, shaders/common/dispatch.wgsl): a driver that
// gives each CPU thread a contiguous range of workgroups then gives every thread the same mix of
// rays that hit and rays that miss.
@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>,
        @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    mesh_lane = lid;
    let i = linear_id(wid, nwg, lid);
    if (MESH_PACKET) {
        trace_packet(i * PACKET_RAYS);
        return;
    }
    if (i >= query.count) {
        return;
    }
    let r = q_rays[i];
    let len = length(r.d);
    let h = mesh_intersect(r.o, r.d / len, r.tmax * len, false);
    if (h.tri == NO_PRIM) {
        q_hits[i] = QueryHit(-1.0, NO_PRIM, 0.0, 0.0);
    } else {
        q_hits[i] = QueryHit(h.t / len, h.prim, h.u, h.v);
    }
}

// With packets (Traversal::Packet), invocation k traces rays PACKET_RAYS k .. PACKET_RAYS k + 3
// together: the caller's neighbouring rays (`rrm.trace(coherent=True)`).
fn trace_packet(first: u32) {
    if (first >= query.count) {
        return;
    }
    var rays: array<MeshRay, 4>;
    var tmax = vec4<f32>(0.0);
    var len = vec4<f32>(1.0);
    var used = vec4<bool>(false);
    for (var k = 0u; k < PACKET_RAYS; k++) {
        let i = first + k;
        if (i < query.count) {
            let r = q_rays[i];
            len[k] = length(r.d);
            rays[k] = mesh_ray(r.o, r.d / len[k]);
            tmax[k] = r.tmax * len[k];
            used[k] = true;
        }
    }
    var hits = mesh_intersect_packet(&rays, tmax, used, false);
    for (var k = 0u; k < PACKET_RAYS; k++) {
        let i = first + k;
        if (i < query.count) {
            let h = hits[k];
            if (h.tri == NO_PRIM) {
                q_hits[i] = QueryHit(-1.0, NO_PRIM, 0.0, 0.0);
            } else {
                q_hits[i] = QueryHit(h.t / len[k], h.prim, h.u, h.v);
            }
        }
    }
}
