// The viewer's image drawn by a fragment pass over the image's rectangle: where no copy can put
// the persistent buffer on screen (a surface without COPY_DST, or in another byte order), and
// for the full-image overlays (refresh age, cycle phase), which tint every pixel. The usual path
// is a copy (crates/rrm-view/src/blit.rs); this one costs a fragment per pixel.

struct View {
    origin: vec2<f32>,   // image top-left, framebuffer pixels
    size: vec2<u32>,     // image width, height
    frame: u32,          // index of the frame on screen
    n: u32,              // frames per refresh cycle
    flags: u32,          // AGE | PHASE | SRGB_TARGET | BGRA_BUFFER
    _pad: u32,
}

// AGE, PHASE, SRGB_TARGET, BGRA_BUFFER and NEVER come from the prelude that
// crates/rrm-view/src/display.rs generates from its Rust constants.

@group(0) @binding(0) var<uniform> view: View;
@group(0) @binding(1) var<storage, read> pixels: array<u32>;
@group(0) @binding(2) var<storage, read> last: array<u32>;

@vertex
fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle over the whole viewport (set to the image's rectangle).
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
    let q = vec2<u32>(floor(pos.xy - view.origin));
    let i = min(q.y, view.size.y - 1u) * view.size.x + min(q.x, view.size.x - 1u);
    var c = unpack4x8unorm(pixels[i]).rgb;
    if (view.flags & BGRA_BUFFER) != 0u {
        c = c.bgr;
    }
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
    if (view.flags & SRGB_TARGET) != 0u {
        // The buffer holds sRGB-encoded bytes; an sRGB target encodes again on write.
        c = srgb_to_linear(c);
    }
    return vec4<f32>(c, 1.0);
}
