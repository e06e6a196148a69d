//! Bind group layouts and compute pipelines, specialised per scene with WGSL override constants.

use super::mesh::{MeshChunks, MAX_MESH_CHUNKS};
use super::shaders::{source_for, Pass};
use crate::error::{Error, Result};
use crate::scene::Features;
use std::borrow::Cow;

pub struct Pipelines {
    pub globals: wgpu::BindGroupLayout,
    pub targets: wgpu::BindGroupLayout,
    pub queues: wgpu::BindGroupLayout,
    pub mesh: wgpu::BindGroupLayout,
    pub primary: wgpu::ComputePipeline,
    /// None when the scene has depth 0: no secondary code is even compiled.
    pub secondary: Option<wgpu::ComputePipeline>,
    pub resolve: Option<wgpu::ComputePipeline>,
}

fn entry(binding: u32, ty: wgpu::BindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty,
        count: None,
    }
}

fn uniform(dynamic: bool) -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Uniform,
        has_dynamic_offset: dynamic,
        min_binding_size: None,
    }
}

fn storage() -> wgpu::BindingType {
    storage_rw(false)
}

pub(crate) fn storage_rw(read_only: bool) -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Storage { read_only },
        has_dynamic_offset: false,
        min_binding_size: None,
    }
}

/// Binding of the TLAS in group 3 (shaders/common/mesh_hardware.wgsl), after the chunks.
pub const TLAS_BINDING: u32 = 2 * MAX_MESH_CHUNKS as u32;

/// Group 3: the BVH nodes and triangles, each in MAX_MESH_CHUNKS bindings
/// (shaders/common/mesh.wgsl), and with `hardware` the TLAS.
pub fn mesh_layout(device: &wgpu::Device, hardware: bool) -> wgpu::BindGroupLayout {
    let mut entries: Vec<_> = (0..TLAS_BINDING)
        .map(|b| entry(b, storage_rw(true)))
        .collect();
    if hardware {
        let tlas = wgpu::BindingType::AccelerationStructure {
            vertex_return: false,
        };
        entries.push(entry(TLAS_BINDING, tlas));
    }
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("mesh"),
        entries: &entries,
    })
}

fn b(x: bool) -> f64 {
    if x {
        1.0
    } else {
        0.0
    }
}

/// The override constants of mesh.wgsl.
pub fn mesh_constants(f: &Features, chunks: MeshChunks) -> Vec<(&'static str, f64)> {
    vec![
        ("HAS_MESH", b(f.has_mesh)),
        ("MESH_STACKLESS", b(f.mesh_stackless)),
        ("MESH_SPHERES", b(f.mesh_spheres)),
        ("MESH_SPLIT", b(chunks.split)),
        ("NODE_SHIFT", f64::from(chunks.node_shift)),
        ("TRI_SHIFT", f64::from(chunks.tri_shift)),
    ]
}

/// Compiles one pass's pipeline, turning validation errors into `Error::Device`.
/// With `hardware` the pass traces meshes through ray queries (mesh_hardware.wgsl).
pub fn compute_pipeline(
    device: &wgpu::Device,
    pass: Pass,
    layout: &wgpu::PipelineLayout,
    consts: &[(&str, f64)],
    hardware: bool,
) -> Result<wgpu::ComputePipeline> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(pass.name()),
        source: wgpu::ShaderSource::Wgsl(Cow::Owned(source_for(pass, hardware))),
    });
    let p = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(pass.name()),
        layout: Some(layout),
        module: &module,
        entry_point: Some("main"),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants: consts,
            zero_initialize_workgroup_memory: false,
        },
        cache: None,
    });
    match pollster::block_on(scope.pop()) {
        None => Ok(p),
        Some(e) => Err(Error::Device(format!(
            "building the {} pipeline failed: {e}",
            pass.name()
        ))),
    }
}

/// The override constants for a scene's features and its mesh's split.
pub fn constants(f: &Features, chunks: MeshChunks) -> Vec<(&'static str, f64)> {
    let mut c = vec![
        ("MAX_DEPTH", f64::from(f.max_depth)),
        ("NUM_SPHERES", f64::from(f.num_spheres)),
        ("NUM_PLANES", f64::from(f.num_planes)),
        ("HAS_REFLECTION", b(f.has_reflection)),
        ("HAS_REFRACTION", b(f.has_refraction)),
        ("SHADOWS", b(f.shadows)),
    ];
    c.extend(mesh_constants(f, chunks));
    c
}

impl Pipelines {
    pub fn new(device: &wgpu::Device, features: &Features, chunks: MeshChunks) -> Result<Self> {
        let layout = |label, entries: &[wgpu::BindGroupLayoutEntry]| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries,
            })
        };
        let globals = layout(
            "globals",
            &[entry(0, uniform(false)), entry(1, uniform(false))],
        );
        let targets = layout(
            "targets",
            &[
                entry(0, storage()),
                entry(1, storage()),
                entry(2, storage()),
            ],
        );
        let queues = layout(
            "queues",
            &[
                entry(0, storage()),
                entry(1, storage()),
                entry(2, storage()),
                entry(3, uniform(true)),
                entry(4, storage()),
            ],
        );
        let mesh = mesh_layout(device, features.mesh_hardware);
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("rrm"),
            bind_group_layouts: &[Some(&globals), Some(&targets), Some(&queues), Some(&mesh)],
            immediate_size: 0,
        });
        let consts = constants(features, chunks);
        let make =
            |pass: Pass| compute_pipeline(device, pass, &pl, &consts, features.mesh_hardware);
        let deep = features.max_depth > 0;
        Ok(Pipelines {
            primary: make(Pass::Primary)?,
            secondary: if deep {
                Some(make(Pass::Secondary)?)
            } else {
                None
            },
            resolve: if deep {
                Some(make(Pass::Resolve)?)
            } else {
                None
            },
            globals,
            targets,
            queues,
            mesh,
        })
    }
}
