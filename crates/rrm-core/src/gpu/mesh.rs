//! A BVH on the GPU: the node and triangle buffers and their bind group (group 3 of every pass
//! that traces meshes). A mesh too large for one storage binding is split over several
//! (shaders/common/mesh.wgsl finds the chunk of an index with a shift).

use super::accel::Accel;
use super::pipelines::TLAS_BINDING;
use super::types::{NodeGpu, TriGpu};
use super::Gpu;
use crate::bvh::{Bvh, Traversal, WideBvh};
use crate::error::{Error, Result};
use std::borrow::Cow;
use wgpu::util::DeviceExt;

/// Bindings per array (nodes, triangles) in group 3; mesh.wgsl declares this many of each.
pub const MAX_MESH_CHUNKS: usize = 4;
/// The largest chunk shift: indices are u32 and 1 << 31 is the last power of two they hold.
const MAX_SHIFT: u32 = 31;

/// How a mesh's arrays are split over bindings: chunk c of the nodes holds the nodes from
/// c << node_shift on. `split` is false when both arrays fit one binding each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MeshChunks {
    pub split: bool,
    pub node_shift: u32,
    pub tri_shift: u32,
}

impl Default for MeshChunks {
    fn default() -> Self {
        MeshChunks {
            split: false,
            node_shift: MAX_SHIFT,
            tri_shift: MAX_SHIFT,
        }
    }
}

/// The largest power of two of `elem`-byte elements that fits `limit` bytes, as a shift.
fn shift_for(limit: u64, elem: usize) -> u32 {
    let n = (limit / elem as u64).max(1);
    (63 - n.leading_zeros()).min(MAX_SHIFT)
}

impl MeshChunks {
    /// The split of `nodes` nodes and `tris` triangles for bindings of at most `limit` bytes;
    /// fails, naming the limit, when even MAX_MESH_CHUNKS bindings cannot hold them.
    pub fn for_limit(limit: u64, nodes: usize, tris: usize, device: &str) -> Result<MeshChunks> {
        let node_shift = shift_for(limit, std::mem::size_of::<NodeGpu>());
        let tri_shift = shift_for(limit, std::mem::size_of::<TriGpu>());
        let chunks = |n: usize, shift: u32| n.div_ceil(1usize << shift);
        let (cn, ct) = (chunks(nodes, node_shift), chunks(tris, tri_shift));
        if cn.max(ct) > MAX_MESH_CHUNKS {
            let fit = MAX_MESH_CHUNKS << tri_shift;
            return Err(Error::InvalidArgument(format!(
                "the mesh needs {ct} bindings of triangles and {cn} of BVH nodes ({tris} \
                 triangles, {nodes} nodes), more than the {MAX_MESH_CHUNKS} of at most {limit} \
                 bytes each that rrm uses on '{device}': use a smaller mesh (about {fit} \
                 triangles fit) or a device with a larger storage-binding limit"
            )));
        }
        Ok(MeshChunks {
            split: cn > 1 || ct > 1,
            node_shift,
            tri_shift,
        })
    }
}

pub struct GpuBvh {
    /// Every buffer bound in group 3 (each chunk of nodes, then of triangles).
    buffers: Vec<wgpu::Buffer>,
    pub bind_group: wgpu::BindGroup,
    pub bytes: u64,
    pub chunks: MeshChunks,
    /// The device's acceleration structure, for `Traversal::Hardware`.
    accel: Option<Accel>,
    /// The node bindings hold the wide BVH (`Traversal::Wide`), not the BVH2.
    wide: bool,
}

/// What the node bindings hold: the BVH2's nodes, or with `wide` its wide BVH's, two 32-byte
/// slots a node (bvh/wide.rs).
fn node_slots<'a>(bvh: &'a Bvh, wide: Option<&WideBvh>) -> Cow<'a, [NodeGpu]> {
    wide.map_or(Cow::Borrowed(&bvh.nodes), |w| Cow::Owned(w.slots()))
}

impl Gpu {
    /// The faster traversal on this kind of device for rays in no particular order, what
    /// "auto" picks for them. On lavapipe the ordered stack beats the stackless walk and the
    /// ray queries in every measured row (BENCHMARKS.md, "Meshes") and ties with the wide BVH
    /// (0.99-1.01x, "A wide BVH"), which also takes no sphere bounds; no other kind has been
    /// measured yet, so it stays the stack everywhere.
    pub fn default_traversal(&self) -> Traversal {
        Traversal::Stack
    }

    /// What "auto" picks where neighbouring rays come together (the renderer's primary pass,
    /// `rrm.trace(coherent=True)`): on lavapipe packets of rays in one invocation, which beat
    /// the stack there while the subgroups' packets did not (BENCHMARKS.md, "Packets of
    /// coherent rays"); elsewhere, unmeasured, `default_traversal`. The renderer's secondary
    /// rays keep the stack walk (`Traversal::incoherent`).
    pub fn coherent_traversal(&self) -> Traversal {
        match self.info.device_type {
            wgpu::DeviceType::Cpu => Traversal::Packet,
            _ => self.default_traversal(),
        }
    }

    /// What "auto" picks for `rrm.trace(coherent=True)`: on lavapipe the packet walk entering
    /// inner nodes by the packet's interval, faster there for a caller's image rays, while the
    /// renderer's primary pass measured faster with each ray's own box tests (BENCHMARKS.md,
    /// "An interval test for the packet"); elsewhere `coherent_traversal`.
    pub fn coherent_query_traversal(&self) -> Traversal {
        match self.coherent_traversal() {
            Traversal::Packet => Traversal::Interval,
            t => t,
        }
    }

    /// How `bvh` (or its `wide` BVH's nodes, for `Traversal::Wide`) is split over this device's
    /// storage bindings (`limit` overrides the device's binding size, for tests of the split on
    /// small meshes).
    pub fn mesh_chunks(
        &self,
        bvh: &Bvh,
        wide: Option<&WideBvh>,
        limit: Option<u64>,
    ) -> Result<MeshChunks> {
        let max = self.limits.max_storage_buffer_binding_size;
        MeshChunks::for_limit(
            limit.map_or(max, |l| l.min(max)),
            node_slots(bvh, wide).len(),
            bvh.tris.len(),
            &self.info.name,
        )
    }
}

impl GpuBvh {
    /// Uploads `bvh` (with `wide`, its wide BVH's nodes in place of its own) split as `chunks`
    /// says; `materials[prim]` is each face's material (None: all 0). With `hardware` it also
    /// builds the device's acceleration structure (the layout must be `mesh_layout(device,
    /// true)`).
    pub fn upload(
        gpu: &Gpu,
        layout: &wgpu::BindGroupLayout,
        bvh: &Bvh,
        wide: Option<&WideBvh>,
        materials: Option<&[u32]>,
        chunks: MeshChunks,
        hardware: bool,
    ) -> Result<GpuBvh> {
        let mut tris = bvh.tris.clone();
        if let Some(m) = materials {
            for t in &mut tris {
                t.material = m[t.prim as usize];
            }
        }
        let split = |n: usize, shift: u32| {
            if chunks.split {
                1usize << shift
            } else {
                n.max(1)
            }
        };
        let accel = if hardware {
            Some(Accel::build(gpu, &tris)?)
        } else {
            None
        };
        let nodes = node_slots(bvh, wide);
        let mut g = Self::from_chunks(
            gpu,
            layout,
            nodes.chunks(split(nodes.len(), chunks.node_shift)),
            tris.chunks(split(tris.len(), chunks.tri_shift)),
            chunks,
            accel,
        );
        g.wide = wide.is_some();
        Ok(g)
    }

    /// A placeholder for scenes without meshes: the pipelines bind group 3 even when the code
    /// that reads it is compiled out.
    pub fn empty(gpu: &Gpu, layout: &wgpu::BindGroupLayout) -> GpuBvh {
        Self::from_chunks(
            gpu,
            layout,
            [[NodeGpu::default()].as_slice()].into_iter(),
            [[TriGpu::default()].as_slice()].into_iter(),
            MeshChunks::default(),
            None,
        )
    }

    fn from_chunks<'a>(
        gpu: &Gpu,
        layout: &wgpu::BindGroupLayout,
        nodes: impl Iterator<Item = &'a [NodeGpu]>,
        tris: impl Iterator<Item = &'a [TriGpu]>,
        chunks: MeshChunks,
        accel: Option<Accel>,
    ) -> GpuBvh {
        let buf = |label: &str, contents: &[u8]| {
            gpu.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents,
                    usage: wgpu::BufferUsages::STORAGE,
                })
        };
        let nodes: Vec<_> = nodes
            .map(|c| buf("bvh nodes", bytemuck::cast_slice(c)))
            .collect();
        let tris: Vec<_> = tris
            .map(|c| buf("bvh triangles", bytemuck::cast_slice(c)))
            .collect();
        // Unused chunk bindings repeat the first chunk: never read, but every binding needs a
        // buffer.
        let mut entries: Vec<_> = (0..MAX_MESH_CHUNKS)
            .flat_map(|c| {
                let n = nodes.get(c).unwrap_or(&nodes[0]);
                let t = tris.get(c).unwrap_or(&tris[0]);
                [
                    wgpu::BindGroupEntry {
                        binding: 2 * c as u32,
                        resource: n.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2 * c as u32 + 1,
                        resource: t.as_entire_binding(),
                    },
                ]
            })
            .collect();
        if let Some(a) = &accel {
            entries.push(wgpu::BindGroupEntry {
                binding: TLAS_BINDING,
                resource: a.tlas.as_binding(),
            });
        }
        let bind_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mesh"),
            layout,
            entries: &entries,
        });
        let buffers: Vec<_> = nodes.into_iter().chain(tris).collect();
        GpuBvh {
            bytes: buffers.iter().map(|b| b.size()).sum(),
            buffers,
            bind_group,
            chunks,
            accel,
            wide: false,
        }
    }

    /// Storage buffers this mesh occupies (one per chunk of each array).
    pub fn buffer_count(&self) -> usize {
        self.buffers.len()
    }

    /// Whether it has the device's acceleration structure (`Traversal::Hardware`).
    pub fn has_accel(&self) -> bool {
        self.accel.is_some()
    }

    /// Whether `traversal` can walk what was uploaded: the wide walk reads only wide nodes,
    /// the others only the BVH2's, and the hardware walk needs the acceleration structure.
    pub fn supports(&self, traversal: Traversal) -> bool {
        match traversal {
            Traversal::Wide => self.wide,
            Traversal::Hardware => self.has_accel(),
            Traversal::Stack
            | Traversal::Stackless
            | Traversal::Subgroup
            | Traversal::Packet
            | Traversal::Interval => !self.wide,
        }
    }
}
