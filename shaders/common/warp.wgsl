// Reprojection by backward warping (after Bowles et al. 2012, "Iterative Image Warping"): a
// pixel c of this frame looks for the pixel q of the last frame whose recorded surface projects
// onto it now, iterating q <- q + (c - where q's surface is now) from a guess. The guesses come
// from a grid of points every WARP_TILE pixels, where the same iteration starts from no motion
// (reproject_seed); each tile then reads the seeds around it (reproject_tiles): where they saw
// one surface moving as one, its pixels start from the blend of its four corners; else (an edge,
// a fold, a disocclusion) from each distinct motion around it, keeping the nearest source that
// lands, as a z-test would (reproject_warp). Every answer is checked where it lands, so a guess
// only decides how fast, and whether, it is found.

// A source: the offset from the destination pixel's centre to the source pixel's centre, and
// to the point of the last frame that lands on it (to a fraction of a pixel where the motion is
// smooth), the source's index and surface record, its depth now, and how far from the
// destination's centre its own point lands (pixels, the larger axis).
struct Source {
    d: vec2<f32>,
    exact: vec2<f32>,
    index: u32,
    record: vec4<f32>,
    depth: f32,
    miss: f32,
}

// Points of the seed grid across and down: one per WARP_TILE pixels and one past the last tile.
fn grid_size() -> vec2<u32> {
    return tile_count() + vec2<u32>(1u);
}

fn tile_count() -> vec2<u32> {
    return (frame.size + vec2<u32>(WARP_TILE - 1u)) / WARP_TILE;
}

// The pixel of grid point g: every WARP_TILE pixels, the last one clamped into the image.
fn grid_pixel(g: vec2<u32>) -> vec2<u32> {
    return min(g * WARP_TILE, frame.size - vec2<u32>(1u));
}

// Seed g (reproject_seed): xy the offset from its point to where that surface was in the last
// frame, z its surface id (as bits), w its depth now (0: none found: a disocclusion, the screen
// edge, nothing recorded).
fn seed_index(g: vec2<u32>) -> u32 {
    return g.y * grid_size().x + g.x;
}

// Word k of tile t's record (reproject_tiles), after the seeds.
fn tile_word(t: vec2<u32>, k: u32) -> u32 {
    let gs = grid_size();
    return gs.x * gs.y + (t.y * tile_count().x + t.x) * WARP_TILE_WORDS + k;
}

// The last frame's pixel whose surface now lands within `tol` pixels (on each axis) of the
// point c, iterated from the guess c + guess until one lands within `stop` or `iters` times
// (the nearest landing seen wins); false where none lands within `tol` (a disocclusion, the
// screen edge, or a pixel that recorded no surface). Where the caller knows where the object
// of surface `known` is (`known_at`, object_now) its sources need not look it up.
fn find_source(c: vec2<f32>, guess: vec2<f32>, iters: u32, tol: f32, stop: f32,
               known: u32, known_at: vec4<f32>, out_s: ptr<function, Source>) -> bool {
    var d = guess;
    let size = vec2<f32>(frame.size);
    var found = false;
    for (var k = 0u; k < iters; k++) {
        let p = c + d;
        if (!(p.x >= 0.0 && p.y >= 0.0 && p.x < size.x && p.y < size.y)) {
            break;
        }
        let q = min(trunc_u2(p), frame.size - vec2<u32>(1u));
        let s = pixel_index(q);
        let r = prev_surface[s];
        let id = bitcast<u32>(r.w);
        if (id == SURF_NONE) {
            break;
        }
        var o = known_at;
        if (id != known) {
            o = object_now(id);
        }
        let v = surface_at(r, o);
        var f: vec3<f32>;
        if (!project_xy(v, &f)) {
            break;
        }
        let qc = vec2<f32>(q) + 0.5;
        let e = c - f.xy;
        // Locally the motion is a translation: the point that lands on c is about e from q's.
        let next = qc - c + e;
        let miss = max(abs(e.x), abs(e.y));
        if (miss <= tol && (!found || miss < (*out_s).miss)) {
            *out_s = Source(qc - c, next, s, r, f.z, miss);
            found = true;
        }
        if (miss <= stop) {
            break;
        }
        d = next;
    }
    return found;
}
