// Primary pass: one invocation per scheduled block (the foveal blocks and this frame's block of
// every cycle group), tracing the block's pixels in turn. A pixel that queued no secondary ray
// (every pixel at depth 0) gets its display-ready colour here; otherwise the local colour starts
// the pixel's accumulator and the resolve pass finishes it.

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
        queued_ray = false;
        let c = trace(frame.eye.xyz, camera_ray(px), vec3<f32>(1.0), 0u, i);
        if (MAX_DEPTH == 0u) {
            pixels[i] = encode(c);
        } else if (!queued_ray) {
            // Nothing will add to this pixel (most pixels of a Whitted frame): finish it here,
            // through the fixed point so it is byte for byte what resolve would write.
            pixels[i] = encode(through_fixed(c));
            atomicStore(&accum[3u * i], RESOLVED);
        } else {
            atomicStore(&accum[3u * i], to_fixed(c.r));
            atomicStore(&accum[3u * i + 1u], to_fixed(c.g));
            atomicStore(&accum[3u * i + 2u], to_fixed(c.b));
        }
        last_refresh[i] = frame.frame;
    }
}
