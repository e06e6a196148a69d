// Reprojection's own bindings and what its passes share: the backward warp (reproject_seed,
// reproject_tiles, reproject_warp; common/warp.wgsl) or the reference scatter
// (reproject_scatter, or reproject_depth then reproject_claim where the device has no 64-bit
// atomics; then reproject_gather).
// Frames alternate between two persistent targets: group 1 is the one this frame writes, group 3
// the one the last frame wrote. Each pass takes REPROJECT_SPAN consecutive pixels per invocation
// (CPU backends pay a fixed cost per invocation).

@group(3) @binding(0) var<storage, read> prev_pixels: array<u32>;
@group(3) @binding(1) var<storage, read> prev_last: array<u32>;
@group(3) @binding(2) var<storage, read> prev_surface: array<vec4<f32>>;
// Landing (the pass files declare it, atomic for the scatter, plain for the gather): per pixel
// [2i] 1 + the source pixel that won (0: none), [2i + 1] the nearest depth that lands there as
// ~bits (so the nearest is the largest and 0 is none): the low and high words of one u64 for
// reproject_scatter. Cleared to 0 before each frame.
// The primary and resolve passes' indirect arguments: the host writes the scheduled units'
// workgroups, the gather pass adds the holes'.
@group(3) @binding(4) var<storage, read_write> hole_args: array<atomic<u32>, 3>;
// Adaptive refresh's score per cycle group (schedule/adaptive.rs), cleared before each frame.
@group(3) @binding(5) var<storage, read_write> group_score: array<atomic<u32>>;
// The warp's seeds, one per grid point, then its tiles, WARP_TILE_WORDS vec4 each
// (common/warp.wgsl).
@group(3) @binding(6) var<storage, read_write> warp_data: array<vec4<f32>>;

// The first pixel of this invocation's span.
fn span_start(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return linear_id(wid, nwg, lid) * REPROJECT_SPAN;
}

fn pixel_count() -> u32 {
    return frame.size.x * frame.size.y;
}

// Moves p to the next pixel in memory, walking a span without a division per pixel; false
// where that starts a new row.
fn next_in_row(p: ptr<function, vec2<u32>>) -> bool {
    (*p).x += 1u;
    if ((*p).x == frame.size.x) {
        *p = vec2<u32>(0u, (*p).y + 1u);
        return false;
    }
    return true;
}

// Where the last frame's pixel s lands now, and its depth as orderable bits: positive f32 bits
// order as u32, inverted so the nearest is the largest. False where it shows nothing recorded,
// leaves the image or goes behind the eye. One that lands on a pixel this frame traces still
// lands there: the gather ignores it, but it tells a gap next to it from a disocclusion.
fn landing_of(s: u32, out_q: ptr<function, u32>, out_bits: ptr<function, u32>) -> bool {
    var v: vec4<f32>;
    if (!surface_now(prev_surface[s], &v)) {
        return false;
    }
    var q: vec2<u32>;
    var depth: f32;
    if (!project(v, &q, &depth)) {
        return false;
    }
    *out_q = pixel_index(q);
    *out_bits = ~bitcast<u32>(depth);
    return true;
}

// The counters, the hole list and the groups' scores are shared by every invocation, and an
// atomic on one address from every lane is slow (on lavapipe it serialises the cores): each
// invocation sums its span's and adds once.

// A run of score for one cycle group: consecutive pixels of a span mostly share their group.
struct Score {
    group: u32,
    sum: u32,
}

fn flush_score(acc: ptr<function, Score>) {
    if ((*acc).sum != 0u) {
        atomicAdd(&group_score[(*acc).group], (*acc).sum);
    }
    (*acc).sum = 0u;
}

// Adds w to pixel p's cycle group's score (adaptive refresh only), through the run in acc.
fn score(p: vec2<u32>, w: u32, acc: ptr<function, Score>) {
    if (frame.scored == 0u) {
        return;
    }
    let b = vec2<u32>(div_u(p.x, frame.block.x), div_u(p.y, frame.block.y));
    let g = vec2<u32>(div_u(b.x, frame.group.x), div_u(b.y, frame.group.y));
    let gi = g.y * frame.groups.x + g.x;
    if (gi != (*acc).group) {
        flush_score(acc);
        (*acc).group = gi;
    }
    (*acc).sum += w;
}

// Adds a span's counts once: `filled` gaps, and its holes (bit k: pixel first + k * stride) to
// the hole list, growing the primary and resolve passes' dispatch by SPREAD workgroups of hole
// units for every SPREAD * WG * block_pixels() holes.
fn end_span(first: u32, stride: u32, holes_found: u32, filled: u32) {
    if (filled != 0u) {
        atomicAdd(&control.filled, filled);
    }
    if (holes_found == 0u) {
        return;
    }
    var found = holes_found;
    let per_spread = SPREAD * WG * block_pixels();
    let found_n = countOneBits(found);
    let j = atomicAdd(&control.holes, found_n);
    for (var h = 0u; h < found_n; h++) {
        let k = firstTrailingBit(found);
        found &= found - 1u;
        let hp = pixel_at(first + k * stride);
        holes[j + h] = hp.x | (hp.y << 16u);
    }
    // SPREAD more workgroups of hole units for every multiple of per_spread in [j, j + found_n).
    let grown = (j + found_n + per_spread - 1u) / per_spread - (j + per_spread - 1u) / per_spread;
    if (grown != 0u) {
        atomicAdd(&hole_args[0], SPREAD * grown);
    }
}
