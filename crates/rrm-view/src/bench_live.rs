//! `--bench-live OUT.json`: the live loop measured in one process. winit allows one event loop
//! per process, so one window cycles through the modes, and `step()` is timed in the same
//! process, on the same renderer and device, between the window's phases: for each of full,
//! rrm, reproject and degraded, `FRAMES` frames in the window and `FRAMES` calls of
//! `Renderer::step(readback=false)` with nothing painted or presented (the step alone, as
//! `rrm bench` times it), interleaved in blocks of `BLOCK` so that a change in the machine's
//! load moves both alike. One renderer rather than a second one: the same buffers and
//! pipelines, no second copy of the scene competing for the caches, and the window's own share
//! is the difference of two figures of the very same frames. The gaze is held at the image
//! centre throughout, and the camera still: reprojection then has nothing to do and skips (a
//! frame where nothing moved), so rrm and reproject are then measured again with the camera
//! swinging as in the eval's Whitted sequence, where every reprojected frame warps. Then the
//! costs apart: rrm with the full-image overlays on, a still frame (the renderer paused: the
//! window alone), and a bare one (nothing drawn, the surface presented as it is: the floor of
//! any frame here). `python -m
//! rrm.view_bench` (`rrm bench --live`) runs this and prints the table from the JSON.

use crate::app::{StepTimes, ViewerApp};
use crate::args::{Overlays, ViewMode};
use crate::painter::PaintTimes;
use rrm_core::scene::Camera;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

/// Frames per phase, and the last of them the figures are taken from (the first ones compile
/// pipelines and let the caches settle after a switch); window and step frames alternate in
/// blocks of `BLOCK`.
pub const FRAMES: u32 = 70;
pub const KEPT: u32 = 50;
const BLOCK: u32 = 10;

const MODES: [ViewMode; 4] = [
    ViewMode::Full,
    ViewMode::Rrm,
    ViewMode::Reproject,
    ViewMode::Degraded,
];
/// The modes measured again with the camera swinging: reprojection against plain RRM.
const SWUNG: [ViewMode; 2] = [ViewMode::Rrm, ViewMode::Reproject];

/// The eval's Whitted swing (python/rrm/eval/sequences.py): the camera turns +-SWING_RAD about
/// the vertical through its target every SWING_S seconds, frames SWING_FPS apart.
const SWING_RAD: f32 = 0.20;
const SWING_S: f32 = 4.0;
const SWING_FPS: f32 = 60.0;

/// The camera `start` at frame `k` of the swing.
fn swung(start: Camera, k: u32) -> Camera {
    let yaw = SWING_RAD * (std::f32::consts::TAU * k as f32 / (SWING_S * SWING_FPS)).sin();
    let (t, e) = (start.target, start.eye);
    let r = (e.x - t.x).hypot(e.z - t.z);
    let a = (e.x - t.x).atan2(e.z - t.z) + yaw;
    let mut eye = e;
    (eye.x, eye.z) = (t.x + r * a.sin(), t.z + r * a.cos());
    Camera { eye, ..start }
}

/// Whether the camera holds still or swings during a phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Motion {
    Still,
    Swing,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// The window, as a user runs it (fovea outline and gaze cursor on).
    Window(ViewMode, Motion),
    /// `step(readback=false)` alone.
    Steps(ViewMode, Motion),
    /// The window in rrm mode with the full-image overlays (age, phase) on as well.
    Overlays,
    /// The renderer paused: the window's copies and present of an unchanged frame.
    Still,
    /// Nothing drawn: each surface texture presented as it is (wgpu clears it): the floor.
    Bare,
}

impl Phase {
    /// Its kind, mode and whether the camera swings, for the JSON.
    fn names(self) -> (&'static str, &'static str, bool) {
        match self {
            Phase::Window(m, c) => ("window", m.name(), c == Motion::Swing),
            Phase::Steps(m, c) => ("step", m.name(), c == Motion::Swing),
            Phase::Overlays => ("overlays", "rrm", false),
            Phase::Still => ("still", "rrm", false),
            Phase::Bare => ("bare", "rrm", false),
        }
    }

    fn motion(self) -> Motion {
        match self {
            Phase::Window(_, c) | Phase::Steps(_, c) => c,
            _ => Motion::Still,
        }
    }
}

/// What the window loop does this frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Do {
    Frame,
    StepOnly,
    PresentOnly,
}

/// One frame's figures, milliseconds.
#[derive(Debug, Clone, Default, Serialize)]
struct Sample {
    /// Start of this frame to the start of the next (window phases).
    frame_ms: f64,
    ui_ms: f64,
    ui_ran: bool,
    #[serde(flatten)]
    step: StepTimes,
    #[serde(flatten)]
    paint: PaintTimes,
    /// The frame's check whether the window is minimised (an X11 round trip).
    poll_ms: f64,
    /// The frame's own work, start to present; the rest of `frame_ms` is the event loop's.
    work_ms: f64,
    /// Rays the frame traced, and whether it reprojected the last one.
    rays: u64,
    reprojected: bool,
    #[serde(serialize_with = "ordered")]
    passes: Vec<(String, f64)>,
}

pub struct BenchLive {
    out: PathBuf,
    /// The surface's format and present mode, and the window's size, for the record.
    surface: String,
    window: (u32, u32),
    /// The distinct phases, in order, and the blocks run: (index into `phases`, frames).
    phases: Vec<Phase>,
    blocks: Vec<(usize, u32)>,
    at: usize,
    done: u32,
    /// The last window frame, finished when the next one starts.
    open: Option<(Instant, Sample)>,
    samples: Vec<Vec<Sample>>,
    load: Vec<String>,
    started: bool,
    /// The scene's own camera, where the swing starts and still phases return to, and the
    /// swinging frames so far (one swing runs on across blocks and phases).
    camera: Option<Camera>,
    swung: u32,
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

impl BenchLive {
    pub fn new(out: PathBuf, surface: String, window: (u32, u32)) -> Self {
        let mut phases = Vec::new();
        let mut blocks = Vec::new();
        let still = MODES.map(|m| (m, Motion::Still));
        for (m, c) in still.into_iter().chain(SWUNG.map(|m| (m, Motion::Swing))) {
            phases.extend([Phase::Window(m, c), Phase::Steps(m, c)]);
            let n = phases.len();
            for _ in 0..FRAMES / BLOCK {
                blocks.extend([(n - 2, BLOCK), (n - 1, BLOCK)]);
            }
        }
        for p in [Phase::Overlays, Phase::Still, Phase::Bare] {
            phases.push(p);
            blocks.push((phases.len() - 1, FRAMES));
        }
        BenchLive {
            blocks,
            out,
            surface,
            window,
            samples: vec![Vec::new(); phases.len()],
            phases,
            at: 0,
            done: 0,
            open: None,
            load: Vec::new(),
            started: false,
            camera: None,
            swung: 0,
        }
    }

    fn phase(&self) -> (usize, Phase) {
        let i = self.blocks[self.at].0;
        (i, self.phases[i])
    }

    fn enter(&mut self, app: &mut ViewerApp) -> Result<(), String> {
        let mut o = Overlays::parse("fovea,cursor")?;
        let (mode, paused) = match self.phase().1 {
            Phase::Window(m, _) | Phase::Steps(m, _) => (m, false),
            Phase::Overlays => {
                o = Overlays::parse("fovea,cursor,age,phase")?;
                (ViewMode::Rrm, false)
            }
            Phase::Still | Phase::Bare => (ViewMode::Rrm, true),
        };
        app.set_mode(mode)?;
        app.set_overlays(o);
        app.set_paused(paused);
        self.done = 0;
        self.aim(app)
    }

    /// The camera for this phase's next frame: the scene's own, or the swing's at that frame.
    fn aim(&mut self, app: &mut ViewerApp) -> Result<(), String> {
        let r = app.renderer();
        let start = *self.camera.get_or_insert(r.scene().camera);
        let cam = match self.phase().1.motion() {
            Motion::Still => start,
            Motion::Swing => {
                self.swung += 1;
                swung(start, self.swung)
            }
        };
        if r.scene().camera != cam {
            r.set_camera(cam).map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    /// The start of a frame at `now`: what to do, or None when the bench is over (the JSON is
    /// written and the window asked to close).
    pub fn begin(&mut self, now: Instant, app: &mut ViewerApp) -> Result<Option<Do>, String> {
        if let Some((t, mut s)) = self.open.take() {
            s.frame_ms = (now - t).as_secs_f64() * 1e3;
            let i = self.phase().0;
            self.samples[i].push(s);
        }
        if !self.started {
            self.started = true;
            self.load.push(loadavg());
            let (w, h) = app.renderer().size();
            let r = app.renderer();
            r.attach_gaze(None).map_err(|e| e.to_string())?;
            r.set_gaze(w as f32 / 2.0, h as f32 / 2.0)
                .map_err(|e| e.to_string())?;
            self.enter(app)?;
        } else if self.done == self.blocks[self.at].1 {
            self.at += 1;
            if self.at == self.blocks.len() {
                self.load.push(loadavg());
                self.write(app)?;
                app.quit = true;
                return Ok(None);
            }
            self.enter(app)?;
        } else {
            self.aim(app)?;
        }
        Ok(Some(match self.phase().1 {
            Phase::Steps(..) => Do::StepOnly,
            Phase::Bare => Do::PresentOnly,
            _ => Do::Frame,
        }))
    }

    /// A step-only frame: `step(readback=false)`, timed as `rrm bench` times it.
    pub fn step(&mut self, app: &mut ViewerApp) -> Result<(), String> {
        let r = app.renderer();
        let t = Instant::now();
        r.step(false).map_err(|e| e.to_string())?;
        let step_ms = t.elapsed().as_secs_f64() * 1e3;
        let stats = r.stats().map_err(|e| e.to_string())?;
        let i = self.phase().0;
        self.samples[i].push(Sample {
            step: StepTimes {
                step_ms,
                stepped: true,
                ..StepTimes::default()
            },
            rays: stats.rays(),
            reprojected: stats.reprojected,
            passes: stats.gpu_ms,
            ..Sample::default()
        });
        self.done += 1;
        Ok(())
    }

    /// A window frame that started at `start` was painted; its length is known at the next.
    pub fn frame(
        &mut self,
        start: Instant,
        ui: Option<f64>,
        app: &ViewerApp,
        paint: PaintTimes,
        poll_ms: f64,
    ) {
        let stats = app.stats();
        let passes = match app.times.stepped {
            true => stats.gpu_ms.clone(),
            false => Vec::new(),
        };
        let s = Sample {
            ui_ms: ui.unwrap_or(0.0),
            ui_ran: ui.is_some(),
            step: app.times,
            paint,
            poll_ms,
            work_ms: start.elapsed().as_secs_f64() * 1e3,
            passes,
            rays: stats.rays(),
            reprojected: app.times.stepped && stats.reprojected,
            ..Sample::default()
        };
        self.open = Some((start, s));
        self.done += 1;
    }

    fn write(&self, app: &mut ViewerApp) -> Result<(), String> {
        let info = app.renderer().adapter().clone();
        let phases = self.phases.iter().zip(&self.samples);
        let report = Report {
            adapter: &info.name,
            driver: &info.driver_info,
            render: app.renderer().size(),
            frames: FRAMES,
            kept: KEPT,
            blit: app.blit.name(),
            surface: &self.surface,
            window: self.window,
            loadavg: &self.load,
            phases: phases
                .map(|(p, samples)| {
                    let (phase, mode, swing) = p.names();
                    PhaseRecord {
                        phase,
                        mode,
                        swing,
                        samples,
                    }
                })
                .collect(),
        };
        let j = serde_json::to_string(&report).expect("numbers and strings always serialise");
        std::fs::write(&self.out, j + "\n")
            .map_err(|e| format!("cannot write the bench {}: {e}", self.out.display()))
    }
}

/// The JSON `python -m rrm.view_bench` reads.
#[derive(Serialize)]
struct Report<'a> {
    adapter: &'a str,
    driver: &'a str,
    render: (u32, u32),
    frames: u32,
    kept: u32,
    blit: &'a str,
    surface: &'a str,
    window: (u32, u32),
    /// /proc/loadavg at the start and the end.
    loadavg: &'a [String],
    phases: Vec<PhaseRecord<'a>>,
}

#[derive(Serialize)]
struct PhaseRecord<'a> {
    phase: &'static str,
    mode: &'static str,
    swing: bool,
    samples: &'a [Sample],
}

/// Pass names to GPU ms as a JSON object, in the frame's pass order.
fn ordered<S: serde::Serializer>(passes: &[(String, f64)], s: S) -> Result<S::Ok, S::Error> {
    s.collect_map(passes.iter().map(|(n, ms)| (n, ms)))
}
