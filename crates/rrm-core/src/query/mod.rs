//! Ray queries against a mesh on the GPU (`rrm.trace`): closest hit, face index and barycentrics
//! for millions of rays, in batches that fit the device's limits. The CPU versions here are the
//! tests' oracles.

mod cached;

pub use cached::{shared_tracer, Built, CachedMesh};

use crate::bvh::{
    check_packet_nodes, traverse, Bvh, MeshFeatures, Traversal, WideBvh, PACKET_RAYS,
};
use crate::error::{invalid, Error, Result};
use crate::gpu::dispatch;
use crate::gpu::mesh::{GpuBvh, MeshChunks};
use crate::gpu::pipelines::{
    compute_pipeline, entry, mesh_constants, mesh_layout, storage_rw, uniform, Checks,
};
use crate::gpu::shaders::{self, shader};
use crate::gpu::types::{QueryGpu, QueryHitGpu, QueryRayGpu, NO_PRIM};
use crate::gpu::Gpu;
use crate::mesh::Mesh;
use glam::Vec3;
use std::collections::HashMap;
use std::sync::Mutex;

/// Stands for "no limit" on the GPU, which must never see an infinity.
const FAR: f32 = 1e30;

/// The ray-query program's WGSL: the mesh traversal alone, without the renderer's state;
/// `hardware` walks the device's acceleration structure through ray queries, `subgroup` the
/// subgroups' packet walk.
pub fn trace_source(hardware: bool, subgroup: bool) -> String {
    let m = shaders::mesh_files(hardware, subgroup);
    let files = [shaders::DISPATCH, m[0], m[1], m[2], m[3], m[4]];
    shaders::assemble(&[], &files, shader!("trace.wgsl"), hardware)
}
/// Rays per GPU batch at most (96 bytes each in flight: upload, rays, hits, readback).
const MAX_BATCH: u64 = 1 << 22;
/// Rays converted at a time on their way into the mapped upload buffer: a block that stays in
/// the cache between the conversion and the copy.
const UPLOAD_CHUNK: usize = 4096;

/// One answer per ray; misses have `t` = inf and `prim` = `NO_PRIM`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Hits {
    pub t: Vec<f32>,
    pub prim: Vec<u32>,
    pub u: Vec<f32>,
    pub v: Vec<f32>,
}

impl Hits {
    fn with_capacity(n: usize) -> Hits {
        Hits {
            t: Vec::with_capacity(n),
            prim: Vec::with_capacity(n),
            u: Vec::with_capacity(n),
            v: Vec::with_capacity(n),
        }
    }
    /// The GPU's answers, a field at a time (misses: t = -1 there, inf here).
    fn extend_gpu(&mut self, raw: &[QueryHitGpu]) {
        let hit = |h: &QueryHitGpu| h.prim != NO_PRIM;
        let t = |h: &QueryHitGpu| if hit(h) { h.t } else { f32::INFINITY };
        self.t.extend(raw.iter().map(t));
        self.prim.extend(raw.iter().map(|h| h.prim));
        self.u
            .extend(raw.iter().map(|h| if hit(h) { h.u } else { 0.0 }));
        self.v
            .extend(raw.iter().map(|h| if hit(h) { h.v } else { 0.0 }));
    }
    fn push(&mut self, h: Option<(f32, u32, f32, f32)>) {
        let (t, p, u, v) = h.unwrap_or((f32::INFINITY, NO_PRIM, 0.0, 0.0));
        self.t.push(t);
        self.prim.push(p);
        self.u.push(u);
        self.v.push(v);
    }
}

/// Validated rays: finite origins, finite non-zero directions, tmax > 0 (inf allowed).
pub struct Rays<'a> {
    pub origins: &'a [[f32; 3]],
    pub directions: &'a [[f32; 3]],
    /// One value for all rays, or one per ray; None for no limit.
    pub tmax: Option<&'a [f32]>,
}

impl Rays<'_> {
    pub fn validate(&self) -> Result<()> {
        let n = self.origins.len();
        if self.directions.len() != n {
            return Err(invalid(format!(
                "origins has {n} rays but directions has {}",
                self.directions.len()
            )));
        }
        if let Some(t) = self.tmax {
            if t.len() != 1 && t.len() != n {
                return Err(invalid(format!(
                    "tmax must be one value or one per ray ({n}), got {}",
                    t.len()
                )));
            }
            if let Some(i) = t.iter().position(|x| x.is_nan() || *x <= 0.0) {
                return Err(invalid(format!("tmax[{i}] = {} must be > 0", t[i])));
            }
        }
        if let Some(i) = self
            .origins
            .iter()
            .position(|o| !o.iter().all(|c| c.is_finite()))
        {
            return Err(invalid(format!(
                "origin {i} is not finite: {:?}",
                self.origins[i]
            )));
        }
        for (i, d) in self.directions.iter().enumerate() {
            let l = Vec3::from(*d).length();
            if !(l.is_finite() && l > 1e-30) {
                return Err(invalid(format!(
                    "direction {i} must be finite and non-zero, got {d:?}"
                )));
            }
        }
        Ok(())
    }

    fn tmax(&self, i: usize) -> f32 {
        match self.tmax {
            None => f32::INFINITY,
            Some(t) if t.len() == 1 => t[0],
            Some(t) => t[i],
        }
    }

    /// The ray as the GPU gets it: tmax capped so that tmax * |d| stays finite.
    fn gpu(&self, i: usize) -> QueryRayGpu {
        let d = self.directions[i];
        let len = Vec3::from(d).length();
        QueryRayGpu {
            o: self.origins[i],
            tmax: self.tmax(i).min(FAR / len.max(1.0)),
            d,
            _pad: 0,
        }
    }
}

/// The CPU oracle: the same normalisation as shaders/trace.wgsl, then `Bvh::intersect`, or
/// every triangle when `bvh` is None.
pub fn trace_cpu(mesh: &Mesh, bvh: Option<&Bvh>, rays: &Rays) -> Result<Hits> {
    rays.validate()?;
    let mut out = Hits::with_capacity(rays.origins.len());
    for i in 0..rays.origins.len() {
        let r = rays.gpu(i);
        let d = Vec3::from(r.d);
        let len = d.length();
        let (o, du, tmax) = (Vec3::from(r.o), d / len, r.tmax * len);
        let h = match bvh {
            Some(b) => b.intersect(o, du, tmax),
            None => traverse::brute_force(mesh, o, du, tmax),
        };
        out.push(h.map(|h| (h.t / len, h.prim, h.u, h.v)));
    }
    Ok(out)
}

/// The GPU side of ray queries: one device and a pipeline per traversal and bounds.
pub struct Tracer {
    pub gpu: Gpu,
    /// Group 3 without and (where the device has ray queries) with the TLAS, and the pipeline
    /// layouts over them.
    mesh_layouts: Vec<(wgpu::BindGroupLayout, wgpu::PipelineLayout)>,
    query_layout: wgpu::BindGroupLayout,
    /// Per (traversal, sphere bounds, split).
    pipelines: Mutex<HashMap<(MeshFeatures, MeshChunks), wgpu::ComputePipeline>>,
    /// Batch buffers, kept between calls: allocating (and zero-filling) them each time cost a
    /// third of a 1080p query on lavapipe.
    buffers: Mutex<Option<QueryBuffers>>,
}

struct QueryBuffers {
    capacity: usize,
    /// Mapped and filled by the host, then copied into `rays` on the device: one write of each
    /// ray, into memory that stays allocated between calls.
    upload: wgpu::Buffer,
    rays: wgpu::Buffer,
    hits: wgpu::Buffer,
    staging: wgpu::Buffer,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
}

impl Tracer {
    pub fn new(device: &str) -> Result<Tracer> {
        let gpu = Gpu::open(device)?;
        let query_layout = gpu
            .device
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("query"),
                entries: &[
                    entry(0, storage_rw(true)),
                    entry(1, storage_rw(false)),
                    entry(2, uniform(false)),
                ],
            });
        let mesh_layouts = [false, true][..1 + usize::from(gpu.ray_queries)]
            .iter()
            .map(|&hw| {
                let mesh = mesh_layout(&gpu.device, hw);
                let pl = gpu
                    .device
                    .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                        label: Some("trace"),
                        bind_group_layouts: &[Some(&query_layout), None, None, Some(&mesh)],
                        immediate_size: 0,
                    });
                (mesh, pl)
            })
            .collect();
        Ok(Tracer {
            gpu,
            mesh_layouts,
            query_layout,
            pipelines: Mutex::new(HashMap::new()),
            buffers: Mutex::new(None),
        })
    }

    fn make_buffers(&self, capacity: usize) -> QueryBuffers {
        use wgpu::BufferUsages as U;
        let dev = &self.gpu.device;
        let buffer = |label, size: u64, usage| {
            dev.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        let ray_size = std::mem::size_of::<QueryRayGpu>() as u64;
        let hit_size = std::mem::size_of::<QueryHitGpu>() as u64;
        let cap = capacity as u64;
        let upload = buffer("query upload", cap * ray_size, U::MAP_WRITE | U::COPY_SRC);
        let rays = buffer("query rays", cap * ray_size, U::STORAGE | U::COPY_DST);
        let hits = buffer("query hits", cap * hit_size, U::STORAGE | U::COPY_SRC);
        let staging = buffer("query readback", cap * hit_size, U::MAP_READ | U::COPY_DST);
        let uniform = buffer(
            "query",
            std::mem::size_of::<QueryGpu>() as u64,
            U::UNIFORM | U::COPY_DST,
        );
        let bind_group = dev.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("query"),
            layout: &self.query_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: rays.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: hits.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: uniform.as_entire_binding(),
                },
            ],
        });
        QueryBuffers {
            capacity,
            upload,
            rays,
            hits,
            staging,
            uniform,
            bind_group,
        }
    }

    /// Uploads `bvh` for `traversal`: the wide walk gets the wide BVH's nodes in place of the
    /// BVH2's, the hardware walk the device's acceleration structure too.
    pub fn upload(&self, bvh: &Bvh, traversal: Traversal) -> Result<GpuBvh> {
        self.upload_split(bvh, None, traversal)
    }

    /// `upload` with storage bindings of at most `max_binding_bytes` (None: the device's
    /// limit); a small value splits a small mesh as a huge one is split anywhere.
    pub fn upload_split(
        &self,
        bvh: &Bvh,
        max_binding_bytes: Option<u64>,
        traversal: Traversal,
    ) -> Result<GpuBvh> {
        let hardware = traversal == Traversal::Hardware;
        let wide = (traversal == Traversal::Wide)
            .then(|| WideBvh::collapse(bvh))
            .transpose()?;
        let chunks = self
            .gpu
            .mesh_chunks(bvh, wide.as_ref(), max_binding_bytes)?;
        let layout = &self.layouts(hardware)?.0;
        let g = GpuBvh::upload(
            &self.gpu,
            layout,
            bvh,
            wide.as_ref(),
            None,
            chunks,
            hardware,
        )?;
        self.gpu.take_error()?;
        Ok(g)
    }

    fn layouts(&self, hardware: bool) -> Result<&(wgpu::BindGroupLayout, wgpu::PipelineLayout)> {
        if hardware {
            self.gpu.require_ray_queries()?;
        }
        Ok(&self.mesh_layouts[usize::from(hardware)])
    }

    fn pipeline(&self, mesh: MeshFeatures, chunks: MeshChunks) -> Result<wgpu::ComputePipeline> {
        let mut cache = self.pipelines.lock().expect("pipeline cache");
        if let Some(p) = cache.get(&(mesh, chunks)) {
            return Ok(p.clone());
        }
        self.gpu.require_traversal(mesh.traversal)?;
        let hardware = mesh.traversal == Traversal::Hardware;
        let subgroup = mesh.traversal == Traversal::Subgroup;
        let p = compute_pipeline(
            &self.gpu.device,
            "trace",
            trace_source(hardware, subgroup),
            &self.layouts(hardware)?.1,
            &mesh_constants(Some(mesh), chunks),
            Checks::Checked,
        )?;
        cache.insert((mesh, chunks), p.clone());
        Ok(p)
    }

    /// Closest hits of `rays` against `gpu_bvh` (uploaded from `bvh`).
    pub fn trace(
        &self,
        bvh: &Bvh,
        gpu_bvh: &GpuBvh,
        traversal: Option<Traversal>,
        rays: &Rays,
    ) -> Result<Hits> {
        rays.validate()?;
        let traversal = traversal.unwrap_or_else(|| self.gpu.default_traversal());
        if !gpu_bvh.supports(traversal) {
            return Err(invalid(format!(
                "traversal '{}' cannot walk this upload: upload the mesh for it \
                 (Tracer::upload with that traversal)",
                traversal.name()
            )));
        }
        check_packet_nodes(traversal, bvh.nodes.len())?;
        let mesh = MeshFeatures {
            traversal,
            bounds: bvh.params.bounds,
        };
        let pipeline = self.pipeline(mesh, gpu_bvh.chunks)?;
        let n = rays.origins.len();
        let mut out = Hits::with_capacity(n);
        if n == 0 {
            return Ok(out);
        }
        let ray_size = std::mem::size_of::<QueryRayGpu>() as u64;
        let hit_size = std::mem::size_of::<QueryHitGpu>() as u64;
        let batch = MAX_BATCH
            .min(self.gpu.limits.max_storage_buffer_binding_size / ray_size)
            .min(n as u64) as usize;
        let mut cached = self.buffers.lock().expect("query buffers");
        if cached.as_ref().is_none_or(|b| b.capacity < batch) {
            *cached = Some(self.make_buffers(batch));
        }
        let bufs = cached.as_ref().expect("made above");
        let max_dim = self.gpu.limits.max_compute_workgroups_per_dimension;
        let mut start = 0;
        let mut chunk: Vec<QueryRayGpu> = Vec::with_capacity(UPLOAD_CHUNK.min(batch));
        while start < n {
            let m = batch.min(n - start);
            self.gpu
                .map_write(&bufs.upload, m as u64 * ray_size, |mut w| {
                    for c in (start..start + m).step_by(UPLOAD_CHUNK) {
                        chunk.clear();
                        chunk.extend((c..(c + UPLOAD_CHUNK).min(start + m)).map(|i| rays.gpu(i)));
                        let at = (c - start) * ray_size as usize;
                        let bytes: &[u8] = bytemuck::cast_slice(&chunk);
                        w.slice(at..at + bytes.len()).copy_from_slice(bytes);
                    }
                })?;
            // A packet walk traces PACKET_RAYS rays in each invocation.
            let lanes = match traversal.in_packets() {
                true => m.div_ceil(PACKET_RAYS as usize),
                false => m,
            };
            let (wx, wy) = dispatch::for_invocations(lanes as u64, max_dim)?;
            let q = QueryGpu {
                count: m as u32,
                _pad: [0; 3],
            };
            self.gpu
                .queue
                .write_buffer(&bufs.uniform, 0, bytemuck::bytes_of(&q));
            let mut enc = self
                .gpu
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("trace"),
                });
            enc.copy_buffer_to_buffer(&bufs.upload, 0, &bufs.rays, 0, m as u64 * ray_size);
            {
                let mut p = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("trace"),
                    timestamp_writes: None,
                });
                p.set_pipeline(&pipeline);
                p.set_bind_group(0, &bufs.bind_group, &[]);
                p.set_bind_group(3, &gpu_bvh.bind_group, &[]);
                p.dispatch_workgroups(wx, wy, 1);
            }
            let bytes = m as u64 * hit_size;
            enc.copy_buffer_to_buffer(&bufs.hits, 0, &bufs.staging, 0, bytes);
            self.gpu.queue.submit([enc.finish()]);
            self.gpu.map_read(&bufs.staging, bytes, |b| {
                match bytemuck::try_cast_slice(b) {
                    Ok(raw) => out.extend_gpu(raw),
                    // A mapping is aligned far beyond 4 bytes on every driver seen; if not, copy.
                    Err(_) => out.extend_gpu(&bytemuck::pod_collect_to_vec::<u8, QueryHitGpu>(b)),
                }
            })?;
            start += m;
        }
        if out
            .prim
            .iter()
            .any(|&p| p != NO_PRIM && p >= bvh.stats.triangles)
        {
            return Err(Error::Device(
                "the GPU returned a face index past the mesh: a corrupted result".into(),
            ));
        }
        Ok(out)
    }
}
