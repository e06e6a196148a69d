// The RRM schedule on the GPU: invocation index -> the pixel it traces this frame. The work units
// are implicit in the index (foveal blocks first, then one block per cycle group), so nothing is
// rebuilt when the gaze moves or the phase advances: only the Frame uniform changes.

fn linear_id(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    return (wid.y * nwg.x + wid.x) * WG + lid;
}

// False when the invocation owns no pixel: padding, off screen, or a peripheral block that lies
// inside the fovea (the foveal units trace it this frame already).
fn scheduled_pixel(inv: u32, out_px: ptr<function, vec2<u32>>) -> bool {
    let per_block = frame.block.x * frame.block.y;
    let unit = inv / per_block;
    let sub = inv % per_block;
    let n_fovea = frame.fovea_size.x * frame.fovea_size.y;
    var b: vec2<i32>;
    if (unit < n_fovea) {
        let f = vec2<u32>(unit % frame.fovea_size.x, unit / frame.fovea_size.x);
        b = frame.fovea_origin + vec2<i32>(f);
    } else {
        let g = unit - n_fovea;
        if (g >= frame.groups.x * frame.groups.y) {
            return false;
        }
        let gxy = vec2<u32>(g % frame.groups.x, g / frame.groups.x);
        b = vec2<i32>(gxy * frame.group + frame.cell);
        let rel = b - frame.fovea_origin;
        if (all(rel >= vec2<i32>(0)) && all(rel < vec2<i32>(frame.fovea_size))) {
            return false;
        }
    }
    if (any(b < vec2<i32>(0)) || any(b >= vec2<i32>(frame.blocks))) {
        return false;
    }
    let p = vec2<u32>(b) * frame.block + vec2<u32>(sub % frame.block.x, sub / frame.block.x);
    if (any(p >= frame.size)) {
        return false;
    }
    *out_px = p;
    return true;
}

fn camera_ray(px: vec2<u32>) -> vec3<f32> {
    let fx = f32(px.x) + 0.5;
    let fy = f32(px.y) + 0.5;
    return normalize(frame.corner.xyz + fx * frame.du.xyz + fy * frame.dv.xyz);
}
