// Backward warping, 3 of 3 (common/warp.wgsl): every pixel this frame does not trace takes the
// colour, age and surface of the last frame's pixel whose surface lands on it now, searched from
// its tile's record (reproject_tiles). A pixel no source lands on is a hole, which the primary
// pass traces this frame.

// A source covers a pixel when its point lands inside it.
fn cover() -> f32 {
    return 0.5 + WARP_TOL_SLACK;
}

// Tries the search from one candidate motion; keeps a covering source where it is the nearest
// so far (a z-test).
fn try_motion(c: vec2<f32>, guess: vec2<f32>, found: ptr<function, bool>,
              best: ptr<function, Source>) {
    var s: Source;
    let tol = cover();
    let none = vec4<f32>(0.0);
    if (find_source(c, guess, WARP_PIXEL_ITERATIONS, tol, tol, SURF_NONE, none, &s)
        && (!*found || s.depth < (*best).depth)) {
        *best = s;
        *found = true;
    }
}

// The source of the pixel centred at c in the tile whose record is a, b, m, o; false for a
// hole. `u` is where c lies between the tile's first corner and its last (0 to 1 on each axis).
fn warp_source(c: vec2<f32>, u: vec2<f32>, a: vec4<f32>, b: vec4<f32>, m: vec4<f32>,
               o: vec4<f32>, out_s: ptr<function, Source>) -> bool {
    if (m.x != 0.0) {
        // One surface moving as one. The search stops at a source that covers the pixel; where
        // the surface spread out none may, and the nearest landing within the tile's
        // tolerance fills it.
        let guess = mix(mix(a.xy, a.zw, u.x), mix(b.xy, b.zw, u.x), u.y);
        let id = bitcast<u32>(m.w);
        return find_source(c, guess, WARP_PIXEL_ITERATIONS, m.y, cover(), id, o, out_s);
    }
    // Something else may land here: each distinct motion around the tile is tried, and of the
    // sources that cover the pixel the nearest shows. A pixel none covers is traced: which
    // surface shows there would be a guess (an edge, a disocclusion).
    let n = trunc_u(m.z);
    var found = false;
    if (n > 0u) {
        try_motion(c, a.xy, &found, out_s);
    }
    if (n > 1u) {
        try_motion(c, a.zw, &found, out_s);
    }
    if (n > 2u) {
        try_motion(c, b.xy, &found, out_s);
    }
    if (n > 3u) {
        try_motion(c, b.zw, &found, out_s);
    }
    return found;
}

// An invocation takes one column of a tile, its WARP_TILE pixels top to bottom, and the
// invocations of a tile are consecutive: the lanes of a SIMD group then share a tile, and so
// its record and its path (a CPU backend runs a branch any lane takes for every lane).
@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>,
        @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let inv = linear_id(wid, nwg, lid);
    let tc = tile_count();
    let ti = inv / WARP_TILE;
    if (ti >= tc.x * tc.y) {
        return;
    }
    let ty = div_u(ti, tc.x);
    let t = vec2<u32>(ti - ty * tc.x, ty);
    let x = t.x * WARP_TILE + inv % WARP_TILE;
    if (x >= frame.size.x) {
        return;
    }
    let w = tile_word(t, 0u);
    let a = warp_data[w];
    let b = warp_data[w + 1u];
    let m = warp_data[w + 2u];
    let o = warp_data[w + 3u];
    let origin = vec2<f32>(grid_pixel(t));
    let extent = max(vec2<f32>(grid_pixel(t + vec2<u32>(1u))) - origin, vec2<f32>(1.0));
    let first = pixel_index(vec2<u32>(x, t.y * WARP_TILE));
    var acc = Score(0u, 0u);
    var filled = 0u;
    // The column's holes, bit k for its pixel k (see reproject_gather).
    var found = 0u;
    // The source of the pixel above this one, if it took one.
    var above = 0xFFFFFFFFu;
    for (var k = 0u; k < WARP_TILE; k++) {
        let px = vec2<u32>(x, t.y * WARP_TILE + k);
        if (px.y >= frame.size.y) {
            break;
        }
        let prev_above = above;
        above = 0xFFFFFFFFu;
        if (traced_now(px)) {
            continue;
        }
        let i = first + k * frame.size.x;
        let u = clamp((vec2<f32>(px) - origin) / extent, vec2<f32>(0.0), vec2<f32>(1.0));
        var s: Source;
        if (!warp_source(vec2<f32>(px) + 0.5, u, a, b, m, o, &s)) {
            score(px, HOLE_SCORE, &acc);
            found |= 1u << k;
            continue;
        }
        pixels[i] = prev_pixels[s.index];
        last_refresh[i] = prev_last[s.index];
        surface[i] = s.record;
        above = s.index;
        if (s.index == prev_above) {
            // A surface spread out: the pixel repeats the source of the one above it.
            filled += 1u;
            score(px, GAP_SCORE, &acc);
        } else {
            score(px, min(trunc_u(max(abs(s.d.x), abs(s.d.y))), MOTION_SCORE_CAP), &acc);
        }
    }
    flush_score(&acc);
    end_span(first, frame.size.x, found, filled);
}
