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

// A work unit: what one invocation of the primary or resolve dispatch traces this frame.
struct WorkUnit {
    // The pixel block (RRM, and the fovea of either mode), for a peripheral unit of the
    // spatial-degradation baseline (frame.mode 1) its cycle group, and for a unit of holes
    // (reprojection) x is its first entry in the hole list.
    block: vec2<u32>,
    degraded: bool,
    holes: bool,
}

// Whether block b lies in this frame's foveal rectangle.
fn in_fovea_block(b: vec2<i32>) -> bool {
    let rel = b - frame.fovea_origin;
    return all(rel >= vec2<i32>(0)) && all(rel < vec2<i32>(frame.fovea_size));
}

// Whether pixel p lies in this frame's foveal rectangle (which is block-aligned).
fn in_fovea_px(p: vec2<u32>) -> bool {
    return in_fovea_block(vec2<i32>(vec2<u32>(div_u(p.x, frame.block.x), div_u(p.y, frame.block.y))));
}

// The unit invocation `inv` traces this frame: foveal units first, then one unit per cycle
// group. False when it owns none: padding, off screen, or a peripheral block inside the fovea
// (the foveal units trace it this frame already). One invocation traces a whole block: on CPU
// backends each invocation has a fixed cost that a one-pixel work unit pays per pixel.
//
// With reprojection, invocations from frame.hole_base on take block_pixels() holes each: the
// pixels the reprojection pass left empty (the dispatch is sized on the GPU by that pass).
fn scheduled_unit(inv: u32, out_u: ptr<function, WorkUnit>) -> bool {
    if (frame.reproject != 0u && inv >= frame.hole_base) {
        let first = (inv - frame.hole_base) * block_pixels();
        *out_u = WorkUnit(vec2<u32>(first, 0u), false, true);
        return first < atomicLoad(&control.holes);
    }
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
            *out_u = WorkUnit(gg, true, false);
            return true;
        }
        if (frame.adaptive != 0u) {
            if (g >= frame.units) {
                return false;
            }
            let p = schedule_list[list_words() + g];
            b = vec2<i32>(vec2<u32>(p & 0xFFFFu, p >> 16u));
        } else {
            b = vec2<i32>(gg * frame.group + frame.cell);
        }
        if (in_fovea_block(b)) {
            return false;
        }
    }
    if (any(b < vec2<i32>(0)) || any(b >= vec2<i32>(frame.blocks))) {
        return false;
    }
    *out_u = WorkUnit(vec2<u32>(b), false, false);
    return true;
}

// Words of adaptive refresh's block bits at the start of schedule_list.
fn list_words() -> u32 {
    return (frame.blocks.x * frame.blocks.y + 31u) / 32u;
}

// Pixels per block, the length of every unit's pixel loop.
fn block_pixels() -> u32 {
    return frame.block.x * frame.block.y;
}

// Pixel k of block b (row-major inside the block); false where the block overhangs the image.
fn block_pixel(b: vec2<u32>, k: u32, out_px: ptr<function, vec2<u32>>) -> bool {
    let ky = div_u(k, frame.block.x);
    let p = b * frame.block + vec2<u32>(k - ky * frame.block.x, ky);
    *out_px = p;
    return all(p < frame.size);
}

// Pixel k of unit u: of its block, or its k-th hole. A degraded peripheral unit instead traces
// pixel frame.cell of each of its bw x bh cells of gw x gh pixels (the same ray count as RRM),
// clamped into the image, unless the fovea has it.
fn unit_pixel(u: WorkUnit, k: u32, out_px: ptr<function, vec2<u32>>) -> bool {
    if (u.holes) {
        let j = u.block.x + k;
        if (j >= atomicLoad(&control.holes)) {
            return false;
        }
        let h = holes[j];
        *out_px = vec2<u32>(h & 0xFFFFu, h >> 16u);
        return true;
    }
    if (!u.degraded) {
        return block_pixel(u.block, k, out_px);
    }
    let ky = div_u(k, frame.block.x);
    let origin = (u.block * frame.block + vec2<u32>(k - ky * frame.block.x, ky)) * frame.group;
    if (any(origin >= frame.size)) {
        return false;
    }
    let p = min(origin + frame.cell, frame.size - vec2<u32>(1u));
    *out_px = p;
    return !in_fovea_px(p);
}

fn pixel_index(p: vec2<u32>) -> u32 {
    return p.y * frame.size.x + p.x;
}

fn camera_ray(px: vec2<u32>) -> vec3<f32> {
    let fx = f32(px.x) + 0.5;
    let fy = f32(px.y) + 0.5;
    return normalize(frame.corner.xyz + fx * frame.du.xyz + fy * frame.dv.xyz);
}
