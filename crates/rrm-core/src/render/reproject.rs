//! Reprojection (`configure(reproject=True)`, shaders/reproject_*.wgsl): the stale pixels move
//! to where their surface is now before the frame traces, and what nothing lands on is traced
//! in the same frame. Its GPU state is made the first time it is turned on: a second persistent
//! target, so a reprojecting frame reads the newest one and writes the other (a gather cannot
//! move pixels in place); the scatter's landing buffer; the hole list; and the indirect
//! arguments of the primary and resolve passes, which the gather grows by the holes.

use super::adaptive::AdaptiveBuffers;
use super::buffers::{bind_buffers, storage_buffer, Shared, Target};
use super::feature::{FrameCx, FrameFeature, PassCx};
use super::passes::{self, Dispatch, PassSpec};
use super::shaders::Pass;
use crate::error::Result;
use crate::gpu::dispatch;
use crate::gpu::prelude::Const;
use crate::gpu::types::{FrameGpu, SPREAD, WG};
use crate::gpu::Gpu;
use crate::scene::MAX_SPHERES;
use crate::schedule::Schedule;

/// Reprojection's per-pixel surface ids (shaders/common/surface.wgsl): nothing recorded, the sky,
/// a static mesh, then one id per sphere and one per plane, so a point follows its object.
pub const SURF_NONE: u32 = 0;
pub const SURF_SKY: u32 = 1;
pub const SURF_STATIC: u32 = 2;
pub const SURF_SPHERE: u32 = 3;
pub const SURF_PLANE: u32 = SURF_SPHERE + MAX_SPHERES as u32;
/// The sky's depth in reprojection's z-test: behind every surface.
pub const SKY_DEPTH: f32 = 1e30;
/// Pixels per invocation of the full-screen reprojection passes.
pub const REPROJECT_SPAN: u32 = 8;
// reproject_gather.wgsl keeps a span's holes as the bits of one u32.
const _: () = assert!(REPROJECT_SPAN <= 32);
/// A pixel nothing landed on whose two neighbours (left and right, or above and below) did,
/// at depths within this fraction, is a gap where one surface spread out (the camera came
/// closer or turned), not a disocclusion: it takes a neighbour's pixel instead of a new ray.
pub const GAP_DEPTH_REL: f32 = 0.02;

/// The constants reprojection's shaders share with this file.
pub const CONSTS: &[Const] = &[
    Const::u32("SURF_NONE", SURF_NONE),
    Const::u32("SURF_SKY", SURF_SKY),
    Const::u32("SURF_STATIC", SURF_STATIC),
    Const::u32("SURF_SPHERE", SURF_SPHERE),
    Const::u32("SURF_PLANE", SURF_PLANE),
    Const::f32("SKY_DEPTH", SKY_DEPTH),
    Const::u32("REPROJECT_SPAN", REPROJECT_SPAN),
    Const::f32("GAP_DEPTH_REL", GAP_DEPTH_REL),
];

/// How reprojection's scatter finds each pixel's nearest source.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scatter {
    /// One pass: depth and source packed in one 64-bit atomic max (`Gpu::int64_atomics`).
    Atomic64,
    /// Two passes: the nearest depth, then the sources at that depth claim the pixel.
    TwoPass,
}

impl Scatter {
    pub fn name(self) -> &'static str {
        match self {
            Scatter::Atomic64 => "atomic64",
            Scatter::TwoPass => "two-pass",
        }
    }

    /// Reprojection's passes, in order: the scatter, then the gather.
    pub fn passes(self) -> &'static [Pass] {
        match self {
            Scatter::Atomic64 => &[Pass::ReprojectScatter, Pass::ReprojectGather],
            Scatter::TwoPass => &[
                Pass::ReprojectDepth,
                Pass::ReprojectClaim,
                Pass::ReprojectGather,
            ],
        }
    }
}

/// The most passes reprojection adds to a frame (the timestamp slots they need).
pub const MAX_PASSES: u32 = 3;

pub struct Reprojection {
    /// The second target.
    alt: Target,
    /// Whether the newest frame is in `alt` rather than the bundle's own target.
    flipped: bool,
    /// Whether the current configuration reprojects. The state outlives being turned off: the
    /// newest frame may be in `alt`.
    pub on: bool,
    scatter: Scatter,
    /// The primary and resolve passes' workgroups [x, 1, 1].
    args: wgpu::Buffer,
    /// Group 3 of the reprojection passes: `[0]` reads the bundle's target (the frame writes
    /// `alt`), `[1]` reads `alt`.
    groups: [wgpu::BindGroup; 2],
    /// Cleared before each reprojecting frame's scatter (0 is empty).
    landing: wgpu::Buffer,
    /// Adaptive refresh's buffers, bound with reprojection's: its gather scores the groups.
    pub adaptive: AdaptiveBuffers,
    // Held with the bind groups that use it.
    _holes: wgpu::Buffer,
}

impl Reprojection {
    /// Gives `own` (the bundle's target) its surface record and makes the rest.
    pub fn new(
        gpu: &Gpu,
        layout: &wgpu::BindGroupLayout,
        shared: &Shared,
        own: &mut Target,
        pixels_n: u64,
        scatter: Scatter,
    ) -> Result<Reprojection> {
        let holes = storage_buffer(gpu, "holes", pixels_n * 4, wgpu::BufferUsages::empty())?;
        let adaptive = AdaptiveBuffers::new(gpu, pixels_n)?;
        let shared = Shared {
            holes: &holes,
            list: &adaptive.list,
            ..*shared
        };
        own.with_surface(gpu, &shared, pixels_n)?;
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
                &adaptive.scores,
            ];
            bind_buffers(gpu, "reproject", layout, &buffers)
        };
        let groups = [group(own), group(&alt)];
        Ok(Reprojection {
            alt,
            flipped: false,
            on: false,
            scatter,
            args,
            groups,
            landing,
            adaptive,
            _holes: holes,
        })
    }

    /// The target holding the newest RRM frame, of the bundle's own target and `alt`.
    pub fn newest<'a>(&'a self, own: &'a Target) -> &'a Target {
        if self.flipped {
            &self.alt
        } else {
            own
        }
    }

    /// Clears both targets' surface records: while reprojection was off nothing kept them, so
    /// its first frame traces every pixel it does not schedule (nothing lands anywhere).
    pub fn forget_surfaces(&self, gpu: &Gpu, own: &Target) {
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("forget surfaces"),
            });
        enc.clear_buffer(&own.surface, 0, None);
        enc.clear_buffer(&self.alt.surface, 0, None);
        gpu.queue.submit([enc.finish()]);
    }
}

impl FrameFeature for Reprojection {
    fn upload(&mut self, cx: &FrameCx, frame: &mut FrameGpu) -> Result<()> {
        let max = cx.gpu.limits.max_compute_workgroups_per_dimension;
        let x = unit_workgroups(cx.schedule, max)?;
        let args = [x, 1, 1, 0];
        cx.gpu
            .queue
            .write_buffer(&self.args, 0, bytemuck::bytes_of(&args));
        // The holes' units follow the scheduled ones in the primary dispatch, from this index.
        frame.hole_base = x * WG;
        Ok(())
    }

    fn passes(&self, cx: &PassCx, list: &mut Vec<PassSpec>) -> Result<()> {
        for p in list.iter_mut().filter(|p| passes::takes_units(p)) {
            p.dispatch = Dispatch::Indirect(self.args.clone(), 0);
        }
        let s = cx.frame.schedule;
        let max = cx.frame.gpu.limits.max_compute_workgroups_per_dimension;
        let pixels = u64::from(s.width) * u64::from(s.height);
        let spans = dispatch::for_invocations(pixels.div_ceil(u64::from(REPROJECT_SPAN)), max)?;
        let prev = &self.groups[usize::from(self.flipped)];
        let own = self.scatter.passes().iter().map(|&pass| PassSpec {
            label: pass.name().into(),
            pass,
            groups: cx.groups.with(0, prev),
            dispatch: Dispatch::Direct(spans.into()),
        });
        list.splice(0..0, own);
        Ok(())
    }

    fn before(&self, enc: &mut wgpu::CommandEncoder) {
        enc.clear_buffer(&self.landing, 0, None);
    }

    fn written<'a>(&'a self, own: &'a Target) -> Option<&'a Target> {
        Some(if self.flipped { own } else { &self.alt })
    }

    fn submitted(&mut self) {
        self.flipped = !self.flipped;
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
