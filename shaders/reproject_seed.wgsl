// Backward warping, 1 of 3 (common/warp.wgsl): for each point of the grid every WARP_TILE pixels,
// where the surface it shows now was in the last frame, iterated from no motion (seed_index).

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>,
        @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let g = linear_id(wid, nwg, lid);
    let gs = grid_size();
    if (g >= gs.x * gs.y) {
        return;
    }
    let gy = div_u(g, gs.x);
    let c = vec2<f32>(grid_pixel(vec2<u32>(g - gy * gs.x, gy))) + 0.5;
    var s: Source;
    // A seed is a guess: it need not be the nearest source, only near one.
    let tol = WARP_SEED_TOL;
    let none = vec4<f32>(0.0);
    if (find_source(c, vec2<f32>(0.0), WARP_SEED_ITERATIONS, tol, tol, SURF_NONE, none, &s)) {
        warp_data[g] = vec4<f32>(s.exact, s.record.w, s.depth);
    } else {
        warp_data[g] = vec4<f32>(0.0);
    }
}
