// Primary pass: one invocation per scheduled work unit (the foveal blocks, this frame's block
// of every cycle group, and with reprojection the holes it left), tracing the unit's pixels in
// turn. A pixel that queued no secondary ray (every pixel at depth 0) gets its display-ready
// colour here (a degraded peripheral sample in the compact target); otherwise the local colour starts the pixel's accumulator and the resolve pass
// finishes it.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>,
        @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    mesh_lane = lid;
    var u: WorkUnit;
    if (!scheduled_unit(linear_id(wid, nwg, lid), &u)) {
        return;
    }
    if (MESH_PACKET && HAS_MESH) {
        // Four pixels at a time, each named by a constant: no private array is indexed by a
        // variable (on lavapipe such an index is a loop over the SIMD lanes).
        for (var k = 0u; k < block_pixels(); k += PACKET_RAYS) {
            let q = packet_pixels(u, k);
            if (q.used.x) {
                shade_pixel(u, k, q.p0, q.h0, 0u);
            }
            if (q.used.y) {
                shade_pixel(u, k + 1u, q.p1, q.h1, 1u);
            }
            if (q.used.z) {
                shade_pixel(u, k + 2u, q.p2, q.h2, 2u);
            }
            if (q.used.w) {
                shade_pixel(u, k + 3u, q.p3, q.h3, 3u);
            }
        }
        return;
    }
    for (var k = 0u; k < block_pixels(); k++) {
        var px: vec2<u32>;
        if (unit_pixel(u, k, &px)) {
            shade_pixel(u, k, px, closest_hit(frame.eye.xyz, camera_ray(px)), NO_PRIM);
        }
    }
}

// Pixel k of the unit at px, whose camera ray's closest hit is h; `slot` is its place in its
// packet (shadow_hits), NO_PRIM without one. (The camera ray is recomputed where it is needed
// and the packets' answers wait in private variables: carrying the ray in Quad, or handing the
// answers on as values, each measured slower: 137 -> 141-143 ms for the bunny's full refresh.)
fn shade_pixel(u: WorkUnit, k: u32, px: vec2<u32>, h: Hit, slot: u32) {
    let i = pixel_index(px);
    queued_ray = false;
    shadow_slot = select(NO_PRIM, slot, MESH_SHADOW_PACKET);
    let c = trace_hit(frame.eye.xyz, camera_ray(px), h, vec3<f32>(1.0), 0u, i);
    shadow_slot = NO_PRIM;
    if (MAX_DEPTH == 0u) {
        store_colour(u, k, i, encode(c));
    } else if (!queued_ray) {
        // Nothing will add to this pixel (most pixels of a Whitted frame): finish it here,
        // through the fixed point so it is byte for byte what resolve would write.
        store_colour(u, k, i, encode(through_fixed(c)));
        accum_mark_resolved(i);
    } else {
        accum_start(i, c);
    }
    last_refresh[i] = frame.frame;
    if (frame.reproject != 0u) {
        surface[i] = primary_surface;
    }
}

// Four pixels of a unit: which exist, where, and their camera rays' closest hits.
struct Quad {
    used: vec4<bool>,
    p0: vec2<u32>,
    p1: vec2<u32>,
    p2: vec2<u32>,
    p3: vec2<u32>,
    h0: Hit,
    h1: Hit,
    h2: Hit,
    h3: Hit,
}

fn quad_pixel(u: WorkUnit, k: u32, px: ptr<function, vec2<u32>>) -> bool {
    return k < block_pixels() && unit_pixel(u, k, px);
}

// The camera ray's closest hit through pixel px, its mesh part from packet slot `slot`.
fn quad_hit(px: vec2<u32>, slot: u32) -> Hit {
    packet_slot = slot;
    return closest_hit(frame.eye.xyz, camera_ray(px));
}

// The shadow ray of a camera ray's hit h through px (light_ray, as shade_local traces it).
fn quad_light(px: vec2<u32>, h: Hit) -> LightRay {
    let d = camera_ray(px);
    return light_ray(hit_point(frame.eye.xyz, d, h), facing_normal(d, h));
}

// With packets (Traversal::Packet): the camera rays of the unit's pixels k0 .. k0 + 3 walk the
// mesh together (neighbours in a block's row, or in the hole list), closest_hit taking each
// pixel's mesh hit from packet_hits; then, with MESH_SHADOW_PACKET, the shadow rays of those
// that face the light walk it together too (neighbouring points, one light), and
// shadow_transmittance takes each pixel's answer from shadow_hits. A missing pixel's slot
// traces pixel (0, 0), unused.
fn packet_pixels(u: WorkUnit, k0: u32) -> Quad {
    var q: Quad;
    // (Local variables for the pixels: naga 30's SPIR-V writer fails on pointers to a field.)
    var p0: vec2<u32>;
    var p1: vec2<u32>;
    var p2: vec2<u32>;
    var p3: vec2<u32>;
    q.used = vec4<bool>(quad_pixel(u, k0, &p0), quad_pixel(u, k0 + 1u, &p1),
                        quad_pixel(u, k0 + 2u, &p2), quad_pixel(u, k0 + 3u, &p3));
    q.p0 = p0;
    q.p1 = p1;
    q.p2 = p2;
    q.p3 = p3;
    let eye = frame.eye.xyz;
    var rays = array<MeshRay, 4>(mesh_ray(eye, camera_ray(q.p0)), mesh_ray(eye, camera_ray(q.p1)),
                                 mesh_ray(eye, camera_ray(q.p2)), mesh_ray(eye, camera_ray(q.p3)));
    packet_hits = mesh_intersect_packet(&rays, vec4<f32>(BIG), q.used, false);
    q.h0 = quad_hit(q.p0, 0u);
    q.h1 = quad_hit(q.p1, 1u);
    q.h2 = quad_hit(q.p2, 2u);
    q.h3 = quad_hit(q.p3, 3u);
    if (MESH_SHADOW_PACKET) {
        let l0 = quad_light(q.p0, q.h0);
        let l1 = quad_light(q.p1, q.h1);
        let l2 = quad_light(q.p2, q.h2);
        let l3 = quad_light(q.p3, q.h3);
        let lit = q.used & vec4<bool>(q.h0.hit, q.h1.hit, q.h2.hit, q.h3.hit)
            & (vec4<f32>(l0.ndl, l1.ndl, l2.ndl, l3.ndl) > vec4<f32>(0.0));
        rays = array<MeshRay, 4>(mesh_ray(l0.o, l0.l), mesh_ray(l1.o, l1.l),
                                 mesh_ray(l2.o, l2.l), mesh_ray(l3.o, l3.l));
        let s = mesh_intersect_packet(&rays, vec4<f32>(l0.dist, l1.dist, l2.dist, l3.dist), lit, true);
        shadow_hits = vec4<u32>(s[0].tri, s[1].tri, s[2].tri, s[3].tri);
    }
    return q;
}
