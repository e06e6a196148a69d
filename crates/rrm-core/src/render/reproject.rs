//! Reprojection's GPU state (shaders/reproject_*.wgsl), made the first time it is turned on: a
//! second persistent target, so a reprojecting frame reads the newest one and writes the other
//! (a gather cannot move pixels in place); the scatter's landing buffer; the hole list; and the
//! indirect arguments of the primary and resolve passes, which the gather grows by the holes.

use super::buffers::{bind_buffers, readback_buffer, storage_buffer, Shared, Target};
use crate::error::Result;
use crate::gpu::dispatch;
use crate::gpu::types::{SPREAD, WG};
use crate::gpu::Gpu;
use crate::schedule::adaptive::Adaptive;
use crate::schedule::{FramePlan, Schedule};

pub struct Reprojection {
    /// The second target.
    pub alt: Target,
    /// The primary and resolve passes' workgroups [x, 1, 1].
    pub args: wgpu::Buffer,
    /// Group 3 of the reprojection passes: `[0]` reads the bundle's target (the frame writes
    /// `alt`), `[1]` reads `alt`.
    pub groups: [wgpu::BindGroup; 2],
    // Held with the bind groups that use them.
    /// Cleared before each reprojecting frame's scatter (0 is empty).
    pub landing: wgpu::Buffer,
    /// Adaptive refresh: the frame's blocks (written by the host), the groups' scores (by the
    /// gather; cleared before each frame) and their copy for the host.
    pub list: wgpu::Buffer,
    pub scores: wgpu::Buffer,
    pub scores_readback: wgpu::Buffer,
    _holes: wgpu::Buffer,
}

impl Reprojection {
    /// Gives `target` (the bundle's) its surface record and makes the rest.
    pub fn new(
        gpu: &Gpu,
        layout: &wgpu::BindGroupLayout,
        shared: &Shared,
        target: &mut Target,
        pixels_n: u64,
    ) -> Result<Reprojection> {
        let holes = storage_buffer(gpu, "holes", pixels_n * 4, wgpu::BufferUsages::empty())?;
        // Sized for the smallest blocks: a block bit and a list entry per pixel, a score per
        // pixel (groups <= blocks <= pixels), so `configure` never reallocates them.
        let list_bytes = (pixels_n + pixels_n.div_ceil(32)) * 4;
        let list = storage_buffer(gpu, "block list", list_bytes, wgpu::BufferUsages::COPY_DST)?;
        let copy = wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC;
        let scores = storage_buffer(gpu, "group scores", pixels_n * 4, copy)?;
        let shared = Shared {
            holes: &holes,
            list: &list,
            ..*shared
        };
        target.with_surface(gpu, &shared, pixels_n)?;
        let mut alt = Target::new(gpu, &shared, pixels_n)?;
        alt.with_surface(gpu, &shared, pixels_n)?;
        let landing = storage_buffer(gpu, "landing", pixels_n * 8, wgpu::BufferUsages::COPY_DST)?;
        let args = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("hole dispatch args"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::INDIRECT
                | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let group = |prev: &Target| {
            let buffers = [
                &prev.pixels,
                &prev.last,
                &prev.surface,
                &landing,
                &args,
                &scores,
            ];
            bind_buffers(gpu, "reproject", layout, &buffers)
        };
        let groups = [group(target), group(&alt)];
        Ok(Reprojection {
            alt,
            args,
            groups,
            _holes: holes,
            landing,
            scores_readback: readback_buffer(gpu, "group scores readback", pixels_n * 4),
            list,
            scores,
        })
    }
}

/// What an adaptive frame's upload wrote.
pub struct AdaptiveUpload {
    /// Blocks listed, groups scored, and the pixels scheduled (fovea included).
    pub units: u32,
    pub groups: u32,
    pub pixels: u64,
}

impl Reprojection {
    /// Plans an adaptive frame's blocks from the last frame's scores (when `scores_ready`) and
    /// writes them for the GPU.
    pub fn upload_blocks(
        &self,
        gpu: &Gpu,
        a: &mut Adaptive,
        s: &Schedule,
        plan: &FramePlan,
        scores_ready: bool,
    ) -> Result<AdaptiveUpload> {
        let groups = s.groups.0 * s.groups.1;
        let scores = match scores_ready {
            true => {
                let bytes = gpu.read_buffer(&self.scores_readback, u64::from(groups) * 4)?;
                Some(bytemuck::pod_collect_to_vec::<u8, u32>(&bytes))
            }
            false => None,
        };
        let blocks = a.plan(s, scores.as_deref());
        gpu.queue
            .write_buffer(&self.list, 0, bytemuck::cast_slice(&blocks.bits));
        let at = (blocks.bits.len() * 4) as u64;
        gpu.queue
            .write_buffer(&self.list, at, bytemuck::cast_slice(&blocks.units));
        let mut pixels = s.fovea_pixels(plan);
        for &u in &blocks.units {
            let (bx, by) = (i64::from(u & 0xFFFF), i64::from(u >> 16));
            if !s.in_fovea(plan, bx, by) {
                pixels += s.block_pixels(bx, by);
            }
        }
        Ok(AdaptiveUpload {
            units: blocks.units.len() as u32,
            groups,
            pixels,
        })
    }
}

/// The scheduled units' workgroups of a reprojecting frame, in one dispatch row (the gather
/// adds the holes' after them): an error where the units and every pixel as a hole would not
/// fit the device's per-dimension limit.
pub fn unit_workgroups(s: &Schedule, max: u32) -> Result<u32> {
    let (x, y) = dispatch::for_invocations(s.invocations(), max)?;
    let block = u64::from(s.config.block.0 * s.config.block.1);
    let pixels = u64::from(s.width) * u64::from(s.height);
    let hole_units = pixels.div_ceil(block);
    let hole_wg = hole_units
        .div_ceil(u64::from(WG))
        .next_multiple_of(u64::from(SPREAD));
    if y > 1 || u64::from(x) + hole_wg > u64::from(max) {
        return Err(crate::error::invalid(format!(
            "reprojection at {} x {} with {} x {} blocks needs {} workgroups in one dispatch \
             row, more than this device's {max}: use larger blocks",
            s.width,
            s.height,
            s.config.block.0,
            s.config.block.1,
            u64::from(x) * u64::from(y) + hole_wg
        )));
    }
    Ok(x)
}
