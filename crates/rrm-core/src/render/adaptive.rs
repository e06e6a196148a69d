//! Adaptive refresh (`configure(adaptive=True)`, with reprojection), the GPU side: each frame
//! plans its blocks from the groups' scores of the last frame (`schedule::adaptive`), lists them
//! for the primary pass, and has the gather score the groups again for the next one.

use super::buffers::{readback_buffer, storage_buffer};
use super::feature::{FrameCx, FrameFeature};
use crate::error::Result;
use crate::gpu::prelude::Const;
use crate::gpu::types::FrameGpu;
use crate::gpu::Gpu;
use crate::schedule::adaptive::Adaptive;
use crate::schedule::Schedule;

/// A group's score (schedule/adaptive.rs), added per pixel by the gather: how far it moved in
/// pixels, capped; a gap it filled; a hole it left.
pub const MOTION_SCORE_CAP: u32 = 16;
pub const GAP_SCORE: u32 = 8;
pub const HOLE_SCORE: u32 = 16;

/// The constants adaptive refresh's shader code shares with this file.
pub const CONSTS: &[Const] = &[
    Const::u32("MOTION_SCORE_CAP", MOTION_SCORE_CAP),
    Const::u32("GAP_SCORE", GAP_SCORE),
    Const::u32("HOLE_SCORE", HOLE_SCORE),
];

/// The frame's blocks (written by the host), the groups' scores (by the gather; cleared before
/// each frame) and their copy for the host. Made with reprojection, which binds them.
#[derive(Clone)]
pub struct AdaptiveBuffers {
    pub list: wgpu::Buffer,
    pub scores: wgpu::Buffer,
    readback: wgpu::Buffer,
}

impl AdaptiveBuffers {
    pub fn new(gpu: &Gpu, pixels_n: u64) -> Result<AdaptiveBuffers> {
        // Sized for the smallest blocks: a block bit and a list entry per pixel, a score per
        // pixel (groups <= blocks <= pixels), so `configure` never reallocates them.
        let list_bytes = (pixels_n + pixels_n.div_ceil(32)) * 4;
        let list = storage_buffer(gpu, "block list", list_bytes, wgpu::BufferUsages::COPY_DST)?;
        let copy = wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC;
        Ok(AdaptiveBuffers {
            list,
            scores: storage_buffer(gpu, "group scores", pixels_n * 4, copy)?,
            readback: readback_buffer(gpu, "group scores readback", pixels_n * 4),
        })
    }
}

pub struct AdaptiveRefresh {
    buffers: AdaptiveBuffers,
    /// Each group's credit and place in its cycle.
    state: Adaptive,
    /// Whether the readback holds the last frame's scores.
    scores_ready: bool,
    /// Score bytes of this configuration's groups.
    score_bytes: u64,
    /// Pixels the last upload scheduled (fovea included).
    scheduled: u64,
}

impl AdaptiveRefresh {
    /// Starts afresh for `s`: the credits and phases are per group of this schedule.
    pub fn new(s: &Schedule, buffers: &AdaptiveBuffers) -> AdaptiveRefresh {
        AdaptiveRefresh {
            buffers: buffers.clone(),
            state: Adaptive::new(s),
            scores_ready: false,
            score_bytes: u64::from(s.groups.0 * s.groups.1) * 4,
            scheduled: 0,
        }
    }
}

impl FrameFeature for AdaptiveRefresh {
    /// Plans the frame's blocks from the last frame's scores (once there are some) and writes
    /// them for the GPU.
    fn upload(&mut self, cx: &FrameCx, frame: &mut FrameGpu) -> Result<()> {
        let (s, gpu) = (cx.schedule, cx.gpu);
        let scores = match self.scores_ready {
            true => {
                let bytes = gpu.read_buffer(&self.buffers.readback, self.score_bytes)?;
                Some(bytemuck::pod_collect_to_vec::<u8, u32>(&bytes))
            }
            false => None,
        };
        let blocks = self.state.plan(s, scores.as_deref());
        let list = &self.buffers.list;
        gpu.queue
            .write_buffer(list, 0, bytemuck::cast_slice(&blocks.bits));
        let at = (blocks.bits.len() * 4) as u64;
        gpu.queue
            .write_buffer(list, at, bytemuck::cast_slice(&blocks.units));
        let mut pixels = s.fovea_pixels(cx.plan);
        for &u in &blocks.units {
            let (bx, by) = (i64::from(u & 0xFFFF), i64::from(u >> 16));
            if !s.in_fovea(cx.plan, bx, by) {
                pixels += s.block_pixels(bx, by);
            }
        }
        self.scheduled = pixels;
        frame.adaptive = 1;
        frame.units = blocks.units.len() as u32;
        Ok(())
    }

    fn before(&self, enc: &mut wgpu::CommandEncoder) {
        enc.clear_buffer(&self.buffers.scores, 0, Some(self.score_bytes));
    }

    fn after(&self, enc: &mut wgpu::CommandEncoder) {
        let b = &self.buffers;
        enc.copy_buffer_to_buffer(&b.scores, 0, &b.readback, 0, self.score_bytes);
    }

    fn submitted(&mut self) {
        self.scores_ready = true;
    }

    fn scheduled_pixels(&self) -> Option<u64> {
        Some(self.scheduled)
    }
}
