// The per-pixel colour accumulator: three fixed-point channels at accum[3i .. 3i + 3]. The
// primary pass starts a pixel, each secondary ray adds to it, the resolve pass reads it out
// (FIXED_SCALE, FIXED_MAX and RESOLVED come from the Rust prelude).

fn to_fixed(c: f32) -> u32 {
    return trunc_u(clamp(c, 0.0, FIXED_MAX) * FIXED_SCALE + 0.5);
}

// A colour as the accumulator holds it: what the resolve pass would encode.
fn through_fixed(c: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(f32(to_fixed(c.r)), f32(to_fixed(c.g)), f32(to_fixed(c.b))) / FIXED_SCALE;
}

// Starts pixel i's sum with the primary ray's local colour.
fn accum_start(i: u32, c: vec3<f32>) {
    atomicStore(&accum[3u * i], to_fixed(c.r));
    atomicStore(&accum[3u * i + 1u], to_fixed(c.g));
    atomicStore(&accum[3u * i + 2u], to_fixed(c.b));
}

// Adds a secondary ray's weighted colour to pixel i.
fn accum_add(i: u32, c: vec3<f32>) {
    atomicAdd(&accum[3u * i], to_fixed(c.r));
    atomicAdd(&accum[3u * i + 1u], to_fixed(c.g));
    atomicAdd(&accum[3u * i + 2u], to_fixed(c.b));
}

// Marks pixel i finished by the primary pass: the resolve pass leaves it alone.
fn accum_mark_resolved(i: u32) {
    atomicStore(&accum[3u * i], RESOLVED);
}

// Pixel i's summed colour, or false where the primary pass already finished it.
fn accum_take(i: u32, out_c: ptr<function, vec3<f32>>) -> bool {
    let r = atomicLoad(&accum[3u * i]);
    if (r == RESOLVED) {
        return false;
    }
    *out_c = vec3<f32>(f32(r),
                       f32(atomicLoad(&accum[3u * i + 1u])),
                       f32(atomicLoad(&accum[3u * i + 2u]))) / FIXED_SCALE;
    return true;
}
