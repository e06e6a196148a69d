//! The image drawn by a fragment pass (`shaders/view.wgsl`), reading the renderer's persistent
//! buffers where they are: the path where no copy can put the frame on screen (blit.rs says
//! when), and the full-image overlays (refresh age, cycle phase), which tint every pixel and so
//! cost a fragment per pixel. Both are off the usual path, which is a copy.

use bytemuck::{Pod, Zeroable};
use rrm_core::gpu::prelude::{self, Const, Value};

const SHADER: &str = include_str!("../../../shaders/view.wgsl");

pub const FLAG_AGE: u32 = 1;
pub const FLAG_PHASE: u32 = 2;
/// The target is an sRGB format: the shader decodes what the hardware encodes again.
pub const FLAG_SRGB_TARGET: u32 = 4;
/// The buffer holds B, G, R, A bytes (the renderer writes a BGRA surface's order).
pub const FLAG_BGRA_BUFFER: u32 = 8;

/// The constants view.wgsl shares with this file (gpu::prelude writes them as WGSL).
const SHARED: &[Const] = &[
    Const {
        name: "AGE",
        value: Value::U32(FLAG_AGE),
    },
    Const {
        name: "PHASE",
        value: Value::U32(FLAG_PHASE),
    },
    Const {
        name: "SRGB_TARGET",
        value: Value::U32(FLAG_SRGB_TARGET),
    },
    Const {
        name: "BGRA_BUFFER",
        value: Value::U32(FLAG_BGRA_BUFFER),
    },
    Const {
        name: "NEVER",
        value: Value::U32(rrm_core::render::NEVER),
    },
];

/// The image pass's WGSL: the shared constants, then view.wgsl.
pub fn shader_source() -> String {
    prelude::wgsl(SHARED) + SHADER
}

/// Mirrors `View` in shaders/view.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct ViewGpu {
    pub origin: [f32; 2],
    pub size: [u32; 2],
    pub frame: u32,
    pub n: u32,
    pub flags: u32,
    pub _pad: u32,
}
const _: () = assert!(std::mem::size_of::<ViewGpu>() == 32);

/// The image pass: its pipeline, and a bind group for the buffers it last drew.
pub struct ImagePass {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
    /// The buffers the bind group holds: rebuilt when the renderer is re-created and when
    /// reprojection alternates its two targets (wgpu buffers compare by identity).
    bound: Option<(wgpu::Buffer, wgpu::Buffer, wgpu::BindGroup)>,
}

impl ImagePass {
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("view"),
            source: wgpu::ShaderSource::Wgsl(shader_source().into()),
        });
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let storage = wgpu::BufferBindingType::Storage { read_only: true };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("view"),
            entries: &[
                entry(0, wgpu::BufferBindingType::Uniform),
                entry(1, storage),
                entry(2, storage),
            ],
        });
        let pipeline = crate::marks::pipeline(device, "view", &module, &layout, format);
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("view uniform"),
            size: std::mem::size_of::<ViewGpu>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ImagePass {
            pipeline,
            layout,
            uniform,
            bound: None,
        }
    }

    /// Uploads the view and binds `pixels` and `last` (before the pass that draws).
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        view: &ViewGpu,
        pixels: &wgpu::Buffer,
        last: &wgpu::Buffer,
    ) {
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(view));
        let current =
            |b: &(wgpu::Buffer, wgpu::Buffer, wgpu::BindGroup)| b.0 == *pixels && b.1 == *last;
        if self.bound.as_ref().is_some_and(current) {
            return;
        }
        let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("view"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: pixels.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: last.as_entire_binding(),
                },
            ],
        });
        self.bound = Some((pixels.clone(), last.clone(), bg));
    }

    /// Draws the image over `clip` ([x, y, w, h] framebuffer pixels, inside the target).
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, clip: [u32; 4]) {
        let Some((_, _, bg)) = &self.bound else {
            return;
        };
        let [x, y, w, h] = clip;
        pass.set_viewport(x as f32, y as f32, w as f32, h as f32, 0.0, 1.0);
        pass.set_scissor_rect(x, y, w, h);
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, bg, &[]);
        pass.draw(0..3, 0..1);
    }
}
