//! Graded refresh rates, the GPU side: each frame plans its peripheral blocks on the host from
//! every group's rate (`schedule::rates`: eccentricity, adaptive refresh's motion scores of the
//! last frame, a saccade's refresh), lists them for the primary pass, and with adaptive refresh
//! has the gather score the groups again for the next one.

use super::buffers::{readback_buffer, storage_buffer};
use super::feature::{FrameCx, FrameFeature};
use super::stats::FrameStats;
use crate::error::Result;
use crate::gpu::prelude::Const;
use crate::gpu::types::FrameGpu;
use crate::gpu::Gpu;
use crate::schedule::rates::{BlockPlan, Credits, Eccentric, Rates, SaccadeRefresh};
use crate::schedule::{adaptive, FramePlan, Schedule};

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

/// The frame's listed blocks (written by the host; bound with every target): a block bit and a
/// list entry per pixel, for the smallest blocks and a saccade that lists every block, so
/// `configure` never reallocates it.
pub fn block_list(gpu: &Gpu, pixels_n: u64) -> Result<wgpu::Buffer> {
    let bytes = (pixels_n + pixels_n.div_ceil(32)) * 4;
    storage_buffer(gpu, "block list", bytes, wgpu::BufferUsages::COPY_DST)
}

/// The groups' motion scores (written by the gather; cleared before each frame) and their copy
/// for the host. Made with reprojection, which binds them.
#[derive(Clone)]
pub struct ScoreBuffers {
    pub scores: wgpu::Buffer,
    readback: wgpu::Buffer,
}

impl ScoreBuffers {
    pub fn new(gpu: &Gpu, pixels_n: u64) -> Result<ScoreBuffers> {
        // A score per pixel (groups <= blocks <= pixels).
        let copy = wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC;
        Ok(ScoreBuffers {
            scores: storage_buffer(gpu, "group scores", pixels_n * 4, copy)?,
            readback: readback_buffer(gpu, "group scores readback", pixels_n * 4),
        })
    }
}

/// The primary and resolve dispatches' invocations for a frame whose uniform is `frame`: the
/// listed blocks' where the frame lists them, the schedule's otherwise.
pub fn unit_invocations(s: &Schedule, frame: &FrameGpu) -> u64 {
    match frame.listed {
        0 => s.invocations(),
        _ => s.listed_invocations(frame.units),
    }
}

/// What a frame of graded rates did besides its blocks: for `stats()`.
#[derive(Debug, Clone, Copy, Default)]
struct Spent {
    /// Pixels the frame scheduled (fovea included).
    scheduled: u64,
    /// Of those, the pixels a saccade's refresh added.
    saccade_pixels: u64,
}

/// What the eccentricity rates depend on between frames: the gaze (its bits) and the fovea's
/// origin.
type EccentricKey = ((u32, u32), (i32, i32));

pub struct RateRefresh {
    list: wgpu::Buffer,
    /// Adaptive refresh's scores (None without it).
    scores: Option<ScoreBuffers>,
    /// Each group's credit and place in its cycle.
    credits: Credits,
    saccade: SaccadeRefresh,
    /// Whether the readback holds the last frame's scores.
    scores_ready: bool,
    /// Score bytes of this configuration's groups.
    score_bytes: u64,
    /// The eccentricity model's geometry (None for uniform rates), and its last rates with
    /// the gaze and fovea they are for.
    eccentric: Option<Eccentric>,
    last: Option<(EccentricKey, Vec<f32>)>,
    spent: Spent,
}

impl RateRefresh {
    /// Starts afresh for `s`: the credits and phases are per group of this schedule.
    pub fn new(s: &Schedule, list: &wgpu::Buffer, scores: Option<&ScoreBuffers>) -> RateRefresh {
        RateRefresh {
            list: list.clone(),
            scores: scores.cloned(),
            credits: Credits::new(s),
            saccade: SaccadeRefresh::default(),
            scores_ready: false,
            score_bytes: u64::from(s.groups.0 * s.groups.1) * 4,
            eccentric: (s.config.rates == Rates::Eccentricity).then(|| Eccentric::new(s)),
            last: None,
            spent: Spent::default(),
        }
    }

    /// Each group's base rate: 1, or its eccentricity rate (kept while the gaze and the fovea
    /// stay where they are).
    fn base(&mut self, s: &Schedule, plan: &FramePlan, gaze: (f32, f32)) -> Vec<f32> {
        let Some(model) = &self.eccentric else {
            return vec![1.0; (s.groups.0 * s.groups.1) as usize];
        };
        let key: EccentricKey = ((gaze.0.to_bits(), gaze.1.to_bits()), plan.fovea_origin);
        match &self.last {
            Some((k, r)) if *k == key => r.clone(),
            _ => {
                let r = model.rates(s, plan, gaze);
                self.last = Some((key, r.clone()));
                r
            }
        }
    }

    fn write(&self, gpu: &Gpu, blocks: &BlockPlan) {
        gpu.queue
            .write_buffer(&self.list, 0, bytemuck::cast_slice(&blocks.bits));
        let at = (blocks.bits.len() * 4) as u64;
        gpu.queue
            .write_buffer(&self.list, at, bytemuck::cast_slice(&blocks.units));
    }
}

impl FrameFeature for RateRefresh {
    /// Plans the frame's blocks from the rates (and the last frame's scores, once there are
    /// some) and writes them for the GPU.
    fn upload(&mut self, cx: &FrameCx, frame: &mut FrameGpu) -> Result<()> {
        let (s, gpu) = (cx.schedule, cx.gpu);
        let scores = match (&self.scores, self.scores_ready) {
            (Some(b), true) => {
                let bytes = gpu.read_buffer(&b.readback, self.score_bytes)?;
                Some(bytemuck::pod_collect_to_vec::<u8, u32>(&bytes))
            }
            _ => None,
        };
        let mut rates = self.base(s, cx.plan, cx.gaze);
        if s.config.adaptive {
            rates = adaptive::rates(&rates, scores.as_deref());
        }
        let mut extra = 0;
        if s.config.saccade_refresh {
            let f = self.saccade.frame(s, cx.saccade);
            extra = f.extra;
            if f.paused {
                // The landing frame traced these frames' blocks already: no credit accrues.
                rates.iter_mut().for_each(|r| *r = 0.0);
            }
        }
        let blocks = self.credits.plan(s, cx.plan, &rates, extra);
        self.write(gpu, &blocks);
        self.spent = Spent {
            scheduled: s.fovea_pixels(cx.plan) + blocks.pixels,
            saccade_pixels: blocks.extra_pixels,
        };
        frame.listed = 1;
        frame.units = blocks.units.len() as u32;
        frame.scored = u32::from(self.scores.is_some());
        Ok(())
    }

    fn before(&self, enc: &mut wgpu::CommandEncoder) {
        if let Some(b) = &self.scores {
            enc.clear_buffer(&b.scores, 0, Some(self.score_bytes));
        }
    }

    fn after(&self, enc: &mut wgpu::CommandEncoder) {
        if let Some(b) = &self.scores {
            enc.copy_buffer_to_buffer(&b.scores, 0, &b.readback, 0, self.score_bytes);
        }
    }

    fn submitted(&mut self) {
        self.scores_ready = self.scores.is_some();
    }

    fn scheduled_pixels(&self) -> Option<u64> {
        Some(self.spent.scheduled)
    }

    fn describe(&self, stats: &mut FrameStats) {
        stats.saccade_rays = self.spent.saccade_pixels;
    }
}
