//! The renderer's bind group layouts and pipelines, specialised to its scene with WGSL override
//! constants: a scene without refraction or with depth 0 compiles none of that code.

use super::shaders::{self, Pass};
use crate::error::Result;
use crate::gpu::mesh::MeshChunks;
use crate::gpu::pipelines::{
    b, compute_pipeline, entry, mesh_constants, mesh_layout, storage, storage_rw, uniform, Checks,
};
use crate::render::PixelOrder;
use crate::scene::Features;
use std::collections::HashMap;

/// The override constants for a scene's features and its mesh's split.
pub fn constants(f: &Features, chunks: MeshChunks) -> Vec<(&'static str, f64)> {
    let mut c = scene_constants(f);
    c.extend(mesh_constants(f.mesh, chunks));
    c.push(("MESH_SHADOW_PACKET", b(f.shadow_packets())));
    c
}

/// Those of types.wgsl alone: what the reprojection passes, which include no mesh code, take.
fn scene_constants(f: &Features) -> Vec<(&'static str, f64)> {
    vec![
        ("MAX_DEPTH", f64::from(f.max_depth)),
        ("NUM_SPHERES", f64::from(f.num_spheres)),
        ("NUM_PLANES", f64::from(f.num_planes)),
        ("HAS_REFLECTION", b(f.has_reflection)),
        ("HAS_REFRACTION", b(f.has_refraction)),
        ("SHADOWS", b(f.shadows)),
    ]
}

pub struct Pipelines {
    pub globals: wgpu::BindGroupLayout,
    pub targets: wgpu::BindGroupLayout,
    pub queues: wgpu::BindGroupLayout,
    pub mesh: wgpu::BindGroupLayout,
    /// Group 3 of the reprojection passes: the last frame's target, landing, hole arguments,
    /// the groups' scores and the warp's seeds and tiles.
    pub reproject: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    reproject_layout: wgpu::PipelineLayout,
    consts: Vec<(&'static str, f64)>,
    scene_consts: Vec<(&'static str, f64)>,
    hardware: bool,
    subgroup: bool,
    checks: Checks,
    primary: wgpu::ComputePipeline,
    /// None when the scene has depth 0: no secondary code is even compiled.
    secondary: Option<wgpu::ComputePipeline>,
    resolve: Option<wgpu::ComputePipeline>,
    /// The spatial-degradation baseline's upsample and reprojection's passes, each built when
    /// a configuration first runs it, so a renderer never compiles what it does not use.
    on_demand: HashMap<Pass, wgpu::ComputePipeline>,
}

impl Pipelines {
    pub fn new(
        device: &wgpu::Device,
        features: &Features,
        chunks: MeshChunks,
        checks: Checks,
        order: PixelOrder,
    ) -> Result<Self> {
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
                entry(3, storage()),
                entry(4, storage()),
                entry(5, storage()),
                entry(6, storage()),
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
        let hardware = features.mesh_hardware();
        let subgroup = features.mesh_subgroup();
        let mesh = mesh_layout(device, hardware);
        // One layout for every pass: a pass that uses fewer groups ignores the others.
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("rrm"),
            bind_group_layouts: &[Some(&globals), Some(&targets), Some(&queues), Some(&mesh)],
            immediate_size: 0,
        });
        let reproject = layout(
            "reproject",
            &[
                entry(0, storage_rw(true)),
                entry(1, storage_rw(true)),
                entry(2, storage_rw(true)),
                entry(3, storage()),
                entry(4, storage()),
                entry(5, storage()),
                entry(6, storage()),
            ],
        );
        let reproject_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("rrm reprojection"),
            bind_group_layouts: &[
                Some(&globals),
                Some(&targets),
                Some(&queues),
                Some(&reproject),
            ],
            immediate_size: 0,
        });
        let bgra = ("BGRA", b(order == PixelOrder::Bgra));
        let consts = [constants(features, chunks), vec![bgra]].concat();
        let make = |pass: Pass| {
            let src = shaders::source(pass, hardware, subgroup);
            compute_pipeline(device, pass.name(), src, &pl, &consts, checks)
        };
        let deep = features.max_depth > 0;
        Ok(Pipelines {
            primary: make(Pass::Primary)?,
            secondary: deep.then(|| make(Pass::Secondary)).transpose()?,
            resolve: deep.then(|| make(Pass::Resolve)).transpose()?,
            on_demand: HashMap::new(),
            globals,
            targets,
            queues,
            mesh,
            reproject,
            layout: pl,
            reproject_layout,
            consts,
            scene_consts: [scene_constants(features), vec![bgra]].concat(),
            hardware,
            subgroup,
            checks,
        })
    }

    /// Builds the pipeline of `pass` now if it is built on demand (the upsample and the
    /// reprojection passes) and not built yet.
    pub fn prepare(&mut self, device: &wgpu::Device, pass: Pass) -> Result<()> {
        if !pass.on_demand() || self.on_demand.contains_key(&pass) {
            return Ok(());
        }
        let (l, c) = match pass.reprojects() {
            true => (&self.reproject_layout, &self.scene_consts),
            false => (&self.layout, &self.consts),
        };
        let src = shaders::source(pass, self.hardware, self.subgroup);
        let p = compute_pipeline(device, pass.name(), src, l, c, self.checks)?;
        self.on_demand.insert(pass, p);
        Ok(())
    }

    /// The pipeline of a pass in the frame's pass list (built, or prepared, by then).
    pub fn get(&self, pass: Pass) -> &wgpu::ComputePipeline {
        let p = match pass {
            Pass::Primary => Some(&self.primary),
            Pass::Secondary => self.secondary.as_ref(),
            Pass::Resolve => self.resolve.as_ref(),
            _ => self.on_demand.get(&pass),
        };
        p.expect("the pass list only names pipelines that were built")
    }
}
