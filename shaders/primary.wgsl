// Primary pass: one invocation per scheduled block (the foveal blocks and this frame's block of
// every cycle group), tracing the block's pixels in turn. Depth 0 writes display-ready colour directly; otherwise the local colour
// starts the pixel's accumulator and the resolve pass finishes it.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>,
        @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    mesh_lane = lid;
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
        let c = trace(frame.eye.xyz, camera_ray(px), vec3<f32>(1.0), 0u, i);
        if (MAX_DEPTH == 0u) {
            pixels[i] = encode(c);
        } else {
            atomicStore(&accum[3u * i], to_fixed(c.r));
            atomicStore(&accum[3u * i + 1u], to_fixed(c.g));
            atomicStore(&accum[3u * i + 2u], to_fixed(c.b));
        }
        last_refresh[i] = frame.frame;
    }
}
