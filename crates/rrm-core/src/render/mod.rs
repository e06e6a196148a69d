//! The frame loop. A configuration's frame is a list of passes (`passes.rs`: primary, one
//! compacted secondary pass per level, resolve; the baseline's upsample where the image is
//! wanted) built once; a frame uploads its uniforms, encodes by walking that list, and submits.
//! The persistent buffers keep the stale periphery between frames.

mod buffers;
mod pack;
mod passes;
mod pipelines;
mod reproject;
mod timing;

use crate::bvh::cache::{self, CacheOutcome};
use crate::bvh::{BuildStats, Traversal, WideBvh};
use crate::error::{check_finite, invalid, Result};
use crate::gaze::{Feed, Followed, Follower};
use crate::gpu::dispatch;
use crate::gpu::mesh::{GpuBvh, MeshChunks};
use crate::gpu::pipelines::Checks;
use crate::gpu::types::{ControlGpu, DispatchArgsGpu, SceneGpu, MAX_LEVELS, REPROJECT_SPAN, WG};
use crate::gpu::Gpu;
use crate::scene::{Camera, Features, ObjectUpdate, Scene};
use crate::schedule::adaptive::Adaptive;
use crate::schedule::{FramePlan, Mode, Schedule, ScheduleConfig};
use buffers::{readback_buffer, Bundle, Scratch, Target, PASS_STRIDE};
use bytemuck::Zeroable;
use std::sync::Arc;
use std::time::Instant;
use timing::Timer;

pub use buffers::NEVER;
pub use pack::{frame_gpu, scene_gpu};
pub use passes::{frame_passes, shown_passes, Dispatch, PassSpec, Scatter};
pub use pipelines::constants;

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
    /// Gaps reprojection filled from a neighbour instead (shaders/reproject_gather.wgsl).
    pub filled: u64,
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
}

/// The byte order of the persistent buffer. `Bgra` is for a window whose surface is BGRA8, so
/// that a plain copy puts the buffer on screen; readbacks return RGBA8 either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PixelOrder {
    #[default]
    Rgba,
    Bgra,
}

/// Knobs for tests of the failure paths; the defaults are what every user gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DebugOptions {
    /// Rays each secondary queue holds (default: one per pixel, capped by the device): a tiny
    /// queue forces overflows, which drop rays and count them.
    pub queue_capacity: Option<u32>,
    /// Bytes per storage binding for the mesh (default: the device's limit): a small value
    /// splits a small mesh over several bindings, as a huge one is on any device.
    pub max_binding_bytes: Option<u64>,
    /// Builds the passes without naga's runtime checks (bounds, loop bounding), to measure what
    /// they cost (benchmarks/bounds_checks.py); the shaders index in range by construction.
    pub unchecked_shaders: bool,
    /// Reprojects through the two-pass scatter even where the device has 64-bit atomics: the
    /// path of devices without them, to test and measure it on one that has them.
    pub two_pass_scatter: bool,
}

/// How the scene's BVH was obtained.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhInfo {
    pub stats: BuildStats,
    pub cache: CacheOutcome,
    /// Time to load or build it in this process (and to collapse it, for `Traversal::Wide`).
    pub ms: f64,
    /// Bytes of the GPU buffers.
    pub gpu_bytes: u64,
    /// Storage buffers they occupy: 2 unless the mesh is split over several bindings.
    pub bindings: usize,
}

pub struct Renderer {
    gpu: Gpu,
    mesh: GpuBvh,
    bvh_info: Option<BvhInfo>,
    scene: Scene,
    features: Features,
    pipelines: pipelines::Pipelines,
    width: u32,
    height: u32,
    schedule: Schedule,
    gaze: (f32, f32),
    frame: u64,
    scene_dirty: bool,
    scene_buf: wgpu::Buffer,
    /// `step()`'s frame uniform and persistent target.
    rrm: Bundle,
    /// `render_full()`'s, made on first use.
    full: Option<Bundle>,
    /// The passes of `step()` for the current configuration; those of a `step()` whose image
    /// is read back (in degraded mode the upsample follows); and of `render_full()`.
    passes: Arc<[PassSpec]>,
    shown_passes: Arc<[PassSpec]>,
    full_passes: Arc<[PassSpec]>,
    /// The schedule of the newest `step()` where it was a degraded frame, whose image
    /// `compose` can fill in (its frame uniform is still the one `step()` wrote).
    composable: Option<Schedule>,
    scratch: Scratch,
    staging: wgpu::Buffer,
    control_readback: wgpu::Buffer,
    timer: Option<Timer>,
    stats: FrameStats,
    /// The last frame's counters and timestamps, still on the GPU until `stats()` reads them.
    stats_pending: Option<Pending>,
    /// The attached gaze source: `step()` takes its newest sample just before encoding.
    follower: Option<Follower>,
    /// Reprojection's buffers and second target, made when it is first turned on.
    reprojection: Option<reproject::Reprojection>,
    /// How reprojection scatters on this device.
    scatter: Scatter,
    /// Whether the newest RRM frame is in `reprojection.alt` rather than `rrm.target`.
    flipped: bool,
    /// Adaptive refresh's per-group state, and whether the scores' readback holds the last
    /// frame's.
    adaptive: Option<Adaptive>,
    scores_ready: bool,
    order: PixelOrder,
}

/// What `stats()` needs of the last frame to read its counters and name its passes.
struct Pending {
    schedule: Schedule,
    plan: FramePlan,
    passes: Arc<[PassSpec]>,
    /// Pixels an adaptive frame scheduled (the schedule cannot say).
    scheduled: Option<u64>,
}

/// A frame whose uniforms are written: what encoding and the stats need of it.
struct Uploaded {
    full: bool,
    /// An RRM frame with reprojection: it reads the newest target and writes the other.
    reprojecting: bool,
    /// For adaptive refresh: the groups scored, and the pixels scheduled.
    adaptive: Option<(u32, u64)>,
    schedule: Schedule,
    plan: FramePlan,
    followed: Option<Followed>,
}

/// What a frame's passes are recorded on.
#[derive(Clone, Copy)]
struct Bound<'a> {
    bundle: &'a Bundle,
    target: &'a Target,
    /// Reprojection's state while the frame reprojects.
    reprojection: Option<&'a reproject::Reprojection>,
    schedule: &'a Schedule,
}

/// The frame's foveal rectangle in pixels, clipped to the image.
fn fovea_pixels(s: &Schedule, plan: &FramePlan) -> Option<[u32; 4]> {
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

impl Renderer {
    pub fn new(scene: Scene, width: u32, height: u32, device: &str) -> Result<Renderer> {
        Self::with_debug(scene, width, height, device, DebugOptions::default())
    }

    /// `new` with the knobs of the failure-path tests.
    pub fn with_debug(
        scene: Scene,
        width: u32,
        height: u32,
        device: &str,
        debug: DebugOptions,
    ) -> Result<Renderer> {
        // Bad arguments fail before a device is opened.
        scene.validate()?;
        if debug.queue_capacity == Some(0) || debug.max_binding_bytes == Some(0) {
            return Err(invalid(format!(
                "debug options must be > 0: queue_capacity {:?}, max_binding_bytes {:?}",
                debug.queue_capacity, debug.max_binding_bytes
            )));
        }
        Schedule::new(width, height, ScheduleConfig::default())?;
        Self::build(
            scene,
            width,
            height,
            Gpu::open(device)?,
            debug,
            PixelOrder::Rgba,
        )
    }

    /// A renderer on a device that is already open (shared with a window, or another renderer).
    pub fn with_gpu(scene: Scene, width: u32, height: u32, gpu: Gpu) -> Result<Renderer> {
        Self::with_gpu_order(scene, width, height, gpu, PixelOrder::Rgba)
    }

    /// `with_gpu`, with the persistent buffer in `order` (a window's surface order).
    pub fn with_gpu_order(
        scene: Scene,
        width: u32,
        height: u32,
        gpu: Gpu,
        order: PixelOrder,
    ) -> Result<Renderer> {
        Self::build(scene, width, height, gpu, DebugOptions::default(), order)
    }

    fn build(
        scene: Scene,
        width: u32,
        height: u32,
        gpu: Gpu,
        debug: DebugOptions,
        order: PixelOrder,
    ) -> Result<Renderer> {
        scene.validate()?;
        let schedule = Schedule::new(width, height, ScheduleConfig::default())?;
        let features = scene.features_for(gpu.default_traversal());
        if features.mesh_hardware() {
            gpu.require_ray_queries()?;
        }
        // The BVH first: its size decides how the pipelines address it.
        let bvh = match scene.combined_mesh() {
            None => None,
            Some((m, materials)) => {
                let (bvh, outcome, ms) =
                    cache::load_or_build(&m, scene.bvh, cache::default_dir().as_deref())?;
                let wide = features
                    .mesh
                    .is_some_and(|f| f.traversal == Traversal::Wide)
                    .then(|| WideBvh::collapse(&bvh))
                    .transpose()?;
                let chunks = gpu.mesh_chunks(&bvh, wide.as_ref(), debug.max_binding_bytes)?;
                Some((bvh, wide, materials, outcome, ms, chunks))
            }
        };
        let chunks = bvh.as_ref().map_or(MeshChunks::default(), |(.., c)| *c);
        let checks = match debug.unchecked_shaders {
            true => Checks::Unchecked,
            false => Checks::Checked,
        };
        let pipelines = pipelines::Pipelines::new(&gpu.device, &features, chunks, checks, order)?;
        let (mesh, bvh_info) = match bvh {
            None => (GpuBvh::empty(&gpu, &pipelines.mesh), None),
            Some((bvh, wide, materials, outcome, ms, chunks)) => {
                let hw = features.mesh_hardware();
                let (w, mats) = (wide.as_ref(), Some(materials.as_slice()));
                let g = GpuBvh::upload(&gpu, &pipelines.mesh, &bvh, w, mats, chunks, hw)?;
                let info = BvhInfo {
                    stats: bvh.stats,
                    cache: outcome,
                    // The wide BVH is collapsed from the (cached) BVH2 each time.
                    ms: ms + wide.map_or(0.0, |w| w.stats.collapse_ms),
                    gpu_bytes: g.bytes,
                    bindings: g.buffer_count(),
                };
                (g, Some(info))
            }
        };
        let pixels_n = u64::from(width) * u64::from(height);
        let scratch = Scratch::new(
            &gpu,
            &pipelines.queues,
            pixels_n,
            features.max_depth,
            debug.queue_capacity,
        )?;
        let scene_buf = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scene"),
            size: std::mem::size_of::<SceneGpu>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let shared = scratch.shared(&pipelines.targets);
        let rrm = Bundle::new(
            &gpu,
            "frame",
            &pipelines.globals,
            &scene_buf,
            &shared,
            pixels_n,
        )?;
        let staging = readback_buffer(&gpu, "image readback", pixels_n * 4);
        let control_readback = readback_buffer(
            &gpu,
            "control readback",
            std::mem::size_of::<ControlGpu>() as u64,
        );
        let timer = Timer::new(&gpu, passes::max_passes(features.max_depth));
        gpu.take_error()?;
        let depth = features.max_depth;
        let scatter = match gpu.int64_atomics && !debug.two_pass_scatter {
            true => Scatter::Atomic64,
            false => Scatter::TwoPass,
        };
        Ok(Renderer {
            gaze: (width as f32 * 0.5, height as f32 * 0.5),
            passes: frame_passes(depth, None).into(),
            shown_passes: shown_passes(&frame_passes(depth, None), schedule.config.mode).into(),
            full_passes: frame_passes(depth, None).into(),
            scatter,
            composable: None,
            gpu,
            mesh,
            bvh_info,
            scene,
            features,
            pipelines,
            width,
            height,
            schedule,
            frame: 0,
            scene_dirty: true,
            scene_buf,
            rrm,
            full: None,
            scratch,
            staging,
            control_readback,
            timer,
            stats: FrameStats::default(),
            stats_pending: None,
            follower: None,
            reprojection: None,
            flipped: false,
            adaptive: None,
            scores_ready: false,
            order,
        })
    }

    pub fn adapter(&self) -> &wgpu::AdapterInfo {
        &self.gpu.info
    }
    /// Whether the device can trace meshes through ray queries (`Traversal::Hardware`).
    pub fn ray_queries(&self) -> bool {
        self.gpu.ray_queries
    }
    /// How reprojection scatters on this renderer's device.
    pub fn scatter(&self) -> Scatter {
        self.scatter
    }
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    pub fn features(&self) -> Features {
        self.features
    }
    /// The scene's BVH, where it has meshes.
    pub fn bvh_info(&self) -> Option<&BvhInfo> {
        self.bvh_info.as_ref()
    }
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }
    pub fn gaze(&self) -> (f32, f32) {
        self.gaze
    }
    /// Index of the next RRM frame.
    pub fn frame(&self) -> u64 {
        self.frame
    }
    pub fn queue_capacity(&self) -> u32 {
        self.scratch.queue_capacity
    }

    /// Replaces the schedule; takes effect at the next frame. Nothing on the GPU is rebuilt
    /// (the baseline's upsample pass and reprojection are made the first time they are chosen).
    pub fn configure(&mut self, config: ScheduleConfig) -> Result<()> {
        let schedule = Schedule::new(self.width, self.height, config)?;
        let reproject = schedule.config.reproject;
        if reproject {
            let max = self.gpu.limits.max_compute_workgroups_per_dimension;
            reproject::unit_workgroups(&schedule, max)?;
        }
        let passes = frame_passes(self.features.max_depth, reproject.then_some(self.scatter));
        let shown = shown_passes(&passes, schedule.config.mode);
        for p in &shown {
            self.pipelines.prepare(&self.gpu.device, p.pass)?;
        }
        if reproject && self.reprojection.is_none() {
            let shared = self.scratch.shared(&self.pipelines.targets);
            let n = u64::from(self.width) * u64::from(self.height);
            let r = reproject::Reprojection::new(
                &self.gpu,
                &self.pipelines.reproject,
                &shared,
                &mut self.rrm.target,
                n,
            )?;
            self.reprojection = Some(r);
        }
        self.gpu.take_error()?;
        if reproject && !self.schedule.config.reproject {
            self.forget_surfaces();
        }
        // The credits and phases are per group of this schedule: start afresh.
        self.adaptive = schedule.config.adaptive.then(|| Adaptive::new(&schedule));
        self.scores_ready = false;
        self.schedule = schedule;
        self.passes = passes.into();
        self.shown_passes = shown.into();
        Ok(())
    }

    /// Clears both targets' surface records: while reprojection was off nothing kept them, so
    /// its first frame traces every pixel it does not schedule (nothing lands anywhere).
    fn forget_surfaces(&self) {
        let Some(r) = &self.reprojection else {
            return;
        };
        let mut enc = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("forget surfaces"),
            });
        enc.clear_buffer(&self.rrm.target.surface, 0, None);
        enc.clear_buffer(&r.alt.surface, 0, None);
        self.gpu.queue.submit([enc.finish()]);
    }

    /// The target a frame writes: `render_full()`'s own, the newest RRM one, or for a
    /// reprojecting frame the other one.
    fn written(&self, full: bool, reprojecting: bool) -> &Target {
        if full {
            return &self.bundle(true).target;
        }
        match (&self.reprojection, self.flipped ^ reprojecting) {
            (Some(r), true) => &r.alt,
            _ => &self.rrm.target,
        }
    }

    /// The target holding the newest RRM frame.
    fn newest(&self) -> &Target {
        self.written(false, false)
    }

    /// The passes `step()` runs for the current configuration, in order.
    pub fn passes(&self) -> &[PassSpec] {
        &self.passes
    }

    /// Gaze in image pixels, top-left origin. Off-screen positions are allowed.
    pub fn set_gaze(&mut self, x: f32, y: f32) -> Result<()> {
        check_finite("gaze", &[x, y])?;
        self.gaze = (x, y);
        Ok(())
    }

    /// Drives the fovea from a gaze source's feed (None detaches); the feed must map gaze to
    /// this renderer's size. Each `step()` takes the newest filtered sample just before the
    /// frame is encoded, without blocking; while the source is stale the fovea holds.
    pub fn attach_gaze(&mut self, feed: Option<Arc<Feed>>) -> Result<()> {
        self.follower = feed
            .map(|f| Follower::new(f, (self.width, self.height)))
            .transpose()?;
        Ok(())
    }

    pub fn gaze_feed(&self) -> Option<&Arc<Feed>> {
        self.follower.as_ref().map(Follower::feed)
    }

    /// The persistent RGBA8 (or BGRA8: `with_gpu_order`) pixels and last-refresh frames of `step()`, one u32 per pixel in
    /// rows, for a window that draws them where they are (storage, read-only).
    /// With reprojection frames alternate between two targets: ask again after each frame.
    pub fn display_buffers(&self) -> (&wgpu::Buffer, &wgpu::Buffer) {
        let t = self.newest();
        (&t.pixels, &t.last)
    }

    /// The device the renderer runs on.
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    pub fn set_camera(&mut self, camera: Camera) -> Result<()> {
        camera.validate()?;
        self.scene.camera = camera;
        Ok(())
    }

    /// Moves or resizes a named scene object from the next frame on.
    pub fn update_object(&mut self, name: &str, update: ObjectUpdate) -> Result<()> {
        self.scene.update_object(name, update)?;
        self.scene_dirty = true;
        Ok(())
    }

    /// Writes the scene (when it changed), the frame uniform and the counters' reset: what the
    /// GPU needs before the frame's passes run.
    fn upload(&mut self, full: bool) -> Result<Uploaded> {
        if self.scene_dirty {
            self.scene.validate()?;
            let s = scene_gpu(&self.scene);
            self.gpu
                .queue
                .write_buffer(&self.scene_buf, 0, bytemuck::bytes_of(&s));
            self.scene_dirty = false;
        }
        let schedule = if full {
            Schedule::new(
                self.width,
                self.height,
                ScheduleConfig::full(self.schedule.config.block),
            )?
        } else {
            self.schedule.clone()
        };
        let followed = match (&self.follower, full) {
            (Some(f), false) => {
                let got = f.take();
                if let Some((x, y)) = got.position {
                    self.set_gaze(x, y)?;
                }
                Some(got)
            }
            _ => None,
        };
        let plan = schedule.plan(self.gaze, self.frame);
        if full && self.full.is_none() {
            let n = u64::from(self.width) * u64::from(self.height);
            let shared = self.scratch.shared(&self.pipelines.targets);
            let b = Bundle::new(
                &self.gpu,
                "full frame",
                &self.pipelines.globals,
                &self.scene_buf,
                &shared,
                n,
            )?;
            self.full = Some(b);
        }
        let q = &self.gpu.queue;
        let reprojecting = !full && schedule.config.reproject;
        // The holes' units follow the scheduled ones in the primary dispatch, from this index.
        let hole_base = match (&self.reprojection, reprojecting) {
            (Some(r), true) => {
                let max = self.gpu.limits.max_compute_workgroups_per_dimension;
                let x = reproject::unit_workgroups(&schedule, max)?;
                q.write_buffer(&r.args, 0, bytemuck::bytes_of(&[x, 1, 1, 0]));
                x * WG
            }
            _ => 0,
        };
        let mut fu = frame_gpu(
            &self.scene.camera,
            &schedule,
            &plan,
            self.frame,
            self.scratch.queue_capacity,
            hole_base,
        );
        let adaptive = match (&self.reprojection, &mut self.adaptive) {
            (Some(r), Some(a)) if reprojecting => {
                let up = r.upload_blocks(&self.gpu, a, &schedule, &plan, self.scores_ready)?;
                fu.adaptive = 1;
                fu.units = up.units;
                Some((up.groups, up.pixels))
            }
            _ => None,
        };
        q.write_buffer(&self.bundle(full).frame, 0, bytemuck::bytes_of(&fu));
        q.write_buffer(
            &self.scratch.control,
            0,
            bytemuck::bytes_of(&ControlGpu::zeroed()),
        );
        for a in &self.scratch.args {
            q.write_buffer(a, 0, bytemuck::bytes_of(&DispatchArgsGpu::reset()));
        }
        Ok(Uploaded {
            full,
            reprojecting,
            adaptive,
            schedule,
            plan,
            followed,
        })
    }

    fn bundle(&self, full: bool) -> &Bundle {
        match (full, &self.full) {
            (true, Some(b)) => b,
            _ => &self.rrm,
        }
    }

    /// The passes a frame runs: a full refresh's, or `step()`'s with (where `readback` wants
    /// the image) the degraded baseline's upsample.
    fn frame_pass_list(&self, full: bool, readback: bool) -> &Arc<[PassSpec]> {
        match (full, readback) {
            (true, _) => &self.full_passes,
            (false, true) => &self.shown_passes,
            (false, false) => &self.passes,
        }
    }

    /// Records the frame's passes, walking its pass list, then the copies for readback.
    fn encode(&self, frame: &Uploaded, readback: bool) -> Result<wgpu::CommandBuffer> {
        let bundle = self.bundle(frame.full);
        let target = self.written(frame.full, frame.reprojecting);
        let passes = self.frame_pass_list(frame.full, readback);
        let mut enc = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        let reprojection = self.reprojection.as_ref().filter(|_| frame.reprojecting);
        if let Some(r) = reprojection {
            enc.clear_buffer(&r.landing, 0, None);
            if let Some((groups, _)) = frame.adaptive {
                enc.clear_buffer(&r.scores, 0, Some(u64::from(groups) * 4));
            }
        }
        let on = Bound {
            bundle,
            target,
            reprojection,
            schedule: &frame.schedule,
        };
        self.record(&mut enc, passes, &on, self.timer.as_ref())?;
        if let Some(t) = &self.timer {
            t.resolve(&mut enc, passes.len() as u32);
        }
        if let (Some(r), Some((groups, _))) = (reprojection, frame.adaptive) {
            let bytes = u64::from(groups) * 4;
            enc.copy_buffer_to_buffer(&r.scores, 0, &r.scores_readback, 0, bytes);
        }
        let control_size = std::mem::size_of::<ControlGpu>() as u64;
        enc.copy_buffer_to_buffer(
            &self.scratch.control,
            0,
            &self.control_readback,
            0,
            control_size,
        );
        if readback {
            let bytes = u64::from(self.width) * u64::from(self.height) * 4;
            enc.copy_buffer_to_buffer(&target.pixels, 0, &self.staging, 0, bytes);
        }
        Ok(enc.finish())
    }

    /// Records `passes` on what `on` names, each with its timestamp slot (the pass's index)
    /// where `timer` is given.
    fn record(
        &self,
        enc: &mut wgpu::CommandEncoder,
        passes: &[PassSpec],
        on: &Bound,
        timer: Option<&Timer>,
    ) -> Result<()> {
        let Bound {
            bundle,
            target,
            reprojection,
            schedule: s,
        } = *on;
        let max = self.gpu.limits.max_compute_workgroups_per_dimension;
        let units = dispatch::for_invocations(s.invocations(), max)?;
        let (cx, cy) = s.degraded_cells();
        let cells = dispatch::for_invocations(u64::from(cx) * u64::from(cy), max)?;
        let pixels = u64::from(self.width) * u64::from(self.height);
        let spans = dispatch::for_invocations(pixels.div_ceil(u64::from(REPROJECT_SPAN)), max)?;
        for (slot, spec) in passes.iter().enumerate() {
            let mut p = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(&spec.label),
                timestamp_writes: timer.and_then(|t| t.writes(slot as u32)),
            });
            p.set_pipeline(self.pipelines.get(spec.pass));
            p.set_bind_group(0, &bundle.globals, &[]);
            p.set_bind_group(1, &target.bind_group, &[]);
            let parity = (spec.level % 2) as usize;
            let offset = (u64::from(spec.level) * PASS_STRIDE) as u32;
            p.set_bind_group(2, &self.scratch.queue_groups[parity], &[offset]);
            match (reprojection, spec.pass.reprojects()) {
                (Some(r), true) => p.set_bind_group(3, &r.groups[usize::from(self.flipped)], &[]),
                _ => p.set_bind_group(3, &self.mesh.bind_group, &[]),
            }
            match (spec.dispatch, reprojection) {
                (Dispatch::Units, _) => p.dispatch_workgroups(units.0, units.1, 1),
                (Dispatch::Cells, _) => p.dispatch_workgroups(cells.0, cells.1, 1),
                (Dispatch::Spans, _) => p.dispatch_workgroups(spans.0, spans.1, 1),
                (Dispatch::Indirect, _) => p.dispatch_workgroups_indirect(
                    &self.scratch.args[parity],
                    DispatchArgsGpu::offset(spec.level),
                ),
                (Dispatch::UnitsAndHoles, Some(r)) => p.dispatch_workgroups_indirect(&r.args, 0),
                (Dispatch::UnitsAndHoles, None) => {
                    unreachable!("a frame's pass list takes holes only while it reprojects")
                }
            }
        }
        Ok(())
    }

    /// Submits an encoded frame, waits for the GPU to finish it and records its stats.
    fn submit(
        &mut self,
        commands: wgpu::CommandBuffer,
        frame: Uploaded,
        readback: bool,
        t0: Instant,
    ) -> Result<Option<Vec<u8>>> {
        self.gpu.queue.submit([commands]);
        let cpu_ms = t0.elapsed().as_secs_f64() * 1e3;
        self.flipped ^= frame.reprojecting;
        self.gpu.wait()?;
        if !frame.full {
            // (A full refresh between two RRM frames leaves the last one's scores alone.)
            self.scores_ready = frame.adaptive.is_some();
        }
        self.stats = FrameStats {
            kind: if frame.full { "full" } else { "rrm" },
            frame: self.frame,
            cpu_ms,
            frame_ms: t0.elapsed().as_secs_f64() * 1e3,
            gaze: self.gaze,
            fovea: fovea_pixels(&frame.schedule, &frame.plan),
            followed: frame.followed,
            ..FrameStats::default()
        };
        let passes = self.frame_pass_list(frame.full, readback).clone();
        if !frame.full {
            self.composable =
                (frame.schedule.config.mode == Mode::Degraded).then(|| frame.schedule.clone());
        }
        self.stats_pending = Some(Pending {
            schedule: frame.schedule,
            plan: frame.plan,
            passes,
            scheduled: frame.adaptive.map(|(_, px)| px),
        });
        if readback {
            let bytes = u64::from(self.width) * u64::from(self.height) * 4;
            let mut rgba = self.gpu.read_buffer(&self.staging, bytes)?;
            if self.order == PixelOrder::Bgra {
                rgba.chunks_exact_mut(4).for_each(|p| p.swap(0, 2));
            }
            Ok(Some(rgba))
        } else {
            Ok(None)
        }
    }

    /// One frame of `step()` (or `render_full()`): upload, encode, submit.
    fn render(&mut self, full: bool, readback: bool) -> Result<Option<Vec<u8>>> {
        let t0 = Instant::now();
        self.gpu.alive()?;
        let frame = self.upload(full)?;
        let commands = self.encode(&frame, readback)?;
        self.submit(commands, frame, readback, t0)
    }

    /// One RRM frame; with `readback`, the persistent buffer as RGBA8 rows.
    pub fn step(&mut self, readback: bool) -> Result<Option<Vec<u8>>> {
        let out = self.render(false, readback)?;
        self.frame += 1;
        Ok(out)
    }

    /// Fills the periphery of the newest degraded frame in the persistent buffer from its
    /// samples (the upsample pass), for a window that draws that buffer: `step()` leaves it to
    /// whoever wants the image, as `step(readback=true)` does itself. Nothing to do after an
    /// RRM frame, or before the first degraded one.
    pub fn compose(&mut self) -> Result<()> {
        self.gpu.alive()?;
        let Some(schedule) = &self.composable else {
            return Ok(());
        };
        let mut enc = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("compose"),
            });
        let on = Bound {
            bundle: &self.rrm,
            target: self.newest(),
            reprojection: None,
            schedule,
        };
        self.record(&mut enc, &[passes::upsample_pass()], &on, None)?;
        self.gpu.queue.submit([enc.finish()]);
        self.gpu.wait()
    }

    /// A full refresh of the current state into a separate buffer; the RRM state is untouched.
    pub fn render_full(&mut self) -> Result<Vec<u8>> {
        Ok(self.render(true, true)?.expect("readback requested"))
    }

    /// The frame index at which each pixel was last traced by `step()`, `NEVER` if not yet.
    pub fn last_refresh(&mut self) -> Result<Vec<u32>> {
        self.gpu.alive()?;
        let bytes = u64::from(self.width) * u64::from(self.height) * 4;
        let mut enc = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("last_refresh"),
            });
        enc.copy_buffer_to_buffer(&self.newest().last, 0, &self.staging, 0, bytes);
        self.gpu.queue.submit([enc.finish()]);
        Ok(bytemuck::pod_collect_to_vec(
            &self.gpu.read_buffer(&self.staging, bytes)?,
        ))
    }

    /// Loses the device as a driver reset would (`wgpu::Device::destroy`): every later call
    /// fails with `Error::Device`. For tests of that path.
    pub fn lose_device(&mut self) {
        self.gpu.destroy();
    }

    /// Statistics of the last frame; reads the GPU counters and timestamps on first use.
    pub fn stats(&mut self) -> Result<FrameStats> {
        self.gpu.alive()?;
        if let Some(p) = self.stats_pending.take() {
            let size = std::mem::size_of::<ControlGpu>() as u64;
            let c: ControlGpu =
                bytemuck::pod_read_unaligned(&self.gpu.read_buffer(&self.control_readback, size)?);
            self.stats.holes = u64::from(c.holes);
            self.stats.filled = u64::from(c.filled);
            let scheduled = p
                .scheduled
                .unwrap_or_else(|| p.schedule.traced_pixels(&p.plan));
            self.stats.primary_rays = scheduled + self.stats.holes;
            let depth = self.features.max_depth as usize;
            // count[] is what each level tried to queue; past the capacity rays were dropped.
            let cap = self.scratch.queue_capacity;
            self.stats.secondary_rays = c.count[1..=depth.min(MAX_LEVELS - 1)]
                .iter()
                .map(|&x| u64::from(x.min(cap)))
                .collect();
            self.stats.dropped_rays = u64::from(c.dropped);
            if let Some(t) = &self.timer {
                let ms = t.read_ms(&self.gpu, p.passes.len() as u32)?;
                let names = p.passes.iter().map(|s| s.label.clone());
                self.stats.gpu_ms = names.zip(ms).collect();
            }
        }
        Ok(self.stats.clone())
    }
}
