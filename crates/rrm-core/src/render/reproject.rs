//! Reprojection (`configure(reproject=True)`, shaders/reproject_*.wgsl): the stale pixels move
//! to where their surface is now before the frame traces, and what no source lands on is traced
//! in the same frame. By default each pixel finds its source by backward warping
//! (shaders/common/warp.wgsl: a grid of seeds, then one search per pixel); the reference,
//! selectable with `DebugOptions::scatter_reprojection`, scatters every source to where it lands
//! and gathers with gap tests. With the warp, a frame where neither the camera nor any object
//! moved skips it.
//!
//! Its GPU state is made the first time it is turned on: a second persistent target, so a
//! reprojecting frame reads the newest one and writes the other (a gather cannot move pixels in
//! place); the scatter's landing buffer; the warp's seeds and tiles; the hole list; and the
//! indirect arguments of the primary and resolve passes, which the last pass grows by the holes.

use super::buffers::{bind_buffers, storage_buffer, Shared, Target};
use super::feature::{FrameCx, FrameFeature, PassCx};
use super::passes::{self, Dispatch, PassSpec};
use super::rates::{unit_invocations, ScoreBuffers};
use super::shaders::Pass;
use super::stats::FrameStats;
use crate::error::Result;
use crate::gpu::dispatch;
use crate::gpu::prelude::Const;
use crate::gpu::types::{FrameGpu, SPREAD, WG};
use crate::gpu::Gpu;
use crate::scene::{Scene, MAX_SPHERES};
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

/// The backward warp's tiles: a seed every WARP_TILE pixels, and one warp invocation per column
/// of a tile, so a SIMD group's lanes share a tile (shaders/reproject_warp.wgsl).
pub const WARP_TILE: u32 = 8;
/// A tile's record: vec4 words (shaders/reproject_tiles.wgsl).
pub const WARP_TILE_WORDS: u32 = 4;
/// The distinct motions the pixels of a tile that may hold an edge try, the nearest first (the
/// record holds four).
pub const WARP_CANDIDATES: u32 = 4;
const _: () = assert!(WARP_CANDIDATES == 4);
// reproject_warp.wgsl keeps a column's holes as the bits of one u32.
const _: () = assert!(WARP_TILE <= 32);
/// Iterations of the search for a source: from no motion at a seed, from a guess at a pixel.
pub const WARP_SEED_ITERATIONS: u32 = 8;
pub const WARP_PIXEL_ITERATIONS: u32 = 2;
/// How far from a seed's point its source may land (pixels per axis): a guess need only be near.
pub const WARP_SEED_TOL: f32 = 1.0;
/// A tile of a mesh whose four seeds' motions differ by more than this (pixels) may hold an
/// edge of the mesh in front of itself: each of its pixels tries every corner's motion and
/// keeps the nearest source (as a tile whose seeds saw different objects does).
pub const WARP_EDGE_SPREAD: f32 = 1.0;
/// The most a surface may spread out in one frame (destination pixels per source pixel) for
/// its pixels to find a source; beyond it they are traced.
pub const WARP_MAX_SPREAD: f32 = 4.0;
/// How far the point a pixel shows may lie from its centre once it was reprojected (a traced
/// pixel's lies on it): up to half a pixel per axis, as a pixel takes the source nearest its
/// centre. A pixel accepts a source whose point lands within half the spacing of the sources
/// there plus this.
pub const WARP_JITTER: f32 = 0.5;
/// Added to that, for rounding.
pub const WARP_TOL_SLACK: f32 = 1e-3;

/// The constants reprojection's shaders share with this file.
pub const CONSTS: &[Const] = &[
    Const::u32("WARP_TILE", WARP_TILE),
    Const::u32("WARP_TILE_WORDS", WARP_TILE_WORDS),
    Const::u32("WARP_CANDIDATES", WARP_CANDIDATES),
    Const::u32("WARP_SEED_ITERATIONS", WARP_SEED_ITERATIONS),
    Const::u32("WARP_PIXEL_ITERATIONS", WARP_PIXEL_ITERATIONS),
    Const::f32("WARP_SEED_TOL", WARP_SEED_TOL),
    Const::f32("WARP_EDGE_SPREAD", WARP_EDGE_SPREAD),
    Const::f32("WARP_MAX_SPREAD", WARP_MAX_SPREAD),
    Const::f32("WARP_JITTER", WARP_JITTER),
    Const::f32("WARP_TOL_SLACK", WARP_TOL_SLACK),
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
}

/// How reprojection finds each pixel's source.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Backward warping: each pixel searches for its source (the default).
    Warp,
    /// The reference: every source scatters to where it lands, then a gather with gap tests.
    Scatter(Scatter),
    /// No reprojection, at what moving the stale pixels costs: each keeps its place (so frames
    /// equal plain RRM's) through one copy of its colour, age and surface, the least any method
    /// that moves them does. A floor to measure against, not a method to use.
    Copy,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Warp => "warp",
            Method::Scatter(_) => "scatter",
            Method::Copy => "copy",
        }
    }

    /// Its passes, in order.
    pub fn passes(self) -> &'static [Pass] {
        match self {
            Method::Warp => &[
                Pass::ReprojectSeed,
                Pass::ReprojectTiles,
                Pass::ReprojectWarp,
            ],
            Method::Scatter(Scatter::Atomic64) => &[Pass::ReprojectScatter, Pass::ReprojectGather],
            Method::Scatter(Scatter::TwoPass) => &[
                Pass::ReprojectDepth,
                Pass::ReprojectClaim,
                Pass::ReprojectGather,
            ],
            Method::Copy => &[Pass::ReprojectCopy],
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
    method: Method,
    /// What the last reprojecting frame saw (camera and objects, `motion_key`): a frame that
    /// sees the same skips reprojection. None until one has run since it was turned on.
    seen: Option<Vec<u32>>,
    /// Whether this frame moves the stale pixels (false: nothing moved since the last one).
    moving: bool,
    /// The primary and resolve passes' workgroups [x, 1, 1].
    args: wgpu::Buffer,
    /// Group 3 of the reprojection passes: `[0]` reads the bundle's target (the frame writes
    /// `alt`), `[1]` reads `alt`.
    groups: [wgpu::BindGroup; 2],
    /// The scatter's landing: cleared before each frame's scatter (0 is empty).
    landing: wgpu::Buffer,
    /// Adaptive refresh's scores, bound with reprojection's: its gather scores the groups.
    pub scores: ScoreBuffers,
    // Held with the bind groups that use them.
    _holes: wgpu::Buffer,
    _warp: wgpu::Buffer,
}

impl Reprojection {
    /// Gives `own` (the bundle's target) its surface record and makes the rest.
    pub fn new(
        gpu: &Gpu,
        layout: &wgpu::BindGroupLayout,
        shared: &Shared,
        own: &mut Target,
        (width, height): (u32, u32),
        method: Method,
    ) -> Result<Reprojection> {
        let pixels_n = u64::from(width) * u64::from(height);
        let holes = storage_buffer(gpu, "holes", pixels_n * 4, wgpu::BufferUsages::empty())?;
        let scores = ScoreBuffers::new(gpu, pixels_n)?;
        let shared = Shared {
            holes: &holes,
            ..*shared
        };
        own.with_surface(gpu, &shared, pixels_n)?;
        let mut alt = Target::new(gpu, &shared, pixels_n)?;
        alt.with_surface(gpu, &shared, pixels_n)?;
        let landing = storage_buffer(gpu, "landing", pixels_n * 8, wgpu::BufferUsages::COPY_DST)?;
        let (gw, gh) = seed_grid(width, height);
        let (points, tiles) = (u64::from(gw * gh), u64::from((gw - 1) * (gh - 1)));
        let warp_bytes = (points + tiles * u64::from(WARP_TILE_WORDS)) * 16;
        let warp = storage_buffer(
            gpu,
            "warp seeds and tiles",
            warp_bytes,
            wgpu::BufferUsages::empty(),
        )?;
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
                &scores.scores,
                &warp,
            ];
            bind_buffers(gpu, "reproject", layout, &buffers)
        };
        let groups = [group(own), group(&alt)];
        Ok(Reprojection {
            alt,
            flipped: false,
            on: false,
            method,
            seen: None,
            moving: false,
            args,
            groups,
            landing,
            scores,
            _holes: holes,
            _warp: warp,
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
    pub fn forget_surfaces(&mut self, gpu: &Gpu, own: &Target) {
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("forget surfaces"),
            });
        enc.clear_buffer(&own.surface, 0, None);
        enc.clear_buffer(&self.alt.surface, 0, None);
        gpu.queue.submit([enc.finish()]);
        self.seen = None;
    }
}

/// What decides whether the stale pixels moved: the frame's camera and every object's place
/// and size, as bits (equal bits, nothing moved).
fn motion_key(frame: &FrameGpu, scene: &Scene) -> Vec<u32> {
    let camera = [frame.eye, frame.corner, frame.du, frame.dv];
    let mut key: Vec<f32> = camera.iter().flatten().copied().collect();
    for s in &scene.spheres {
        key.extend([s.center.x, s.center.y, s.center.z, s.radius]);
    }
    for p in &scene.planes {
        for v in [p.origin, p.u, p.v, p.normal()] {
            key.extend(v.to_array());
        }
    }
    key.into_iter().map(f32::to_bits).collect()
}

impl FrameFeature for Reprojection {
    fn upload(&mut self, cx: &FrameCx, frame: &mut FrameGpu) -> Result<()> {
        // The reference scatter runs every frame, as it always did.
        let key = motion_key(frame, cx.scene);
        self.moving = self.method != Method::Warp || self.seen.as_ref() != Some(&key);
        if !self.moving {
            // No invocation takes holes: the frame is plain RRM that records surfaces.
            frame.hole_base = u32::MAX;
            return Ok(());
        }
        self.seen = Some(key);
        let max = cx.gpu.limits.max_compute_workgroups_per_dimension;
        let x = unit_workgroups(cx.schedule, unit_invocations(cx.schedule, frame), max)?;
        let args = [x, 1, 1, 0];
        cx.gpu
            .queue
            .write_buffer(&self.args, 0, bytemuck::bytes_of(&args));
        // The holes' units follow the scheduled ones in the primary dispatch, from this index.
        frame.hole_base = x * WG;
        Ok(())
    }

    fn passes(&self, cx: &PassCx, list: &mut Vec<PassSpec>) -> Result<()> {
        if !self.moving {
            return Ok(());
        }
        for p in list.iter_mut().filter(|p| passes::takes_units(p)) {
            p.dispatch = Dispatch::Indirect(self.args.clone(), 0);
        }
        let s = cx.frame.schedule;
        let max = cx.frame.gpu.limits.max_compute_workgroups_per_dimension;
        let pixels = u64::from(s.width) * u64::from(s.height);
        let spans = dispatch::for_invocations(pixels.div_ceil(u64::from(REPROJECT_SPAN)), max)?;
        let (gw, gh) = seed_grid(s.width, s.height);
        let seeds = dispatch::for_invocations(u64::from(gw) * u64::from(gh), max)?;
        // The tiles: one invocation each; the warp: one per column of each tile.
        let tiles = u64::from(gw - 1) * u64::from(gh - 1);
        let columns = dispatch::for_invocations(tiles * u64::from(WARP_TILE), max)?;
        let tiles = dispatch::for_invocations(tiles, max)?;
        let prev = &self.groups[usize::from(self.flipped)];
        let own = self.method.passes().iter().map(|&pass| PassSpec {
            label: pass.name().into(),
            pass,
            groups: cx.groups.with(0, prev),
            dispatch: Dispatch::Direct(match pass {
                Pass::ReprojectSeed => seeds.into(),
                Pass::ReprojectTiles => tiles.into(),
                Pass::ReprojectWarp => columns.into(),
                _ => spans.into(),
            }),
        });
        list.splice(0..0, own);
        Ok(())
    }

    fn before(&self, enc: &mut wgpu::CommandEncoder) {
        // The warp writes every seed; the scatter's landing starts empty.
        if self.moving && matches!(self.method, Method::Scatter(_)) {
            enc.clear_buffer(&self.landing, 0, None);
        }
    }

    fn written<'a>(&'a self, own: &'a Target) -> Option<&'a Target> {
        self.moving
            .then_some(if self.flipped { own } else { &self.alt })
    }

    fn submitted(&mut self) {
        self.flipped ^= self.moving;
    }

    fn describe(&self, stats: &mut FrameStats) {
        stats.reprojected = self.moving;
    }
}

/// Points of the warp's seed grid across and down (shaders/common/warp.wgsl, grid_size).
pub fn seed_grid(width: u32, height: u32) -> (u32, u32) {
    (
        width.div_ceil(WARP_TILE) + 1,
        height.div_ceil(WARP_TILE) + 1,
    )
}

/// The workgroups of a reprojecting frame's `invocations` scheduled units, in one dispatch row
/// (the gather adds the holes' after them): an error where the units and every pixel as a hole
/// would not fit the device's per-dimension limit.
pub fn unit_workgroups(s: &Schedule, invocations: u64, max: u32) -> Result<u32> {
    let (x, y) = dispatch::for_invocations(invocations, max)?;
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
