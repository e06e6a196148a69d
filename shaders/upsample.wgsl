// Upsample pass of the spatial-degradation baseline (frame.mode 1), after the frame's traced
// pixels are final: fills every peripheral pixel that was not traced from the samples, one per
// gw x gh cell at offset frame.cell (clamped into the image). It reads only sample pixels and
// writes only the others, so it never reads what it writes. Blur (frame.upsample 1) is a tent
// filter: bilinear weights between the four nearest samples, on the display-encoded values.
// One invocation per pixel block over the whole image: this full-screen pass every frame is the
// post-processing cost of spatial degradation that RRM avoids (the paper's Fig. 8).

fn sample_x(c: u32) -> u32 {
    return min(c * frame.group.x + frame.cell.x, frame.size.x - 1u);
}

fn sample_y(c: u32) -> u32 {
    return min(c * frame.group.y + frame.cell.y, frame.size.y - 1u);
}

fn texel(x: u32, y: u32) -> vec4<f32> {
    return unpack4x8unorm(pixels[pixel_index(vec2<u32>(x, y))]);
}

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>,
        @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let inv = linear_id(wid, nwg, lid);
    if (inv >= frame.blocks.x * frame.blocks.y) {
        return;
    }
    let by = div_u(inv, frame.blocks.x);
    let b = vec2<u32>(inv - by * frame.blocks.x, by);
    if (in_fovea_block(vec2<i32>(b))) {
        return;  // a foveal block: traced at full resolution this frame
    }
    let cells = vec2<u32>(div_u(frame.size.x + frame.group.x - 1u, frame.group.x),
                          div_u(frame.size.y + frame.group.y - 1u, frame.group.y));
    for (var k = 0u; k < block_pixels(); k++) {
        var p: vec2<u32>;
        if (!block_pixel(b, k, &p)) {
            continue;
        }
        let c = vec2<u32>(div_u(p.x, frame.group.x), div_u(p.y, frame.group.y));
        let s = vec2<u32>(sample_x(c.x), sample_y(c.y));
        if (all(p == s)) {
            continue;  // the sample itself
        }
        var v: vec4<f32>;
        if (frame.upsample == 0u) {
            v = texel(s.x, s.y);
        } else {
            // The sample at or left of (above) p, and the next one; p's weight between them.
            var c0 = c;
            if (p.x < s.x && c.x > 0u) {
                c0.x = c.x - 1u;
            }
            if (p.y < s.y && c.y > 0u) {
                c0.y = c.y - 1u;
            }
            let c1 = min(c0 + vec2<u32>(1u), cells - vec2<u32>(1u));
            let x0 = sample_x(c0.x);
            let x1 = sample_x(c1.x);
            let y0 = sample_y(c0.y);
            let y1 = sample_y(c1.y);
            var t = vec2<f32>(0.0);
            if (x1 > x0) {
                t.x = clamp((f32(p.x) - f32(x0)) / f32(x1 - x0), 0.0, 1.0);
            }
            if (y1 > y0) {
                t.y = clamp((f32(p.y) - f32(y0)) / f32(y1 - y0), 0.0, 1.0);
            }
            let top = mix(texel(x0, y0), texel(x1, y0), t.x);
            let bottom = mix(texel(x0, y1), texel(x1, y1), t.x);
            v = mix(top, bottom, t.y);
        }
        pixels[pixel_index(p)] = pack4x8unorm(v);
    }
}
