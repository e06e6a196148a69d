//! What `stats()` reports of a frame: the host's figures at submit, and the GPU's counters and
//! timestamps, read back only when asked for.

use super::timing::Timer;
use crate::error::Result;
use crate::gaze::Followed;
use crate::gpu::types::{ControlGpu, MAX_LEVELS};
use crate::gpu::Gpu;
use crate::schedule::{FramePlan, Schedule};

/// What the last rendered frame did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrameStats {
    /// "rrm" for `step()`, "full" for `render_full()`.
    pub kind: &'static str,
    pub frame: u64,
    pub primary_rays: u64,
    /// Rays traced by secondary level 1, 2, ... (counted on the GPU).
    pub secondary_rays: Vec<u64>,
    pub dropped_rays: u64,
    /// Pixels reprojection left empty (disocclusions, the screen edge), traced this frame;
    /// included in `primary_rays`.
    pub holes: u64,
    /// Pixels reprojection gave a neighbour's source: where a surface spread out (the warp: the
    /// left neighbour's source again; the scatter: a gap filled from a neighbour).
    pub filled: u64,
    /// Whether the frame moved its stale pixels (false without reprojection, and for a frame
    /// where neither the camera nor any object moved since the last one that did).
    pub reprojected: bool,
    /// GPU time of each pass, from timestamp queries; empty where the adapter has none.
    pub gpu_ms: Vec<(String, f64)>,
    /// CPU time to schedule, encode and submit the frame.
    pub cpu_ms: f64,
    /// Wall time from the start of the call until the GPU finished the frame.
    pub frame_ms: f64,
    /// The gaze the frame was scheduled with, image pixels.
    pub gaze: (f32, f32),
    /// The traced foveal rectangle, image pixels [x0, y0, x1, y1) clipped to the image; None
    /// when the fovea is empty or off screen.
    pub fovea: Option<[u32; 4]>,
    /// What the attached gaze source gave this frame; None without one.
    pub followed: Option<Followed>,
    /// Whether the frame was encoded during a saccade, as the gaze source reported it (or
    /// `set_saccade` said).
    pub saccade: bool,
    /// During a saccade, the age of the gaze sample that reported it when the frame was
    /// encoded: how late the renderer learnt of it (None without a gaze source).
    pub saccade_age_ms: Option<f64>,
    /// Primary rays a saccade's refresh (`saccade_refresh`) added to the frame, the saccade's
    /// landing frame; included in `primary_rays`.
    pub saccade_rays: u64,
}

impl FrameStats {
    /// Rays the frame traced at every level, primary and secondary.
    pub fn rays(&self) -> u64 {
        self.primary_rays + self.secondary_rays.iter().sum::<u64>()
    }
}

/// What `stats()` needs of the last frame to read its counters and name its passes.
pub struct Pending {
    pub schedule: Schedule,
    pub plan: FramePlan,
    pub labels: Vec<String>,
    /// Pixels the frame scheduled where a feature chose them (the schedule cannot say).
    pub scheduled: Option<u64>,
}

impl Pending {
    /// Completes `stats` from the frame's counters (`control`, copied back with the frame) and
    /// its pass timestamps.
    pub fn read(
        self,
        stats: &mut FrameStats,
        gpu: &Gpu,
        control: &wgpu::Buffer,
        timer: Option<&Timer>,
        depth: u32,
        queue_capacity: u32,
    ) -> Result<()> {
        let size = std::mem::size_of::<ControlGpu>() as u64;
        let c: ControlGpu = bytemuck::pod_read_unaligned(&gpu.read_buffer(control, size)?);
        stats.holes = u64::from(c.holes);
        stats.filled = u64::from(c.filled);
        let scheduled = self
            .scheduled
            .unwrap_or_else(|| self.schedule.traced_pixels(&self.plan));
        stats.primary_rays = scheduled + stats.holes;
        // count[] is what each level tried to queue; past the capacity rays were dropped.
        stats.secondary_rays = c.count[1..=(depth as usize).min(MAX_LEVELS - 1)]
            .iter()
            .map(|&x| u64::from(x.min(queue_capacity)))
            .collect();
        stats.dropped_rays = u64::from(c.dropped);
        if let Some(t) = timer {
            let ms = t.read_ms(gpu, self.labels.len() as u32)?;
            stats.gpu_ms = self.labels.into_iter().zip(ms).collect();
        }
        Ok(())
    }
}

/// The frame's foveal rectangle in pixels, clipped to the image.
pub fn fovea_pixels(s: &Schedule, plan: &FramePlan) -> Option<[u32; 4]> {
    let (bw, bh) = (s.config.block.0 as i64, s.config.block.1 as i64);
    let x0 = i64::from(plan.fovea_origin.0) * bw;
    let y0 = i64::from(plan.fovea_origin.1) * bh;
    let x1 = x0 + i64::from(s.fovea_blocks.0) * bw;
    let y1 = y0 + i64::from(s.fovea_blocks.1) * bh;
    let (w, h) = (i64::from(s.width), i64::from(s.height));
    let r = [
        x0.clamp(0, w),
        y0.clamp(0, h),
        x1.clamp(0, w),
        y1.clamp(0, h),
    ];
    (r[0] < r[2] && r[1] < r[3]).then(|| r.map(|v| v as u32))
}
