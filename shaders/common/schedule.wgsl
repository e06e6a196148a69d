// The RRM schedule on the GPU: invocation index -> the pixel it traces this frame. The work units
// are implicit in the index (foveal blocks first, then one block per cycle group), so nothing is
// rebuilt when the gaze moves or the phase advances: only the Frame uniform changes.

// x truncated to u32, for 0 <= x < 2^31 (a pixel, an index, a count): through i32, since x86
// before AVX-512 converts f32 to i32 in a vector instruction but f32 to u32 not at all, and
// LLVM (lavapipe) scalarises that per lane with two compares to saturate.
fn trunc_u(x: f32) -> u32 {
    return u32(i32(x));
}

fn trunc_u2(v: vec2<f32>) -> vec2<u32> {
    return vec2<u32>(vec2<i32>(v));
}

// a / b and a % b for a < 2^24. CPU backends (lavapipe) have no vector integer divide and
// scalarise it per lane; the f32 quotient is within one of the true one and is corrected. Its
// conversions go through i32, for the reason of trunc_u.
fn div_u(a: u32, b: u32) -> u32 {
    var q = trunc_u(f32(i32(a)) / f32(i32(b)));
    if (q * b > a) {
        q -= 1u;
    } else if ((q + 1u) * b <= a) {
        q += 1u;
    }
    return q;
}

// A work unit: what one invocation of the primary or resolve dispatch traces this frame.
struct WorkUnit {
    // The pixel block (RRM, and the fovea of either mode); for a peripheral unit of the
    // spatial-degradation baseline (frame.mode 1) x is its first cell, and for a unit of holes
    // (reprojection) its first entry in the hole list.
    block: vec2<u32>,
    degraded: bool,
    holes: bool,
}

// Whether block b lies in this frame's foveal rectangle.
fn in_fovea_block(b: vec2<i32>) -> bool {
    let rel = b - frame.fovea_origin;
    return all(rel >= vec2<i32>(0)) && all(rel < vec2<i32>(frame.fovea_size));
}

// Whether pixel p lies in this frame's foveal rectangle (which is block-aligned, so this is
// in_fovea_block of p's block, without the divisions).
fn in_fovea_px(p: vec2<u32>) -> bool {
    let f0 = frame.fovea_origin * vec2<i32>(frame.block);
    let q = vec2<i32>(p) - f0;
    return all(q >= vec2<i32>(0)) && all(q < vec2<i32>(frame.fovea_size * frame.block));
}

// The unit invocation `inv` traces this frame: foveal units first, then one unit per cycle
// group, or the listed blocks (graded rates: schedule/rates.rs). False when it owns none:
// padding, off screen, or a peripheral block inside the fovea (the foveal units trace it this
// frame already). One invocation traces a whole block: on CPU
// backends each invocation has a fixed cost that a one-pixel work unit pays per pixel.
//
// The degraded baseline's periphery is packed instead: from the first workgroup after the
// fovea's, workgroup w traces cells [w * WG * block_pixels(), (w + 1) * WG * block_pixels())
// of the image (rows of cells), its invocation l the cells l, l + WG, l + 2 WG, ...: at each
// step the lanes trace adjacent cells, whatever the subgroup size (Schedule::invocations).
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
        if (frame.mode != 0u) {
            let base = (n_fovea + WG - 1u) / WG * WG;
            if (inv < base) {
                return false;  // padding up to the cells' first workgroup
            }
            let j = inv - base;
            let first = j / WG * WG * block_pixels() + j % WG;
            *out_u = WorkUnit(vec2<u32>(first, 0u), true, false);
            return first < frame.cells.x * frame.cells.y;
        }
        let g = inv - n_fovea;
        if (frame.listed != 0u) {
            if (g >= frame.units) {
                return false;
            }
            let p = schedule_list[list_words() + g];
            b = vec2<i32>(vec2<u32>(p & 0xFFFFu, p >> 16u));
        } else {
            if (g >= frame.groups.x * frame.groups.y) {
                return false;
            }
            let gy = div_u(g, frame.groups.x);
            let gg = vec2<u32>(g - gy * frame.groups.x, gy);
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

// Words of the listed blocks' bits at the start of schedule_list.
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
// pixel frame.cell of its k-th cell of gw x gh pixels (one ray per cell: the same ray count as
// RRM), clamped into the image, unless the fovea has it.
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
    let ci = degraded_cell(u, k);
    if (ci >= frame.cells.x * frame.cells.y) {
        return false;
    }
    let cy = div_u(ci, frame.cells.x);
    let p = min(vec2<u32>(ci - cy * frame.cells.x, cy) * frame.group + frame.cell,
                frame.size - vec2<u32>(1u));
    *out_px = p;
    return !in_fovea_px(p);
}

// The cell (its index in rows of cells) pixel k of a degraded peripheral unit traces.
fn degraded_cell(u: WorkUnit, k: u32) -> u32 {
    return u.block.x + k * WG;
}

// Writes the colour of unit u's pixel k (image index i): a degraded peripheral sample goes to
// its cell of the compact target, every other pixel to the persistent buffer.
fn store_colour(u: WorkUnit, k: u32, i: u32, rgba: u32) {
    if (u.degraded) {
        samples[degraded_cell(u, k)] = rgba;
    } else {
        pixels[i] = rgba;
    }
}

fn pixel_index(p: vec2<u32>) -> u32 {
    return p.y * frame.size.x + p.x;
}

// The pixel at index i: pixel_index's inverse.
fn pixel_at(i: u32) -> vec2<u32> {
    let y = div_u(i, frame.size.x);
    return vec2<u32>(i - y * frame.size.x, y);
}

fn camera_ray(px: vec2<u32>) -> vec3<f32> {
    let fx = f32(px.x) + 0.5;
    let fy = f32(px.y) + 0.5;
    return normalize(frame.corner.xyz + fx * frame.du.xyz + fy * frame.dv.xyz);
}
