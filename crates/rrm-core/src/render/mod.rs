//! The frame loop and the renderer's common state. A frame uploads its uniforms, builds its
//! list of passes (`passes.rs`: primary, one compacted secondary pass per level, resolve), encodes
//! by walking it and submits; the frame features a configuration turns on (reprojection,
//! graded rates, the degraded baseline) each add their part through `feature::FrameFeature`,
//! from their own module. The persistent buffers keep the stale periphery between frames.

mod buffers;
mod degraded;
mod feature;
mod pack;
mod passes;
mod pipelines;
mod rates;
mod reproject;
mod scene_mesh;
pub mod shaders;
mod stats;
mod timing;

use crate::error::{check_finite, invalid, Result};
use crate::gaze::{Feed, Followed, Follower};
use crate::gpu::dispatch;
use crate::gpu::mesh::{GpuBvh, MeshChunks};
use crate::gpu::pipelines::Checks;
use crate::gpu::types::{ControlGpu, DispatchArgsGpu, SceneGpu};
use crate::gpu::Gpu;
use crate::scene::{Camera, Features, ObjectUpdate, Scene};
use crate::schedule::{FramePlan, Mode, Schedule, ScheduleConfig};
use buffers::{readback_buffer, Bundle, Scratch, Target};
use bytemuck::Zeroable;
use feature::{Extras, FrameCx, PassCx};
use passes::FrameGroups;
use stats::{fovea_pixels, Pending};
use std::sync::Arc;
use std::time::Instant;
use timing::Timer;

pub use buffers::NEVER;
pub use pack::{frame_gpu, scene_gpu};
pub use passes::{Dispatch, PassSpec};
pub use pipelines::constants;
pub use reproject::{Method, Scatter};
pub use scene_mesh::BvhInfo;
pub use shaders::Pass;
pub use stats::FrameStats;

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
    /// Reprojects through the reference scatter and gather instead of the backward warp, to
    /// compare the two (`python -m rrm.bench_reproject`).
    pub scatter_reprojection: bool,
    /// Reprojects nothing but moves every stale pixel's state as reprojection would (frames
    /// equal plain RRM's): the floor of reprojection's cost, measured beside it
    /// (`python -m rrm.bench_reproject`).
    pub reproject_copy: bool,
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
    /// Whether the eye is in a saccade, as `set_saccade` says (an attached gaze source's own
    /// report replaces it).
    saccade: bool,
    frame: u64,
    scene_dirty: bool,
    scene_buf: wgpu::Buffer,
    /// `step()`'s frame uniform and persistent target.
    rrm: Bundle,
    /// `render_full()`'s, made on first use.
    full: Option<Bundle>,
    /// The schedule of the newest `step()`, whose frame uniform is still the one it wrote
    /// (`compose` completes a degraded one).
    newest_step: Option<Schedule>,
    scratch: Scratch,
    staging: wgpu::Buffer,
    control_readback: wgpu::Buffer,
    timer: Option<Timer>,
    stats: FrameStats,
    /// The last frame's counters and timestamps, still on the GPU until `stats()` reads them.
    stats_pending: Option<Pending>,
    /// The attached gaze source: `step()` takes its newest sample just before encoding.
    follower: Option<Follower>,
    /// How reprojection finds each pixel's source, and how its reference scatters on this device.
    method: Method,
    scatter: Scatter,
    /// Graded rates, reprojection and the degraded baseline.
    extras: Extras,
    /// The persistent buffer's byte order (a window's surface order, or RGBA).
    order: PixelOrder,
}

/// A frame whose uniforms are written: what encoding and the stats need of it.
struct Uploaded {
    full: bool,
    schedule: Schedule,
    plan: FramePlan,
    followed: Option<Followed>,
    /// The primary and resolve dispatches' invocations (rates::unit_invocations).
    invocations: u64,
    saccade: bool,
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
        let features = scene.features_for(gpu.coherent_traversal());
        if let Some(m) = features.mesh {
            gpu.require_traversal(m.traversal)?;
        }
        // The BVH first: its size decides how the pipelines address it.
        let bvh = scene_mesh::SceneBvh::load(&scene, &features, &gpu, debug.max_binding_bytes)?;
        let chunks = bvh.as_ref().map_or(MeshChunks::default(), |b| b.chunks);
        let checks = match debug.unchecked_shaders {
            true => Checks::Unchecked,
            false => Checks::Checked,
        };
        let pipelines = pipelines::Pipelines::new(&gpu.device, &features, chunks, checks, order)?;
        let (mesh, bvh_info) = match bvh {
            None => (GpuBvh::empty(&gpu, &pipelines.mesh), None),
            Some(b) => {
                let (g, info) = b.upload(&gpu, &pipelines.mesh, features.mesh_hardware())?;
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
        // A frame's passes: the tracing ones and those of the feature that adds the most.
        let slots = passes::tracing_count(features.max_depth)
            + reproject::MAX_PASSES.max(degraded::MAX_PASSES);
        let timer = Timer::new(&gpu, slots);
        gpu.take_error()?;
        let scatter = match gpu.int64_atomics && !debug.two_pass_scatter {
            true => Scatter::Atomic64,
            false => Scatter::TwoPass,
        };
        let method = match (debug.reproject_copy, debug.scatter_reprojection) {
            (true, _) => Method::Copy,
            (false, true) => Method::Scatter(scatter),
            (false, false) => Method::Warp,
        };
        Ok(Renderer {
            gaze: (width as f32 * 0.5, height as f32 * 0.5),
            saccade: false,
            method,
            scatter,
            newest_step: None,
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
            extras: Extras::default(),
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
    /// How reprojection finds each pixel's source on this renderer.
    pub fn reprojection_method(&self) -> Method {
        self.method
    }
    /// How the reference reprojection scatters on this renderer's device.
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
        let (gpu, scratch, method) = (&self.gpu, &self.scratch, self.method);
        let (pipelines, own) = (&mut self.pipelines, &mut self.rrm.target);
        self.extras
            .configure(&schedule, gpu, scratch, method, pipelines, own)?;
        self.schedule = schedule;
        Ok(())
    }

    /// The target a frame writes: `render_full()`'s own, or where a feature moves the image
    /// (reprojection's other target), or the newest RRM one.
    fn written(&self, full: bool) -> &Target {
        if full {
            return &self.bundle(true).target;
        }
        let own = &self.rrm.target;
        let moved = self.extras.active().find_map(|f| f.written(own));
        moved.unwrap_or_else(|| self.newest())
    }

    /// The target holding the newest RRM frame.
    fn newest(&self) -> &Target {
        self.extras.newest(&self.rrm.target)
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

    /// Says whether the eye is in a saccade, for a caller that sets the gaze itself
    /// (`set_gaze`); `saccade_refresh` spends its extra budget on the frame encoded as the
    /// saccade lands (the first one it no longer is). An attached gaze source's own report
    /// takes its place.
    pub fn set_saccade(&mut self, saccade: bool) {
        self.saccade = saccade;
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
        let saccade = match &followed {
            Some(f) => f.saccade,
            None => self.saccade && !full,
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
        let mut fu = frame_gpu(
            &self.scene.camera,
            &schedule,
            &plan,
            self.frame,
            self.scratch.queue_capacity,
        );
        if !full {
            let cx = FrameCx {
                gpu: &self.gpu,
                scene: &self.scene,
                schedule: &schedule,
                plan: &plan,
                gaze: self.gaze,
                saccade,
            };
            for f in self.extras.active_mut() {
                f.upload(&cx, &mut fu)?;
            }
        }
        let invocations = rates::unit_invocations(&schedule, &fu);
        let q = &self.gpu.queue;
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
            schedule,
            plan,
            followed,
            invocations,
            saccade,
        })
    }

    fn bundle(&self, full: bool) -> &Bundle {
        match (full, &self.full) {
            (true, Some(b)) => b,
            _ => &self.rrm,
        }
    }

    /// The bind groups every pass of a frame on `target` shares.
    fn groups<'a>(&'a self, bundle: &'a Bundle, target: &'a Target) -> FrameGroups<'a> {
        FrameGroups {
            globals: &bundle.globals,
            target: &target.bind_group,
            mesh: &self.mesh.bind_group,
            scratch: &self.scratch,
        }
    }

    /// The frame's passes: the tracing ones, with what the active features add (an RRM frame's;
    /// `readback`: its image is wanted).
    fn frame_passes(&self, frame: &Uploaded, readback: bool) -> Result<Vec<PassSpec>> {
        let groups = self.groups(self.bundle(frame.full), self.written(frame.full));
        let max = self.gpu.limits.max_compute_workgroups_per_dimension;
        let units = dispatch::for_invocations(frame.invocations, max)?;
        let mut list = passes::tracing(self.features.max_depth, &groups, units.into());
        if !frame.full {
            let cx = FrameCx {
                gpu: &self.gpu,
                scene: &self.scene,
                schedule: &frame.schedule,
                plan: &frame.plan,
                gaze: self.gaze,
                saccade: frame.saccade,
            };
            let pcx = PassCx {
                frame: &cx,
                groups: &groups,
                readback,
            };
            for f in self.extras.active() {
                f.passes(&pcx, &mut list)?;
            }
        }
        Ok(list)
    }

    /// Records the frame's passes, walking its pass list, then the copies for readback.
    fn encode(&self, frame: &Uploaded, passes: &[PassSpec], readback: bool) -> wgpu::CommandBuffer {
        let mut enc = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        let features = || self.extras.active().filter(|_| !frame.full);
        for f in features() {
            f.before(&mut enc);
        }
        self.record(&mut enc, passes, self.timer.as_ref());
        if let Some(t) = &self.timer {
            t.resolve(&mut enc, passes.len() as u32);
        }
        for f in features() {
            f.after(&mut enc);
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
            let target = self.written(frame.full);
            enc.copy_buffer_to_buffer(&target.pixels, 0, &self.staging, 0, bytes);
        }
        enc.finish()
    }

    /// Records `passes`, each with its timestamp slot (the pass's index) where `timer` is given.
    fn record(&self, enc: &mut wgpu::CommandEncoder, passes: &[PassSpec], timer: Option<&Timer>) {
        let pipeline = |p| self.pipelines.get(p);
        passes::record(enc, passes, pipeline, |slot| {
            timer.and_then(|t| t.writes(slot))
        });
    }

    /// Submits an encoded frame, waits for the GPU to finish it and records its stats.
    fn submit(
        &mut self,
        commands: wgpu::CommandBuffer,
        frame: Uploaded,
        passes: &[PassSpec],
        readback: bool,
        t0: Instant,
    ) -> Result<Option<Vec<u8>>> {
        self.gpu.queue.submit([commands]);
        let cpu_ms = t0.elapsed().as_secs_f64() * 1e3;
        let mut scheduled = None;
        if !frame.full {
            for f in self.extras.active_mut() {
                f.submitted();
                scheduled = scheduled.or(f.scheduled_pixels());
            }
            self.newest_step = Some(frame.schedule.clone());
        }
        self.gpu.wait()?;
        self.stats = FrameStats {
            kind: if frame.full { "full" } else { "rrm" },
            frame: self.frame,
            cpu_ms,
            frame_ms: t0.elapsed().as_secs_f64() * 1e3,
            gaze: self.gaze,
            fovea: fovea_pixels(&frame.schedule, &frame.plan),
            saccade: frame.saccade,
            saccade_age_ms: frame
                .followed
                .as_ref()
                .filter(|f| f.saccade)
                .and_then(|f| f.age_ms),
            followed: frame.followed,
            ..FrameStats::default()
        };
        if !frame.full {
            for f in self.extras.active() {
                f.describe(&mut self.stats);
            }
        }
        self.stats_pending = Some(Pending {
            schedule: frame.schedule,
            plan: frame.plan,
            labels: passes.iter().map(|p| p.label.clone()).collect(),
            scheduled,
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
        let passes = self.frame_passes(&frame, readback)?;
        let commands = self.encode(&frame, &passes, readback);
        self.submit(commands, frame, &passes, readback, t0)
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
        let degraded = |s: &&Schedule| s.config.mode == Mode::Degraded;
        let Some(schedule) = self.newest_step.as_ref().filter(degraded) else {
            return Ok(());
        };
        let max = self.gpu.limits.max_compute_workgroups_per_dimension;
        let groups = self.groups(&self.rrm, self.newest());
        let upsample = degraded::upsample(&groups, schedule, max)?;
        let mut enc = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("compose"),
            });
        self.record(&mut enc, &[upsample], None);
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
            let depth = self.features.max_depth;
            let cap = self.scratch.queue_capacity;
            let timer = self.timer.as_ref();
            p.read(
                &mut self.stats,
                &self.gpu,
                &self.control_readback,
                timer,
                depth,
                cap,
            )?;
        }
        Ok(self.stats.clone())
    }
}
