//! The device's own acceleration structure for a mesh (Traversal::Hardware): one BLAS over the
//! BVH's triangles in BVH order (so a ray query's primitive index addresses the same triangle
//! buffer the WGSL traversal uses) under a one-instance TLAS. Built once, on the GPU.
//!
//! The BLAS holds each triangle's bounding box (procedural AABB geometry), not the triangle:
//! the hardware walks the tree and the shader tests the candidates with rrm's own watertight
//! triangle test. Lavapipe's triangle geometry let 3,284 of 1.2M rays from inside a closed mesh
//! escape (rays aimed at its vertices and edges) and missed rays lying in box faces; the
//! watertightness tests hold with boxes.

use super::types::TriGpu;
use super::Gpu;
use crate::error::{Error, Result};
use wgpu::util::DeviceExt;

pub struct Accel {
    pub tlas: wgpu::Tlas,
    _blas: wgpu::Blas,
    _boxes: wgpu::Buffer,
}

impl Accel {
    pub fn build(gpu: &Gpu, tris: &[TriGpu]) -> Result<Accel> {
        gpu.require_ray_queries()?;
        let count = u32::try_from(tris.len())
            .map_err(|_| Error::InvalidArgument("too many triangles for one BLAS".into()))?;
        let boxes: Vec<[f32; 6]> = tris.iter().map(padded_box).collect();
        let dev = &gpu.device;
        let aabbs = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("blas boxes"),
            contents: bytemuck::cast_slice(&boxes),
            usage: wgpu::BufferUsages::BLAS_INPUT,
        });
        let size = wgpu::BlasAABBGeometrySizeDescriptor {
            primitive_count: count,
            flags: wgpu::AccelerationStructureGeometryFlags::OPAQUE,
        };
        let blas = dev.create_blas(
            &wgpu::CreateBlasDescriptor {
                label: Some("mesh"),
                flags: wgpu::AccelerationStructureFlags::PREFER_FAST_TRACE,
                update_mode: wgpu::AccelerationStructureUpdateMode::Build,
            },
            wgpu::BlasGeometrySizeDescriptors::AABBs {
                descriptors: vec![size.clone()],
            },
        );
        let mut tlas = dev.create_tlas(&wgpu::CreateTlasDescriptor {
            label: Some("mesh"),
            max_instances: 1,
            flags: wgpu::AccelerationStructureFlags::PREFER_FAST_TRACE,
            update_mode: wgpu::AccelerationStructureUpdateMode::Build,
        });
        // The mesh is already in world space: the identity, rows of a 3x4 matrix.
        let identity = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        tlas[0] = Some(wgpu::TlasInstance::new(&blas, identity, 0, 0xff));
        let mut enc = dev.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("acceleration structures"),
        });
        let entry = wgpu::BlasBuildEntry {
            blas: &blas,
            geometry: wgpu::BlasGeometries::AabbGeometries(vec![wgpu::BlasAabbGeometry {
                size: &size,
                stride: std::mem::size_of::<[f32; 6]>() as u64,
                aabb_buffer: &aabbs,
                primitive_offset: 0,
            }]),
        };
        enc.build_acceleration_structures(std::iter::once(&entry), std::iter::once(&tlas));
        gpu.queue.submit([enc.finish()]);
        gpu.wait()?;
        Ok(Accel {
            tlas,
            _blas: blas,
            _boxes: aabbs,
        })
    }
}

/// A triangle's box, widened by 2^-20 of its largest coordinate (and a hair more): the hardware's
/// box test need not be robust, and a ray lying in a face of the tight box, or a flat triangle's
/// zero-thickness box, must still reach the shader's exact test.
fn padded_box(t: &TriGpu) -> [f32; 6] {
    let (a, b, c) = (
        glam::Vec3::from(t.v0),
        glam::Vec3::from(t.v1),
        glam::Vec3::from(t.v2),
    );
    let (lo, hi) = (a.min(b).min(c), a.max(b).max(c));
    let pad = glam::Vec3::splat(lo.abs().max(hi.abs()).max_element() * BOX_PAD + f32::MIN_POSITIVE);
    let (lo, hi) = (lo - pad, hi + pad);
    [lo.x, lo.y, lo.z, hi.x, hi.y, hi.z]
}

/// Relative padding of the boxes (2^-20: far above f32 rounding, far below any triangle).
const BOX_PAD: f32 = 1.0 / (1u32 << 20) as f32;
