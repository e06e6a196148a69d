// Meshes through the device's own acceleration structure (Traversal::Hardware): one ray query
// per ray, its tree walked by the RT cores of a GPU that has them. The BLAS holds one box per
// triangle in BVH order (gpu/accel.rs says why boxes), so a candidate's primitive index is an
// index for bvh_tri(), tested with hit_triangle (mesh.wgsl). Replaces mesh_hardware_off.wgsl;
// the pass source then starts with `enable wgpu_ray_query;`.

const MESH_HARDWARE: bool = true;

@group(3) @binding(8) var mesh_tlas: acceleration_structure;

fn mesh_intersect_hardware(o: vec3<f32>, d: vec3<f32>, tmax: f32, any_hit: bool) -> MeshHit {
    var best = MeshHit(tmax, 0.0, 0.0, NO_PRIM, NO_PRIM);
    let r = mesh_ray(o, d);
    var rq: ray_query;
    rayQueryInitialize(&rq, mesh_tlas, RayDesc(RAY_FLAG_NONE, 0xffu, 0.0, tmax, o, d));
    // The hardware reports each box the ray enters; the exact test decides, with the tie rule
    // of the WGSL traversal, and the committed t then shortens the hardware's search.
    while (rayQueryProceed(&rq)) {
        let c = rayQueryGetCandidateIntersection(&rq);
        if (c.kind != RAY_QUERY_INTERSECTION_AABB) {
            continue;
        }
        let i = c.primitive_index;
        let tr = bvh_tri(i);
        let lim = select(tmax, best.t, best.tri != NO_PRIM);
        let h = hit_triangle(r, tr.v0, tr.v1, tr.v2, lim);
        // (A named t: naga 30 emits a swizzle used only by the ray-query call too late.)
        let t = h.x;
        if (better(t, tr.prim, tmax, best)) {
            best = MeshHit(t, h.y, h.z, i, tr.prim);
            rayQueryGenerateIntersection(&rq, t);
            if (any_hit) {
                rayQueryTerminate(&rq);
            }
        }
    }
    return best;
}
