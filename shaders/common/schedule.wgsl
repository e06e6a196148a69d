// The RRM schedule on the GPU: invocation index -> the pixel it traces this frame. The work units
// are implicit in the index (foveal blocks first, then one block per cycle group), so nothing is
// rebuilt when the gaze moves or the phase advances: only the Frame uniform changes.

// a / b and a % b for a < 2^24. CPU backends (lavapipe) have no vector integer divide and
// scalarise it per lane; the f32 quotient is within one of the true one and is corrected.
fn div_u(a: u32, b: u32) -> u32 {
    var q = u32(f32(a) / f32(b));
    if (q * b > a) {
        q -= 1u;
    } else if ((q + 1u) * b <= a) {
        q += 1u;
    }
    return q;
}

// Set by scheduled_block for block_pixel: whether this invocation is a peripheral unit of the
// spatial-degradation baseline (frame.mode 1), and its cycle group.
var<private> degraded_unit: bool;
var<private> degraded_group: vec2<u32>;

// The block (work unit) an invocation of the primary or resolve dispatch traces this frame:
// foveal units first, then one unit per cycle group. False when it owns none: padding, off
// screen, or a peripheral block inside the fovea (the foveal units trace it this frame already).
// One invocation traces a whole block: on CPU backends each invocation has a fixed cost that a
// one-pixel work unit pays per pixel.
fn scheduled_block(inv: u32, out_b: ptr<function, vec2<u32>>) -> bool {
    degraded_unit = false;
    let n_fovea = frame.fovea_size.x * frame.fovea_size.y;
    var b: vec2<i32>;
    if (inv < n_fovea) {
        let fy = div_u(inv, frame.fovea_size.x);
        b = frame.fovea_origin + vec2<i32>(vec2<u32>(inv - fy * frame.fovea_size.x, fy));
    } else {
        let g = inv - n_fovea;
        if (g >= frame.groups.x * frame.groups.y) {
            return false;
        }
        let gy = div_u(g, frame.groups.x);
        let gg = vec2<u32>(g - gy * frame.groups.x, gy);
        if (frame.mode != 0u) {
            degraded_unit = true;
            degraded_group = gg;
            *out_b = gg;
            return true;
        }
        b = vec2<i32>(gg * frame.group + frame.cell);
        let rel = b - frame.fovea_origin;
        if (all(rel >= vec2<i32>(0)) && all(rel < vec2<i32>(frame.fovea_size))) {
            return false;
        }
    }
    if (any(b < vec2<i32>(0)) || any(b >= vec2<i32>(frame.blocks))) {
        return false;
    }
    *out_b = vec2<u32>(b);
    return true;
}

// Pixel k of block b (row-major inside the block); false where the block overhangs the image.
// A degraded peripheral unit instead traces pixel frame.cell of each of its bw x bh cells of
// gw x gh pixels (the same ray count as RRM), clamped into the image, unless the fovea has it.
fn block_pixel(b: vec2<u32>, k: u32, out_px: ptr<function, vec2<u32>>) -> bool {
    let ky = div_u(k, frame.block.x);
    let kk = vec2<u32>(k - ky * frame.block.x, ky);
    if (degraded_unit) {
        let origin = (degraded_group * frame.block + kk) * frame.group;
        if (any(origin >= frame.size)) {
            return false;
        }
        let p = min(origin + frame.cell, frame.size - vec2<u32>(1u));
        *out_px = p;
        return !in_fovea_px(p);
    }
    let p = b * frame.block + kk;
    *out_px = p;
    return all(p < frame.size);
}

// Whether pixel p lies in this frame's foveal rectangle (which is block-aligned).
fn in_fovea_px(p: vec2<u32>) -> bool {
    let b = vec2<i32>(vec2<u32>(div_u(p.x, frame.block.x), div_u(p.y, frame.block.y)));
    let rel = b - frame.fovea_origin;
    return all(rel >= vec2<i32>(0)) && all(rel < vec2<i32>(frame.fovea_size));
}

fn camera_ray(px: vec2<u32>) -> vec3<f32> {
    let fx = f32(px.x) + 0.5;
    let fy = f32(px.y) + 0.5;
    return normalize(frame.corner.xyz + fx * frame.du.xyz + fy * frame.dv.xyz);
}
