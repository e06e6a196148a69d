//! The frame loop: primary pass, compacted secondary passes, resolve, persistent buffer, readback.

mod buffers;
mod timing;
pub mod upsample;

use crate::bvh::cache::{self, CacheOutcome};
use crate::bvh::BuildStats;
use crate::error::{check_finite, invalid, Result};
use crate::gaze::{Feed, Followed, Follower};
use crate::gpu::mesh::{GpuBvh, MeshChunks};
use crate::gpu::pipelines::Pipelines;
use crate::gpu::types::{ControlGpu, DispatchArgsGpu, FrameGpu, SceneGpu, MAX_LEVELS, WG};
use crate::gpu::Gpu;
use crate::rrm::{FramePlan, Mode, Schedule, ScheduleConfig};
use crate::scene::{Camera, Features, ObjectUpdate, Scene};
use buffers::{readback_buffer, Scratch, Target, PASS_STRIDE};
use bytemuck::Zeroable;
use std::sync::Arc;
use std::time::Instant;
use timing::Timer;

pub use buffers::NEVER;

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

/// Knobs for tests of the failure paths; the defaults are what every user gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DebugOptions {
    /// Rays each secondary queue holds (default: one per pixel, capped by the device): a tiny
    /// queue forces overflows, which drop rays and count them.
    pub queue_capacity: Option<u32>,
    /// Bytes per storage binding for the mesh (default: the device's limit): a small value
    /// splits a small mesh over several bindings, as a huge one is on any device.
    pub max_binding_bytes: Option<u64>,
}

/// How the scene's BVH was obtained.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhInfo {
    pub stats: BuildStats,
    pub cache: CacheOutcome,
    /// Time to load or build it in this process.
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
    pipelines: Pipelines,
    width: u32,
    height: u32,
    schedule: Schedule,
    gaze: (f32, f32),
    frame: u64,
    scene_dirty: bool,
    scene_buf: wgpu::Buffer,
    frame_buf: wgpu::Buffer,
    full_frame_buf: wgpu::Buffer,
    globals: wgpu::BindGroup,
    full_globals: wgpu::BindGroup,
    scratch: Scratch,
    target: Target,
    full_target: Option<Target>,
    staging: wgpu::Buffer,
    control_readback: wgpu::Buffer,
    timer: Option<Timer>,
    stats: FrameStats,
    /// The last frame's schedule and plan while its counters and timestamps are still unread.
    stats_pending: Option<(Schedule, FramePlan)>,
    /// The spatial-degradation baseline's pass, built on the first degraded frame.
    upsample: Option<upsample::Upsample>,
    /// The attached gaze source: `step()` takes its newest sample just before encoding.
    follower: Option<Follower>,
}

fn uniform_buffer(gpu: &Gpu, label: &str, size: usize) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// Workgroup grid for `workgroups`: split over x and y when it exceeds the per-dimension limit,
/// and padded so that x * y is a multiple of SPREAD (shaders/common/schedule.wgsl interleaves
/// workgroups in SPREAD slices; padding invocations own no work).
pub(crate) fn dispatch_dims(workgroups: u32, max: u32) -> (u32, u32) {
    let max = max - max % SPREAD;
    let w = workgroups.max(1);
    let y = w.div_ceil(max);
    (w.div_ceil(y).next_multiple_of(SPREAD), y)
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

/// The interleave of shaders/common/schedule.wgsl.
const SPREAD: u32 = 16;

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
        Self::build(scene, width, height, Gpu::open(device)?, debug)
    }

    /// A renderer on a device that is already open (shared with a window, or another renderer).
    pub fn with_gpu(scene: Scene, width: u32, height: u32, gpu: Gpu) -> Result<Renderer> {
        Self::build(scene, width, height, gpu, DebugOptions::default())
    }

    fn build(
        scene: Scene,
        width: u32,
        height: u32,
        gpu: Gpu,
        debug: DebugOptions,
    ) -> Result<Renderer> {
        scene.validate()?;
        let schedule = Schedule::new(width, height, ScheduleConfig::default())?;
        let features = scene.features_for(gpu.default_traversal());
        if features.mesh_hardware {
            gpu.require_ray_queries()?;
        }
        // The BVH first: its size decides how the pipelines address it.
        let bvh = match scene.combined_mesh() {
            None => None,
            Some((m, materials)) => {
                let (bvh, outcome, ms) =
                    cache::load_or_build(&m, scene.bvh, cache::default_dir().as_deref())?;
                let chunks = gpu.mesh_chunks(&bvh, debug.max_binding_bytes)?;
                Some((bvh, materials, outcome, ms, chunks))
            }
        };
        let chunks = bvh.as_ref().map_or(MeshChunks::default(), |(.., c)| *c);
        let pipelines = Pipelines::new(&gpu.device, &features, chunks)?;
        let (mesh, bvh_info) = match bvh {
            None => (GpuBvh::empty(&gpu, &pipelines.mesh), None),
            Some((bvh, materials, outcome, ms, chunks)) => {
                let hw = features.mesh_hardware;
                let g = GpuBvh::upload(&gpu, &pipelines.mesh, &bvh, Some(&materials), chunks, hw)?;
                let info = BvhInfo {
                    stats: bvh.stats,
                    cache: outcome,
                    ms,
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
        let target = Target::new(&gpu, &pipelines.targets, pixels_n, &scratch.accum)?;
        let scene_buf = uniform_buffer(&gpu, "scene", std::mem::size_of::<SceneGpu>());
        let frame_buf = uniform_buffer(&gpu, "frame", std::mem::size_of::<FrameGpu>());
        let full_frame_buf = uniform_buffer(&gpu, "full frame", std::mem::size_of::<FrameGpu>());
        let globals_for = |fb: &wgpu::Buffer| {
            gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("globals"),
                layout: &pipelines.globals,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: fb.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: scene_buf.as_entire_binding(),
                    },
                ],
            })
        };
        let globals = globals_for(&frame_buf);
        let full_globals = globals_for(&full_frame_buf);
        let staging = readback_buffer(&gpu, "image readback", pixels_n * 4);
        let control_readback = readback_buffer(
            &gpu,
            "control readback",
            std::mem::size_of::<ControlGpu>() as u64,
        );
        // primary, the secondary levels, resolve, upsample
        let timer = Timer::new(&gpu, features.max_depth + 3);
        gpu.take_error()?;
        Ok(Renderer {
            gaze: (width as f32 * 0.5, height as f32 * 0.5),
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
            frame_buf,
            full_frame_buf,
            globals,
            full_globals,
            scratch,
            target,
            full_target: None,
            staging,
            control_readback,
            timer,
            stats: FrameStats::default(),
            stats_pending: None,
            upsample: None,
            follower: None,
        })
    }

    pub fn adapter(&self) -> &wgpu::AdapterInfo {
        &self.gpu.info
    }
    /// Whether the device can trace meshes through ray queries (`Traversal::Hardware`).
    pub fn ray_queries(&self) -> bool {
        self.gpu.ray_queries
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

    /// Replaces the schedule; takes effect at the next frame. Nothing on the GPU is rebuilt.
    pub fn configure(&mut self, config: ScheduleConfig) -> Result<()> {
        self.schedule = Schedule::new(self.width, self.height, config)?;
        Ok(())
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

    /// The persistent RGBA8 pixels and last-refresh frames of `step()`, one u32 per pixel in
    /// rows, for a window that draws them where they are (storage, read-only).
    pub fn display_buffers(&self) -> (&wgpu::Buffer, &wgpu::Buffer) {
        (&self.target.pixels, &self.target.last)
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

    fn frame_uniform(&self, schedule: &Schedule, plan: &FramePlan, frame: u64) -> FrameGpu {
        let ip = self.scene.camera.image_plane(self.width, self.height);
        let v = |a: glam::Vec3| [a.x, a.y, a.z, 0.0];
        let c = &schedule.config;
        FrameGpu {
            eye: v(self.scene.camera.eye),
            corner: v(ip.corner),
            du: v(ip.du),
            dv: v(ip.dv),
            size: [self.width, self.height],
            block: [c.block.0, c.block.1],
            blocks: [schedule.blocks.0, schedule.blocks.1],
            group: [c.group.0, c.group.1],
            groups: [schedule.groups.0, schedule.groups.1],
            cell: [plan.cell.0, plan.cell.1],
            fovea_origin: [plan.fovea_origin.0, plan.fovea_origin.1],
            fovea_size: [schedule.fovea_blocks.0, schedule.fovea_blocks.1],
            frame: frame as u32,
            queue_capacity: self.scratch.queue_capacity,
            mode: c.mode.gpu(),
            upsample: c.upsample.gpu(),
        }
    }

    /// Records and submits one frame of `schedule` into `target`; waits for it to finish.
    fn render(&mut self, full: bool, readback: bool) -> Result<Option<Vec<u8>>> {
        let t0 = Instant::now();
        self.gpu.alive()?;
        if self.scene_dirty {
            self.scene.validate()?;
            let s = SceneGpu::from_scene(&self.scene);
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
        let degraded = schedule.config.mode == Mode::Degraded;
        if degraded && self.upsample.is_none() {
            let up = upsample::Upsample::new(&self.gpu, &self.pipelines, &self.features)?;
            self.upsample = Some(up);
        }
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
        let fu = self.frame_uniform(&schedule, &plan, self.frame);
        if full && self.full_target.is_none() {
            let n = u64::from(self.width) * u64::from(self.height);
            self.full_target = Some(Target::new(
                &self.gpu,
                &self.pipelines.targets,
                n,
                &self.scratch.accum,
            )?);
        }
        let (frame_buf, globals, target) = if full {
            (
                &self.full_frame_buf,
                &self.full_globals,
                self.full_target.as_ref().expect("created above"),
            )
        } else {
            (&self.frame_buf, &self.globals, &self.target)
        };
        let q = &self.gpu.queue;
        q.write_buffer(frame_buf, 0, bytemuck::bytes_of(&fu));
        q.write_buffer(
            &self.scratch.control,
            0,
            bytemuck::bytes_of(&ControlGpu::zeroed()),
        );
        for a in &self.scratch.args {
            q.write_buffer(a, 0, bytemuck::bytes_of(&DispatchArgsGpu::reset()));
        }

        let mut enc = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        let workgroups = u32::try_from(schedule.invocations().div_ceil(u64::from(WG)))
            .map_err(|_| invalid("image too large to dispatch"))?;
        let (wx, wy) = dispatch_dims(
            workgroups,
            self.gpu.limits.max_compute_workgroups_per_dimension,
        );
        let depth = self.features.max_depth;
        let mut pass_index = 0u32;
        let timer = self.timer.as_ref();
        let mut pass = |enc: &mut wgpu::CommandEncoder,
                        label: &str,
                        pipeline: &wgpu::ComputePipeline,
                        level: u32,
                        indirect: bool| {
            let mut p = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: timer.and_then(|t| t.writes(pass_index)),
            });
            pass_index += 1;
            p.set_pipeline(pipeline);
            p.set_bind_group(0, globals, &[]);
            p.set_bind_group(1, &target.bind_group, &[]);
            p.set_bind_group(3, &self.mesh.bind_group, &[]);
            p.set_bind_group(
                2,
                &self.scratch.queue_groups[(level % 2) as usize],
                &[(u64::from(level) * PASS_STRIDE) as u32],
            );
            if indirect {
                p.dispatch_workgroups_indirect(
                    &self.scratch.args[(level % 2) as usize],
                    DispatchArgsGpu::offset(level),
                );
            } else {
                p.dispatch_workgroups(wx, wy, 1);
            }
        };
        pass(&mut enc, "primary", &self.pipelines.primary, 0, false);
        if let (Some(sec), Some(res)) = (&self.pipelines.secondary, &self.pipelines.resolve) {
            for level in 1..=depth {
                pass(&mut enc, "secondary", sec, level, true);
            }
            pass(&mut enc, "resolve", res, 0, false);
        }
        if let Some(up) = self.upsample.as_ref().filter(|_| degraded) {
            let ts = self.timer.as_ref().and_then(|t| t.writes(pass_index));
            let max = self.gpu.limits.max_compute_workgroups_per_dimension;
            up.encode(&mut enc, globals, &target.bind_group, &schedule, ts, max);
            pass_index += 1;
        }
        let passes = pass_index;
        if let Some(t) = self.timer.as_mut() {
            t.used = passes;
            t.resolve(&mut enc);
        }
        let control_size = std::mem::size_of::<ControlGpu>() as u64;
        enc.copy_buffer_to_buffer(
            &self.scratch.control,
            0,
            &self.control_readback,
            0,
            control_size,
        );
        let bytes = u64::from(self.width) * u64::from(self.height) * 4;
        if readback {
            enc.copy_buffer_to_buffer(&target.pixels, 0, &self.staging, 0, bytes);
        }
        self.gpu.queue.submit([enc.finish()]);
        let cpu_ms = t0.elapsed().as_secs_f64() * 1e3;
        self.gpu.wait()?;
        self.stats = FrameStats {
            kind: if full { "full" } else { "rrm" },
            frame: self.frame,
            cpu_ms,
            frame_ms: t0.elapsed().as_secs_f64() * 1e3,
            gaze: self.gaze,
            fovea: fovea_pixels(&schedule, &plan),
            followed,
            ..FrameStats::default()
        };
        self.stats_pending = Some((schedule, plan));
        if readback {
            Ok(Some(self.gpu.read_buffer(&self.staging, bytes)?))
        } else {
            Ok(None)
        }
    }

    /// One RRM frame; with `readback`, the persistent buffer as RGBA8 rows.
    pub fn step(&mut self, readback: bool) -> Result<Option<Vec<u8>>> {
        let out = self.render(false, readback)?;
        self.frame += 1;
        Ok(out)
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
        enc.copy_buffer_to_buffer(&self.target.last, 0, &self.staging, 0, bytes);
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
        if let Some((schedule, plan)) = self.stats_pending.take() {
            self.stats.primary_rays = schedule.traced_pixels(&plan);
            let size = std::mem::size_of::<ControlGpu>() as u64;
            let c: ControlGpu =
                bytemuck::pod_read_unaligned(&self.gpu.read_buffer(&self.control_readback, size)?);
            let depth = self.features.max_depth as usize;
            // count[] is what each level tried to queue; past the capacity rays were dropped.
            let cap = self.scratch.queue_capacity;
            self.stats.secondary_rays = c.count[1..=depth.min(MAX_LEVELS - 1)]
                .iter()
                .map(|&x| u64::from(x.min(cap)))
                .collect();
            self.stats.dropped_rays = u64::from(c.dropped);
            if let Some(t) = &self.timer {
                let ms = t.read_ms(&self.gpu)?;
                let mut names = vec!["primary".to_string()];
                names.extend((1..=depth).map(|d| format!("secondary{d}")));
                if depth > 0 {
                    names.push("resolve".into());
                }
                if schedule.config.mode == Mode::Degraded {
                    names.push("upsample".into());
                }
                self.stats.gpu_ms = names.into_iter().zip(ms).collect();
            }
        }
        Ok(self.stats.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::dispatch_dims;

    #[test]
    fn dispatch_splits_only_past_the_limit_and_pads_to_the_interleave() {
        assert_eq!(dispatch_dims(100, 65535), (112, 1));
        assert_eq!(dispatch_dims(1, 65535), (16, 1));
        let (x, y) = dispatch_dims(200_000, 65535);
        assert!(x <= 65535 && x * y >= 200_000 && y == 4 && (x * y) % 16 == 0);
        for w in [1, 15, 16, 17, 65535, 65536, 1_000_003] {
            let (x, y) = dispatch_dims(w, 65535);
            assert!(
                x <= 65535 && x * y >= w && (x * y) % 16 == 0,
                "{w}: {x} x {y}"
            );
        }
    }
}
