// Reprojection's own bindings and its scatter (reproject_scatter, or reproject_depth then
// reproject_claim where the device has no 64-bit atomics; then reproject_gather).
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

// The first pixel of this invocation's span.
fn span_start(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return linear_id(wid, nwg, lid) * REPROJECT_SPAN;
}

fn pixel_count() -> u32 {
    return frame.size.x * frame.size.y;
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
