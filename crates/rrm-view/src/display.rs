//! The frame on screen: an egui-wgpu paint callback that draws the renderer's persistent
//! buffers where they are (`shaders/view.wgsl`), so nothing is copied per frame.

use bytemuck::{Pod, Zeroable};
use eframe::egui_wgpu::{CallbackResources, CallbackTrait, ScreenDescriptor};
use rrm_core::gpu::prelude::{self, Const, Value};

const SHADER: &str = include_str!("../../../shaders/view.wgsl");

pub const FLAG_FOVEA: u32 = 1;
pub const FLAG_CURSOR: u32 = 2;
pub const FLAG_AGE: u32 = 4;
pub const FLAG_PHASE: u32 = 8;
const FLAG_SRGB_TARGET: u32 = 16;
/// Radius of the gaze cursor's ring, pixels.
const CURSOR_RADIUS_PX: f32 = 7.0;

/// The constants view.wgsl shares with this file (gpu::prelude writes them as WGSL).
const SHARED: &[Const] = &[
    Const {
        name: "FOVEA",
        value: Value::U32(FLAG_FOVEA),
    },
    Const {
        name: "CURSOR",
        value: Value::U32(FLAG_CURSOR),
    },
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
        name: "NEVER",
        value: Value::U32(rrm_core::render::NEVER),
    },
    Const {
        name: "CURSOR_RADIUS",
        value: Value::F32(CURSOR_RADIUS_PX),
    },
];

/// The view pass's WGSL: the shared constants, then view.wgsl.
pub fn shader_source() -> String {
    prelude::wgsl(SHARED) + SHADER
}
/// Width of the fovea's outline, pixels (drawn on the rectangle's own border pixels).
pub const OUTLINE_PX: u32 = 2;

/// Mirrors `View` in shaders/view.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct ViewGpu {
    pub origin: [f32; 2],
    pub size: [u32; 2],
    pub fovea: [i32; 4],
    pub gaze: [f32; 2],
    pub frame: u32,
    pub n: u32,
    pub flags: u32,
    pub outline: u32,
    pub _pad: [u32; 2],
}
const _: () = assert!(std::mem::size_of::<ViewGpu>() == 64);

/// Pipeline and bind group, kept in egui-wgpu's callback resources.
pub struct DisplayResources {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
    srgb: bool,
    /// The renderer generation and pixel buffer the bind group holds (with reprojection the
    /// renderer alternates between two targets).
    bound: Option<(u64, wgpu::Buffer, wgpu::BindGroup)>,
}

impl DisplayResources {
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("view"),
            source: wgpu::ShaderSource::Wgsl(shader_source().into()),
        });
        let storage = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: true },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("view"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                storage(1),
                storage(2),
            ],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("view"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("view"),
            layout: Some(&pl),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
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
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("view uniform"),
            size: std::mem::size_of::<ViewGpu>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        DisplayResources {
            pipeline,
            layout,
            uniform,
            srgb: format.is_srgb(),
            bound: None,
        }
    }
}

/// One frame's draw: the view parameters and the renderer's buffers.
pub struct FrameCallback {
    pub view: ViewGpu,
    /// Bumped whenever the renderer is re-created; the bind group is rebuilt only then and
    /// when the buffers change (reprojection alternates two).
    pub generation: u64,
    pub pixels: wgpu::Buffer,
    pub last: wgpu::Buffer,
}

impl CallbackTrait for FrameCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &ScreenDescriptor,
        _encoder: &mut wgpu::CommandEncoder,
        resources: &mut CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let Some(r) = resources.get_mut::<DisplayResources>() else {
            return Vec::new();
        };
        let mut v = self.view;
        if r.srgb {
            v.flags |= FLAG_SRGB_TARGET;
        }
        queue.write_buffer(&r.uniform, 0, bytemuck::bytes_of(&v));
        let current =
            |b: &(u64, wgpu::Buffer, wgpu::BindGroup)| b.0 == self.generation && b.1 == self.pixels;
        if !r.bound.as_ref().is_some_and(current) {
            let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("view"),
                layout: &r.layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: r.uniform.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: self.pixels.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: self.last.as_entire_binding(),
                    },
                ],
            });
            r.bound = Some((self.generation, self.pixels.clone(), bg));
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: eframe::egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &CallbackResources,
    ) {
        let Some(r) = resources.get::<DisplayResources>() else {
            return;
        };
        let Some((_, _, bg)) = &r.bound else { return };
        pass.set_pipeline(&r.pipeline);
        pass.set_bind_group(0, bg, &[]);
        pass.draw(0..3, 0..1);
    }
}
