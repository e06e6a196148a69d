//! The upsample pass of the spatial-degradation baseline (shaders/upsample.wgsl). Built on first
//! use, so RRM renderers never compile it; its layout is the frame's globals and targets.

use crate::error::{Error, Result};
use crate::gpu::mesh::MeshChunks;
use crate::gpu::pipelines::{constants, Pipelines};
use crate::gpu::shaders::common_source;
use crate::gpu::types::WG;
use crate::gpu::Gpu;
use crate::rrm::Schedule;
use crate::scene::Features;
use std::borrow::Cow;

pub const SOURCE: &str = include_str!("../../../../shaders/upsample.wgsl");

/// The full WGSL of the pass: the common declarations, then upsample.wgsl.
pub fn source() -> String {
    format!("{}// ---- upsample.wgsl\n{SOURCE}", common_source())
}

pub struct Upsample {
    pipeline: wgpu::ComputePipeline,
}

impl Upsample {
    pub fn new(gpu: &Gpu, pipelines: &Pipelines, features: &Features) -> Result<Upsample> {
        let device = &gpu.device;
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("upsample"),
            bind_group_layouts: &[Some(&pipelines.globals), Some(&pipelines.targets)],
            immediate_size: 0,
        });
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("upsample"),
            source: wgpu::ShaderSource::Wgsl(Cow::Owned(source())),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("upsample"),
            layout: Some(&layout),
            module: &module,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &constants(features, MeshChunks::default()),
                zero_initialize_workgroup_memory: false,
            },
            cache: None,
        });
        match pollster::block_on(scope.pop()) {
            None => Ok(Upsample { pipeline }),
            Some(e) => Err(Error::Device(format!(
                "building the upsample pipeline failed: {e}"
            ))),
        }
    }

    /// Records the pass: one invocation per pixel block of the image.
    pub fn encode(
        &self,
        enc: &mut wgpu::CommandEncoder,
        globals: &wgpu::BindGroup,
        targets: &wgpu::BindGroup,
        schedule: &Schedule,
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
        max_per_dim: u32,
    ) {
        let blocks = u64::from(schedule.blocks.0) * u64::from(schedule.blocks.1);
        // Schedule::new caps images at 2^24 pixels, so this fits in u32.
        let (wx, wy) = super::dispatch_dims(blocks.div_ceil(u64::from(WG)) as u32, max_per_dim);
        let mut p = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("upsample"),
            timestamp_writes: timestamps,
        });
        p.set_pipeline(&self.pipeline);
        p.set_bind_group(0, globals, &[]);
        p.set_bind_group(1, targets, &[]);
        p.dispatch_workgroups(wx, wy, 1);
    }
}
