// The viewer's frame: draws the renderer's persistent RGBA8 buffer 1:1 into the window (one
// image pixel per framebuffer pixel, read where it is: no copy), with the overlays computed
// here from the renderer's own state (the refresh record and the frame's fovea).

struct View {
    origin: vec2<f32>,   // image top-left, framebuffer pixels
    size: vec2<u32>,     // image width, height
    fovea: vec4<i32>,    // traced foveal rectangle [x0, y0, x1, y1), image pixels; empty: x0 >= x1
    gaze: vec2<f32>,     // gaze used for the frame, image pixels
    frame: u32,          // index of the frame on screen
    n: u32,              // frames per refresh cycle
    flags: u32,          // FOVEA | CURSOR | AGE | PHASE | SRGB_TARGET
    outline: u32,        // fovea outline width, pixels
    _pad: vec2<u32>,
}

// FOVEA, CURSOR, AGE, PHASE, SRGB_TARGET, NEVER and CURSOR_RADIUS come from the prelude that
// crates/rrm-view/src/display.rs generates from its Rust constants.

@group(0) @binding(0) var<uniform> view: View;
@group(0) @binding(1) var<storage, read> pixels: array<u32>;
@group(0) @binding(2) var<storage, read> last: array<u32>;

@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle over the whole viewport (egui sets it to the callback's rectangle).
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(p * 2.0 - 1.0, 0.0, 1.0);
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    return select(pow((c + 0.055) / 1.055, vec3<f32>(2.4)), c / 12.92, c <= vec3<f32>(0.04045));
}

// Blue (just traced) through green and yellow to red (a whole cycle or more ago).
fn heat(t: f32) -> vec3<f32> {
    let x = clamp(t, 0.0, 1.0);
    return clamp(vec3<f32>(2.0 * x, 2.0 - 2.0 * abs(2.0 * x - 1.0), 1.0 - 2.0 * x), vec3<f32>(0.0), vec3<f32>(1.0));
}

fn hue(h: f32) -> vec3<f32> {
    let k = fract(h + vec3<f32>(0.0, 2.0 / 3.0, 1.0 / 3.0)) * 6.0;
    return clamp(abs(k - 3.0) - 1.0, vec3<f32>(0.0), vec3<f32>(1.0));
}

@fragment
fn fs(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let q = floor(pos.xy - view.origin);
    if q.x < 0.0 || q.y < 0.0 || q.x >= f32(view.size.x) || q.y >= f32(view.size.y) {
        // Letterbox.
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    let x = i32(q.x);
    let y = i32(q.y);
    let i = u32(y) * view.size.x + u32(x);
    var c = unpack4x8unorm(pixels[i]).rgb;
    let l = last[i];
    if (view.flags & AGE) != 0u {
        var t = 1.0;
        if l != NEVER {
            t = f32(view.frame - min(l, view.frame)) / f32(max(view.n, 1u));
        }
        c = mix(c, heat(t), 0.6);
    }
    if (view.flags & PHASE) != 0u && l != NEVER {
        c = mix(c, hue(f32(l % max(view.n, 1u)) / f32(max(view.n, 1u))), 0.6);
    }
    let f = view.fovea;
    let w = i32(view.outline);
    if (view.flags & FOVEA) != 0u && f.x < f.z && x >= f.x && y >= f.y && x < f.z && y < f.w {
        if x < f.x + w || y < f.y + w || x >= f.z - w || y >= f.w - w {
            c = vec3<f32>(1.0, 0.85, 0.0);
        }
    }
    if (view.flags & CURSOR) != 0u {
        let d = distance(q + 0.5, view.gaze);
        if abs(d - CURSOR_RADIUS) < 1.0 {
            c = vec3<f32>(1.0, 0.1, 0.1);
        }
    }
    if (view.flags & SRGB_TARGET) != 0u {
        // The buffer holds sRGB-encoded bytes; an sRGB target encodes again on write.
        c = srgb_to_linear(c);
    }
    return vec4<f32>(c, 1.0);
}
