// Resolve pass: turns the accumulators of exactly the pixels refreshed this frame into
// display-ready RGBA8 in the persistent buffer, skipping those the primary pass finished.
// Never a full-screen pass.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>,
        @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    var b: vec2<u32>;
    if (!scheduled_block(linear_id(wid, nwg, lid), &b)) {
        return;
    }
    for (var k = 0u; k < frame.block.x * frame.block.y; k++) {
        var px: vec2<u32>;
        if (!block_pixel(b, k, &px)) {
            continue;
        }
        let i = px.y * frame.size.x + px.x;
        let r = atomicLoad(&accum[3u * i]);
        if (r == RESOLVED) {
            continue;
        }
        let c = vec3<f32>(f32(r),
                          f32(atomicLoad(&accum[3u * i + 1u])),
                          f32(atomicLoad(&accum[3u * i + 2u]))) / FIXED_SCALE;
        pixels[i] = encode(c);
    }
}
