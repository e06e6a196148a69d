// Backward warping, 2 of 3 (common/warp.wgsl): what each tile's pixels start their search from,
// from the 4 x 4 seeds around it (its corners and the ring beyond them). Where all sixteen saw
// one surface, moving as one, its pixels blend its corners' motions; else something else may
// land there (an edge that moved in, a fold, a disocclusion), and its pixels try each distinct
// motion around it, the nearest first. The record (tile_word):
//   [0] xy, zw: the corners' motions (00, 10), or candidates 0 and 1
//   [1] xy, zw: the corners' motions (01, 11), or candidates 2 and 3
//   [2] x 1 for one motion (0: candidates), y the tolerance, z how many candidates, w the one
//       surface's id (as bits)
//   [3] where that surface's object is now (object_now), so the tile's pixels need not look
//       it up each

// The seed at grid point g + (dx, dy), clamped to the grid.
fn seed_near(g: vec2<u32>, dx: i32, dy: i32) -> vec4<f32> {
    let gs = vec2<i32>(grid_size());
    let p = clamp(vec2<i32>(g) + vec2<i32>(dx, dy), vec2<i32>(0), gs - vec2<i32>(1));
    return warp_data[seed_index(vec2<u32>(p))];
}

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>,
        @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let ti = linear_id(wid, nwg, lid);
    let tc = tile_count();
    if (ti >= tc.x * tc.y) {
        return;
    }
    let ty = div_u(ti, tc.x);
    let t = vec2<u32>(ti - ty * tc.x, ty);
    let s00 = seed_near(t, 0, 0);
    let s10 = seed_near(t, 1, 0);
    let s01 = seed_near(t, 0, 1);
    let s11 = seed_near(t, 1, 1);
    // Ids compare as bits: as floats they are denormals, which a CPU backend may flush.
    let id = bitcast<u32>(s00.z);
    var one = true;
    var lo = s00.xy;
    var hi = s00.xy;
    for (var j = 0u; j < 16u; j++) {
        let s = seed_near(t, i32(j % 4u) - 1, i32(j / 4u) - 1);
        one = one && s.w > 0.0 && bitcast<u32>(s.z) == id;
        lo = min(lo, s.xy);
        hi = max(hi, s.xy);
    }
    // A sphere, a plane or the sky cannot cover itself: seen all around the tile, it is one
    // smooth motion over it. A mesh can (an ear in front of the head): its seeds must also
    // move alike.
    one = one && (id != SURF_STATIC || max(hi.x - lo.x, hi.y - lo.y) <= WARP_EDGE_SPREAD);
    var spread = 1.0;
    if (min(min(s00.w, s10.w), min(s01.w, s11.w)) > 0.0) {
        // Source pixels per destination pixel along each axis: below one a surface spread out,
        // and the source nearest a pixel lands up to half the spread from its centre.
        let origin = vec2<f32>(grid_pixel(t));
        let extent = max(vec2<f32>(grid_pixel(t + vec2<u32>(1u))) - origin, vec2<f32>(1.0));
        let jx = 1.0 + min(s10.x - s00.x, s11.x - s01.x) / extent.x;
        let jy = 1.0 + min(s01.y - s00.y, s11.y - s10.y) / extent.y;
        spread = clamp(1.0 / max(min(jx, jy), 1e-3), 1.0, WARP_MAX_SPREAD);
    }
    let tol = 0.5 * spread + WARP_JITTER + WARP_TOL_SLACK;
    let w = tile_word(t, 0u);
    if (one) {
        warp_data[w] = vec4<f32>(s00.xy, s10.xy);
        warp_data[w + 1u] = vec4<f32>(s01.xy, s11.xy);
        warp_data[w + 2u] = vec4<f32>(1.0, tol, 0.0, s00.z);
        warp_data[w + 3u] = object_now(id);
        return;
    }
    // Up to WARP_CANDIDATES distinct motions, nearest first: each round takes the nearest seed
    // beyond the last one taken whose motion is not within a pixel of one taken already.
    var c = array<vec2<f32>, WARP_CANDIDATES>();
    var n = 0u;
    var after = 0.0;
    for (var round = 0u; round < WARP_CANDIDATES; round++) {
        var best = vec4<f32>(0.0);
        for (var j = 0u; j < 16u; j++) {
            let s = seed_near(t, i32(j % 4u) - 1, i32(j / 4u) - 1);
            var taken = false;
            for (var k = 0u; k < n; k++) {
                taken = taken || all(abs(s.xy - c[k]) < vec2<f32>(1.0));
            }
            if (s.w > after && !taken && (best.w == 0.0 || s.w < best.w)) {
                best = s;
            }
        }
        if (best.w == 0.0) {
            break;
        }
        c[n] = best.xy;
        n += 1u;
        after = best.w;
    }
    warp_data[w] = vec4<f32>(c[0], c[1]);
    warp_data[w + 1u] = vec4<f32>(c[2], c[3]);
    warp_data[w + 2u] = vec4<f32>(0.0, tol, f32(n), 0.0);
}
