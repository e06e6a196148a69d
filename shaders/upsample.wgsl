// Upsample pass of the spatial-degradation baseline (frame.mode 1): fills every peripheral pixel
// of the persistent buffer from the compact target of samples, one per gw x gh cell taken at
// offset frame.cell of the cell (clamped into the image). It runs where the image is wanted
// (`step()` with readback, `Renderer::compose` for a window), not in every frame: a frame of the
// baseline is its rays, as a frame of RRM is, and a compositor would fold this into the draw
// that shows the image. A sample the fovea traced is read from the fovea, which has it fresh.
// Blur (frame.upsample 1) is a tent filter: bilinear weights between the four nearest samples,
// on the display-encoded values.
//
// One invocation per cell, adjacent cells adjacent in the dispatch: it reads its own sample and
// (for blur) the eight around it once, then writes the cell's pixels, skipping those in the
// fovea (traced this frame).

fn sample_x(c: u32) -> u32 {
    return min(c * frame.group.x + frame.cell.x, frame.size.x - 1u);
}

fn sample_y(c: u32) -> u32 {
    return min(c * frame.group.y + frame.cell.y, frame.size.y - 1u);
}

// The sample of cell c, which lies at pixel s.
fn sample_rgba(c: vec2<u32>, s: vec2<u32>) -> u32 {
    if (in_fovea_px(s)) {
        return pixels[pixel_index(s)];
    }
    return samples[c.y * frame.cells.x + c.x];
}

// The weight of the far sample for coordinate p between samples at a and b (0 when they meet).
fn tent(p: u32, a: u32, b: u32) -> f32 {
    if (b > a) {
        return clamp((f32(p) - f32(a)) / f32(b - a), 0.0, 1.0);
    }
    return 0.0;
}

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>,
        @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let inv = linear_id(wid, nwg, lid);
    let cells = frame.cells;
    if (inv >= cells.x * cells.y) {
        return;
    }
    let cy = div_u(inv, cells.x);
    let c = vec2<u32>(inv - cy * cells.x, cy);
    let p0 = c * frame.group;
    let p1 = min(p0 + frame.group, frame.size);
    // The foveal rectangle in pixels (block-aligned); a cell wholly inside it has nothing to do.
    let f0 = frame.fovea_origin * vec2<i32>(frame.block);
    let f1 = f0 + vec2<i32>(frame.fovea_size * frame.block);
    if (all(vec2<i32>(p0) >= f0) && all(vec2<i32>(p1) <= f1)) {
        return;
    }
    let s = vec2<u32>(sample_x(c.x), sample_y(c.y));
    // Blur's samples: the cell's own and its neighbours', clamped at the image's edge cells.
    let lo = vec2<u32>(max(c, vec2<u32>(1u)) - vec2<u32>(1u));
    let hi = min(c + vec2<u32>(1u), cells - vec2<u32>(1u));
    let xs = vec3<u32>(sample_x(lo.x), s.x, sample_x(hi.x));
    let ys = vec3<u32>(sample_y(lo.y), s.y, sample_y(hi.y));
    var cs = array<vec2<u32>, 3>(lo, c, hi);
    var near: array<array<vec4<f32>, 3>, 3>;  // [row][column]
    if (frame.upsample != 0u) {
        for (var j = 0u; j < 3u; j++) {
            for (var i = 0u; i < 3u; i++) {
                let n = vec2<u32>(cs[i].x, cs[j].y);
                near[j][i] = unpack4x8unorm(sample_rgba(n, vec2<u32>(xs[i], ys[j])));
            }
        }
    }
    let own = sample_rgba(c, s);
    for (var y = p0.y; y < p1.y; y++) {
        // Rows above the sample lie between the row of samples above and this one (unless
        // this is the top cell); the others between this one and the next.
        let up = y < s.y && c.y > 0u;
        let ty = select(tent(y, s.y, ys.z), tent(y, ys.x, s.y), up);
        let j0 = select(1u, 0u, up);
        for (var x = p0.x; x < p1.x; x++) {
            let p = vec2<u32>(x, y);
            if (all(vec2<i32>(p) >= f0) && all(vec2<i32>(p) < f1)) {
                continue;  // a foveal pixel (traced this frame)
            }
            if (frame.upsample == 0u) {
                pixels[pixel_index(p)] = own;
                continue;
            }
            let left = x < s.x && c.x > 0u;
            let tx = select(tent(x, s.x, xs.z), tent(x, xs.x, s.x), left);
            let i0 = select(1u, 0u, left);
            let top = mix(near[j0][i0], near[j0][i0 + 1u], tx);
            let bottom = mix(near[j0 + 1u][i0], near[j0 + 1u][i0 + 1u], tx);
            pixels[pixel_index(p)] = pack4x8unorm(mix(top, bottom, ty));
        }
    }
}
