//! A BVH on the GPU: the node and triangle buffers and their bind group (group 3 of every pass
//! that traces meshes).

use super::types::{NodeGpu, TriGpu};
use super::Gpu;
use crate::bvh::{Bvh, Traversal};
use crate::error::{Error, Result};
use wgpu::util::DeviceExt;

pub struct GpuBvh {
    pub nodes: wgpu::Buffer,
    pub tris: wgpu::Buffer,
    pub bind_group: wgpu::BindGroup,
    pub bytes: u64,
}

impl Gpu {
    /// The faster traversal on this kind of device (BENCHMARKS.md has the figures).
    pub fn default_traversal(&self) -> Traversal {
        Traversal::Stack
    }
}

fn checked(gpu: &Gpu, what: &str, bytes: u64, triangles: usize) -> Result<()> {
    let max = gpu.limits.max_storage_buffer_binding_size;
    if bytes > max {
        return Err(Error::InvalidArgument(format!(
            "the mesh's {what} need {bytes} bytes ({triangles} triangles), more than the {max} \
             bytes '{}' allows in one storage binding: use a smaller mesh (about {} triangles \
             fit) or a device with a larger limit",
            gpu.info.name,
            max / std::mem::size_of::<TriGpu>() as u64
        )));
    }
    Ok(())
}

impl GpuBvh {
    /// Uploads `bvh`; `materials[prim]` is each face's material (None: all 0).
    pub fn upload(
        gpu: &Gpu,
        layout: &wgpu::BindGroupLayout,
        bvh: &Bvh,
        materials: Option<&[u32]>,
    ) -> Result<GpuBvh> {
        let mut tris = bvh.tris.clone();
        if let Some(m) = materials {
            for t in &mut tris {
                t.material = m[t.prim as usize];
            }
        }
        let nb = std::mem::size_of_val(bvh.nodes.as_slice()) as u64;
        let tb = std::mem::size_of_val(tris.as_slice()) as u64;
        checked(gpu, "triangles", tb, tris.len())?;
        checked(gpu, "BVH nodes", nb, tris.len())?;
        Ok(Self::from_slices(gpu, layout, &bvh.nodes, &tris))
    }

    /// A placeholder for scenes without meshes: the pipelines bind group 3 even when the code
    /// that reads it is compiled out.
    pub fn empty(gpu: &Gpu, layout: &wgpu::BindGroupLayout) -> GpuBvh {
        Self::from_slices(gpu, layout, &[NodeGpu::default()], &[TriGpu::default()])
    }

    fn from_slices(
        gpu: &Gpu,
        layout: &wgpu::BindGroupLayout,
        nodes: &[NodeGpu],
        tris: &[TriGpu],
    ) -> GpuBvh {
        let buf = |label, contents: &[u8]| {
            gpu.device
                .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents,
                    usage: wgpu::BufferUsages::STORAGE,
                })
        };
        let nodes_buf = buf("bvh nodes", bytemuck::cast_slice(nodes));
        let tris_buf = buf("bvh triangles", bytemuck::cast_slice(tris));
        let bind_group = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mesh"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: nodes_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: tris_buf.as_entire_binding(),
                },
            ],
        });
        GpuBvh {
            bytes: nodes_buf.size() + tris_buf.size(),
            nodes: nodes_buf,
            tris: tris_buf,
            bind_group,
        }
    }
}
