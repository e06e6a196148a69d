// The viewer's small marks, one quad each: the letterbox around the image (solid), the traced
// fovea's outline (four thin solid quads) and the gaze cursor (a ring cut from a small quad).
// Every quad covers only the pixels it colours, so the pass costs what the marks cover.

struct Mark {
    rect: vec4<f32>,     // [x0, y0, x1, y1), framebuffer pixels
    colour: vec4<f32>,   // sRGB-encoded rgb, a unused
    ring: vec4<f32>,     // centre xy, radius (framebuffer pixels), w = 1 for a ring, 0 for solid
}

struct Marks {
    screen: vec2<f32>,   // framebuffer width, height
    count: u32,
    flags: u32,          // SRGB_TARGET
    marks: array<Mark, MAX_MARKS>,
}

// MAX_MARKS and SRGB_TARGET come from the prelude that crates/rrm-view/src/marks.rs generates.

@group(0) @binding(0) var<uniform> m: Marks;

struct Out {
    @builtin(position) pos: vec4<f32>,
    @location(0) @interpolate(flat) index: u32,
}

@vertex
fn vs(@builtin(vertex_index) v: u32, @builtin(instance_index) i: u32) -> Out {
    // Two triangles: corners 0 1 2, 2 1 3 of the rectangle.
    let corner = array<vec2<f32>, 6>(
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 0.0), vec2<f32>(0.0, 1.0),
        vec2<f32>(0.0, 1.0), vec2<f32>(1.0, 0.0), vec2<f32>(1.0, 1.0),
    )[v];
    let r = m.marks[i].rect;
    let p = mix(r.xy, r.zw, corner) / m.screen;
    return Out(vec4<f32>(p.x * 2.0 - 1.0, 1.0 - p.y * 2.0, 0.0, 1.0), i);
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    return select(pow((c + 0.055) / 1.055, vec3<f32>(2.4)), c / 12.92, c <= vec3<f32>(0.04045));
}

@fragment
fn fs(in: Out) -> @location(0) vec4<f32> {
    let k = m.marks[in.index];
    if k.ring.w != 0.0 && abs(distance(in.pos.xy, k.ring.xy) - k.ring.z) >= 1.0 {
        discard;
    }
    var c = k.colour.rgb;
    if (m.flags & SRGB_TARGET) != 0u {
        c = srgb_to_linear(c);
    }
    return vec4<f32>(c, 1.0);
}
