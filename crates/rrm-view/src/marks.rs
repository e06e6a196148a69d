//! The small marks over and around the image (`shaders/view_marks.wgsl`): the letterbox, the
//! traced fovea's outline and the gaze cursor, one quad each, so drawing them costs the pixels
//! they cover, not the window's.

use bytemuck::{Pod, Zeroable};
use rrm_core::gpu::prelude::{self, Const, Value};

const SHADER: &str = include_str!("../../../shaders/view_marks.wgsl");

/// Quads one draw holds: four letterbox bands, four outline sides, the cursor.
pub const MAX_MARKS: usize = 16;
/// The fovea's outline: width (pixels, on the rectangle's own border pixels) and colour.
pub const OUTLINE_PX: u32 = 2;
pub const OUTLINE_RGB: [f32; 3] = [1.0, 0.85, 0.0];
/// The gaze cursor: a one-pixel-wide ring of this radius, pixels.
pub const CURSOR_RADIUS_PX: f32 = 7.0;
pub const CURSOR_RGB: [f32; 3] = [1.0, 0.1, 0.1];
pub const LETTERBOX_RGB: [f32; 3] = [0.0, 0.0, 0.0];

const SHARED: &[Const] = &[
    Const {
        name: "MAX_MARKS",
        value: Value::U32(MAX_MARKS as u32),
    },
    Const {
        name: "SRGB_TARGET",
        value: Value::U32(crate::display::FLAG_SRGB_TARGET),
    },
];

/// The marks pass's WGSL: the shared constants, then view_marks.wgsl.
pub fn shader_source() -> String {
    prelude::wgsl(SHARED) + SHADER
}

/// Mirrors `Mark` in shaders/view_marks.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct MarkGpu {
    pub rect: [f32; 4],
    pub colour: [f32; 4],
    pub ring: [f32; 4],
}

/// Mirrors `Marks` in shaders/view_marks.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct MarksGpu {
    screen: [f32; 2],
    count: u32,
    flags: u32,
    marks: [MarkGpu; MAX_MARKS],
}
const _: () = assert!(std::mem::size_of::<MarkGpu>() == 48);
const _: () = assert!(std::mem::size_of::<MarksGpu>() == 16 + 48 * MAX_MARKS);

/// A rectangle [x0, y0, x1, y1) in framebuffer pixels.
pub type Rect = [i64; 4];

fn solid(r: Rect, rgb: [f32; 3]) -> MarkGpu {
    MarkGpu {
        rect: r.map(|v| v as f32),
        colour: [rgb[0], rgb[1], rgb[2], 1.0],
        ring: [0.0; 4],
    }
}

fn clip(r: Rect, to: Rect) -> Option<Rect> {
    let c = [
        r[0].max(to[0]),
        r[1].max(to[1]),
        r[2].min(to[2]),
        r[3].min(to[3]),
    ];
    (c[0] < c[2] && c[1] < c[3]).then_some(c)
}

/// What the marks show this frame, in framebuffer pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// The part of the window the image is centred in (right of the side panel).
    pub area: Rect,
    /// The image's top-left corner and size.
    pub origin: (i64, i64),
    pub size: (u32, u32),
    /// The traced fovea, image pixels [x0, y0, x1, y1); None: none, or not shown.
    pub fovea: Option<[u32; 4]>,
    /// The gaze, image pixels; None: the cursor is not shown.
    pub cursor: Option<(f32, f32)>,
}

impl Layout {
    fn image(&self) -> Rect {
        let (x, y) = self.origin;
        [x, y, x + i64::from(self.size.0), y + i64::from(self.size.1)]
    }
}

/// The quads for `l`: the letterbox, then the outline and cursor.
pub fn marks(l: &Layout) -> Vec<MarkGpu> {
    [letterbox(l), on_image(l)].concat()
}

/// The letterbox: the area less the image, in up to four bands.
pub fn letterbox(l: &Layout) -> Vec<MarkGpu> {
    let a = l.area;
    let mut out = Vec::with_capacity(4);
    match clip(l.image(), a) {
        None => out.push(solid(a, LETTERBOX_RGB)),
        Some(i) => {
            for band in [
                [a[0], a[1], a[2], i[1]],
                [a[0], i[3], a[2], a[3]],
                [a[0], i[1], i[0], i[3]],
                [i[2], i[1], a[2], i[3]],
            ] {
                if let Some(b) = clip(band, a) {
                    out.push(solid(b, LETTERBOX_RGB));
                }
            }
        }
    }
    out
}

/// The outline and cursor, clipped to the image's part of the area.
pub fn on_image(l: &Layout) -> Vec<MarkGpu> {
    let mut out = Vec::with_capacity(5);
    let Some(view) = clip(l.image(), l.area) else {
        return out;
    };
    let (ox, oy) = l.origin;
    if let Some(f) = l.fovea {
        let [x0, y0, x1, y1] = [
            ox + i64::from(f[0]),
            oy + i64::from(f[1]),
            ox + i64::from(f[2]),
            oy + i64::from(f[3]),
        ];
        let w = i64::from(OUTLINE_PX);
        for side in [
            [x0, y0, x1, y0 + w],
            [x0, y1 - w, x1, y1],
            [x0, y0 + w, x0 + w, y1 - w],
            [x1 - w, y0 + w, x1, y1 - w],
        ] {
            if let Some(s) = clip(side, view) {
                out.push(solid(s, OUTLINE_RGB));
            }
        }
    }
    if let Some((gx, gy)) = l.cursor {
        let (cx, cy) = (ox as f32 + gx, oy as f32 + gy);
        let r = CURSOR_RADIUS_PX + 1.0;
        let quad = [
            (cx - r).floor() as i64,
            (cy - r).floor() as i64,
            (cx + r).ceil() as i64,
            (cy + r).ceil() as i64,
        ];
        if let Some(q) = clip(quad, view) {
            out.push(MarkGpu {
                ring: [cx, cy, CURSOR_RADIUS_PX, 1.0],
                ..solid(q, CURSOR_RGB)
            });
        }
    }
    out
}

/// A render pipeline of `module`'s `vs` and `fs` drawing opaque triangles into `format`.
pub fn pipeline(
    device: &wgpu::Device,
    label: &str,
    module: &wgpu::ShaderModule,
    layout: &wgpu::BindGroupLayout,
    format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(&pl),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        multiview_mask: None,
        cache: None,
    })
}

/// The marks pass: its pipeline, uniform and bind group.
pub struct MarksPass {
    pipeline: wgpu::RenderPipeline,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    srgb: bool,
    count: u32,
}

impl MarksPass {
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("view marks"),
            source: wgpu::ShaderSource::Wgsl(shader_source().into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("view marks"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("view marks"),
            size: std::mem::size_of::<MarksGpu>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("view marks"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            }],
        });
        MarksPass {
            pipeline: pipeline(device, "view marks", &module, &layout, format),
            uniform,
            bind_group,
            srgb: format.is_srgb(),
            count: 0,
        }
    }

    /// Uploads `marks` for a target of `size` (before the pass that draws them).
    pub fn prepare(&mut self, queue: &wgpu::Queue, size: (u32, u32), marks: &[MarkGpu]) {
        let n = marks.len().min(MAX_MARKS);
        let mut u = MarksGpu {
            screen: [size.0 as f32, size.1 as f32],
            count: n as u32,
            flags: if self.srgb {
                crate::display::FLAG_SRGB_TARGET
            } else {
                0
            },
            marks: [MarkGpu::zeroed(); MAX_MARKS],
        };
        u.marks[..n].copy_from_slice(&marks[..n]);
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&u));
        self.count = n as u32;
    }

    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, size: (u32, u32)) {
        if self.count == 0 {
            return;
        }
        pass.set_viewport(0.0, 0.0, size.0 as f32, size.1 as f32, 0.0, 1.0);
        pass.set_scissor_rect(0, 0, size.0, size.1);
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.draw(0..6, 0..self.count);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(origin: (i64, i64), size: (u32, u32)) -> Layout {
        Layout {
            area: [300, 0, 1000, 600],
            origin,
            size,
            fovea: None,
            cursor: None,
        }
    }

    fn area(r: [f32; 4]) -> f32 {
        (r[2] - r[0]) * (r[3] - r[1])
    }

    #[test]
    fn the_letterbox_is_the_area_less_the_image_and_nothing_else() {
        let l = layout((400, 100), (320, 240));
        let m = marks(&l);
        let covered: f32 = m.iter().map(|k| area(k.rect)).sum();
        assert_eq!(covered, 700.0 * 600.0 - 320.0 * 240.0);
        // No band overlaps the image.
        for k in &m {
            let r = k.rect;
            assert!(r[2] <= 400.0 || r[0] >= 720.0 || r[3] <= 100.0 || r[1] >= 340.0);
        }
        // An image that fills the area needs no letterbox.
        assert!(marks(&layout((300, 0), (700, 600))).is_empty());
        // An image larger than the window (a fixed render): clipped, no band.
        assert!(marks(&layout((300, 0), (1920, 1080))).is_empty());
    }

    #[test]
    fn the_outline_is_on_the_fovea_border_pixels_and_the_cursor_small() {
        let mut l = layout((300, 0), (700, 600));
        l.fovea = Some([100, 50, 300, 250]);
        l.cursor = Some((200.0, 150.0));
        let m = marks(&l);
        assert_eq!(m.len(), 5);
        let ring: f32 = m[..4].iter().map(|k| area(k.rect)).sum();
        let (w, h, t) = (200.0, 200.0, OUTLINE_PX as f32);
        assert_eq!(ring, w * h - (w - 2.0 * t) * (h - 2.0 * t));
        assert_eq!(m[0].rect, [400.0, 50.0, 600.0, 52.0]);
        let c = m[4];
        assert_eq!((c.ring[0], c.ring[1], c.ring[3]), (500.0, 150.0, 1.0));
        assert!(area(c.rect) <= (2.0 * CURSOR_RADIUS_PX + 4.0).powi(2));
        // A cursor off the image is not drawn; one at its edge is clipped to it.
        l.cursor = Some((-50.0, 10.0));
        assert_eq!(marks(&l).len(), 4);
        l.cursor = Some((0.0, 0.0));
        assert_eq!(marks(&l)[4].rect[..2], [300.0, 0.0]);
    }
}
