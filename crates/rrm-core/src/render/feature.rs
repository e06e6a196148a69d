//! The one interface between the frame loop (render/mod.rs) and the frame features a
//! configuration turns on: graded refresh rates (`rates.rs`: eccentricity, adaptive refresh, a
//! saccade's refresh), reprojection (`reproject.rs`) and the degraded baseline (`degraded.rs`).
//! Each owns its buffers and its per-frame steps; the loop calls every active feature at each
//! step of an RRM frame, in the order of `Extras::active`.
//! A full refresh runs none of them.

use super::buffers::Scratch;
use super::buffers::Target;
use super::degraded::Degraded;
use super::passes::{FrameGroups, PassSpec};
use super::pipelines::Pipelines;
use super::rates::RateRefresh;
use super::reproject::{self, Method, Reprojection};
use super::shaders::Pass;
use super::stats::FrameStats;
use crate::error::Result;
use crate::gpu::types::FrameGpu;
use crate::gpu::Gpu;
use crate::scene::Scene;
use crate::schedule::{FramePlan, Mode, Schedule};

/// What a feature sees of the frame being made.
pub struct FrameCx<'a> {
    pub gpu: &'a Gpu,
    pub scene: &'a Scene,
    pub schedule: &'a Schedule,
    pub plan: &'a FramePlan,
    /// The gaze the frame is scheduled with, image pixels.
    pub gaze: (f32, f32),
    /// Whether the gaze source reports a saccade (or `set_saccade` says so).
    pub saccade: bool,
}

/// What a feature sees of the frame's pass list being built.
pub struct PassCx<'a> {
    pub frame: &'a FrameCx<'a>,
    /// The bind groups every pass of the frame shares.
    pub groups: &'a FrameGroups<'a>,
    /// Whether the frame's image is read back (the degraded baseline completes it then).
    pub readback: bool,
}

pub trait FrameFeature {
    /// Before the frame is encoded: writes the feature's buffers and its fields of the frame
    /// uniform.
    fn upload(&mut self, _cx: &FrameCx, _frame: &mut FrameGpu) -> Result<()> {
        Ok(())
    }

    /// Adds the feature's passes to the frame's list, or changes how the others dispatch.
    fn passes(&self, _cx: &PassCx, _list: &mut Vec<PassSpec>) -> Result<()> {
        Ok(())
    }

    /// Commands recorded before the frame's passes (clears) and after them (copies for the host).
    fn before(&self, _enc: &mut wgpu::CommandEncoder) {}
    fn after(&self, _enc: &mut wgpu::CommandEncoder) {}

    /// The target the frame writes, where the feature moves the image into one of its own
    /// (None: the newest, in place).
    fn written<'a>(&'a self, _newest: &'a Target) -> Option<&'a Target> {
        None
    }

    /// Once the frame is submitted.
    fn submitted(&mut self) {}

    /// The pixels the frame scheduled, where the feature chose them rather than the schedule.
    fn scheduled_pixels(&self) -> Option<u64> {
        None
    }

    /// What the feature reports of the submitted frame in its stats.
    fn describe(&self, _stats: &mut FrameStats) {}
}

/// The frame features of a renderer. Reprojection's state is made the first time it is turned
/// on and kept (its second target may hold the newest frame); the others exist while configured.
#[derive(Default)]
pub struct Extras {
    pub reprojection: Option<Reprojection>,
    pub rates: Option<RateRefresh>,
    pub degraded: Option<Degraded>,
}

impl Extras {
    /// Makes what `s` turns on, reprojection's state the first time (it gives `own`, the
    /// bundle's target, its surface record), and builds the pipelines of their passes.
    pub fn configure(
        &mut self,
        s: &Schedule,
        gpu: &Gpu,
        scratch: &Scratch,
        method: Method,
        pipelines: &mut Pipelines,
        own: &mut Target,
    ) -> Result<()> {
        let c = &s.config;
        let (reproject, degraded) = (c.reproject, c.mode == Mode::Degraded);
        if reproject {
            let max = gpu.limits.max_compute_workgroups_per_dimension;
            reproject::unit_workgroups(s, s.max_invocations(), max)?;
        }
        let mut on_demand = Vec::new();
        if reproject {
            on_demand.extend(method.passes());
        }
        if degraded {
            on_demand.push(Pass::Upsample);
        }
        for p in on_demand {
            pipelines.prepare(&gpu.device, p)?;
        }
        if reproject && self.reprojection.is_none() {
            let shared = scratch.shared(&pipelines.targets);
            let size = (s.width, s.height);
            let layout = &pipelines.reproject;
            let r = Reprojection::new(gpu, layout, &shared, own, size, method)?;
            self.reprojection = Some(r);
        }
        gpu.take_error()?;
        if let Some(r) = &mut self.reprojection {
            if reproject && !r.on {
                r.forget_surfaces(gpu, own);
            }
            r.on = reproject;
        }
        let scores = self.reprojection.as_ref().filter(|_| c.adaptive);
        let scores = scores.map(|r| &r.scores);
        self.rates =
            (c.listed() && c.mode == Mode::Rrm).then(|| RateRefresh::new(s, &scratch.list, scores));
        self.degraded = degraded.then_some(Degraded);
        Ok(())
    }

    /// The features an RRM frame of the current configuration runs, in order: the rates first,
    /// since reprojection places its holes after the blocks they list.
    pub fn active(&self) -> impl Iterator<Item = &dyn FrameFeature> {
        let a = self.rates.as_ref().map(|a| a as &dyn FrameFeature);
        let r = self.reprojection.as_ref().filter(|r| r.on);
        let r = r.map(|r| r as &dyn FrameFeature);
        let d = self.degraded.as_ref().map(|d| d as &dyn FrameFeature);
        [a, r, d].into_iter().flatten()
    }

    /// `active`, to change them.
    pub fn active_mut(&mut self) -> impl Iterator<Item = &mut dyn FrameFeature> {
        let a = self.rates.as_mut().map(|a| a as &mut dyn FrameFeature);
        let r = self.reprojection.as_mut().filter(|r| r.on);
        let r = r.map(|r| r as &mut dyn FrameFeature);
        let d = self.degraded.as_mut().map(|d| d as &mut dyn FrameFeature);
        [a, r, d].into_iter().flatten()
    }

    /// The target holding the newest RRM frame, of the bundle's own target and the features'.
    pub fn newest<'a>(&'a self, own: &'a Target) -> &'a Target {
        match &self.reprojection {
            Some(r) => r.newest(own),
            None => own,
        }
    }
}
