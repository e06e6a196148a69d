//! Bind group layout entries and the one compute-pipeline builder, specialised with WGSL
//! override constants (the renderer's set is in render/pipelines.rs, the ray queries' in query/).

use super::mesh::{MeshChunks, MAX_MESH_CHUNKS};
use crate::bvh::{Bounds, MeshFeatures, Traversal};
use crate::error::{Error, Result};
use std::borrow::Cow;

pub fn entry(binding: u32, ty: wgpu::BindingType) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty,
        count: None,
    }
}

pub fn uniform(dynamic: bool) -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Uniform,
        has_dynamic_offset: dynamic,
        min_binding_size: None,
    }
}

pub fn storage() -> wgpu::BindingType {
    storage_rw(false)
}

pub fn storage_rw(read_only: bool) -> wgpu::BindingType {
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

pub fn b(x: bool) -> f64 {
    if x {
        1.0
    } else {
        0.0
    }
}

/// The override constants of mesh.wgsl and mesh_wide.wgsl; `mesh` is None for a pass without meshes.
pub fn mesh_constants(mesh: Option<MeshFeatures>, chunks: MeshChunks) -> Vec<(&'static str, f64)> {
    let walk = |t| mesh.is_some_and(|m| m.traversal == t);
    vec![
        ("HAS_MESH", b(mesh.is_some())),
        ("MESH_STACKLESS", b(walk(Traversal::Stackless))),
        ("MESH_WIDE", b(walk(Traversal::Wide))),
        (
            "MESH_PACKET",
            b(mesh.is_some_and(|m| m.traversal.in_packets())),
        ),
        ("MESH_PACKET_INTERVAL", b(walk(Traversal::Interval))),
        (
            "MESH_SPHERES",
            b(mesh.is_some_and(|m| m.bounds == Bounds::Sphere)),
        ),
        ("MESH_SPLIT", b(chunks.split)),
        ("NODE_SHIFT", f64::from(chunks.node_shift)),
        ("TRI_SHIFT", f64::from(chunks.tri_shift)),
    ]
}

/// Which of naga's runtime checks a pass is built with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Checks {
    /// wgpu's defaults: bounds checks and loop bounding where the driver lacks its own.
    #[default]
    Checked,
    /// None (`create_shader_module_trusted`), to measure what they cost: a debug option only.
    Unchecked,
}

/// Compiles one program's pipeline (`source`: its assembled WGSL, `shaders::assemble`), turning
/// validation errors into `Error::Device`. Every pipeline of the crate is built here.
pub fn compute_pipeline(
    device: &wgpu::Device,
    label: &str,
    source: String,
    layout: &wgpu::PipelineLayout,
    consts: &[(&str, f64)],
    checks: Checks,
) -> Result<wgpu::ComputePipeline> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let desc = wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(Cow::Owned(source)),
    };
    let module = match checks {
        Checks::Checked => device.create_shader_module(desc),
        // SAFETY: every index of the renderer's passes is in range by construction (pixel and
        // ray indices are checked against the image and the queue counts, node and triangle
        // indices come from a validated BVH, the stack is bounded by STACK_SIZE), and every
        // loop ends (bounded counts, a finite tree). Only measurements turn this on.
        Checks::Unchecked => unsafe {
            device.create_shader_module_trusted(desc, wgpu::ShaderRuntimeChecks::unchecked())
        },
    };
    let p = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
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
            "building the {label} pipeline failed: {e}"
        ))),
    }
}
