//! `--bench-live OUT.json`: the live loop measured in one process. winit allows one event loop
//! per process, so one window cycles through the modes, and `step()` is timed in the same
//! process, on the same renderer and device, between the window's phases: for each of full,
//! rrm, reproject and degraded, `FRAMES` frames in the window and `FRAMES` calls of
//! `Renderer::step(readback=false)` with nothing painted or presented (the step alone, as
//! `rrm bench` times it), interleaved in blocks of `BLOCK` so that a change in the machine's
//! load moves both alike. One renderer rather than a second one: the same buffers and
//! pipelines, no second copy of the scene competing for the caches, and the window's own share
//! is the difference of two figures of the very same frames. The gaze is held at the image
//! centre throughout. Then the costs apart: rrm with the full-image overlays on, a still frame
//! (the renderer paused: the window alone), and a bare one (nothing drawn, the surface
//! presented as it is: the floor of any frame here). `python -m
//! rrm.view_bench` (`rrm bench --live`) runs this and prints the table from the JSON.

use crate::app::{StepTimes, ViewerApp};
use crate::args::{Overlays, ViewMode};
use crate::painter::PaintTimes;
use std::fmt::Write as _;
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

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// The window, as a user runs it (fovea outline and gaze cursor on).
    Window(ViewMode),
    /// `step(readback=false)` alone.
    Steps(ViewMode),
    /// The window in rrm mode with the full-image overlays (age, phase) on as well.
    Overlays,
    /// The renderer paused: the window's copies and present of an unchanged frame.
    Still,
    /// Nothing drawn: each surface texture presented as it is (wgpu clears it): the floor.
    Bare,
}

impl Phase {
    fn names(self) -> (&'static str, &'static str) {
        match self {
            Phase::Window(m) => ("window", m.name()),
            Phase::Steps(m) => ("step", m.name()),
            Phase::Overlays => ("overlays", "rrm"),
            Phase::Still => ("still", "rrm"),
            Phase::Bare => ("bare", "rrm"),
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
#[derive(Debug, Clone, Default)]
struct Sample {
    /// Start of this frame to the start of the next (window phases).
    frame_ms: f64,
    ui_ms: f64,
    ui_ran: bool,
    step: StepTimes,
    paint: PaintTimes,
    /// The frame's check whether the window is minimised (an X11 round trip).
    poll_ms: f64,
    /// The frame's own work, start to present; the rest of `frame_ms` is the event loop's.
    work_ms: f64,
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
        for m in MODES {
            phases.extend([Phase::Window(m), Phase::Steps(m)]);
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
        }
    }

    fn phase(&self) -> (usize, Phase) {
        let i = self.blocks[self.at].0;
        (i, self.phases[i])
    }

    fn enter(&mut self, app: &mut ViewerApp) -> Result<(), String> {
        let mut o = Overlays::parse("fovea,cursor")?;
        let (mode, paused) = match self.phase().1 {
            Phase::Window(m) | Phase::Steps(m) => (m, false),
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
        }
        Ok(Some(match self.phase().1 {
            Phase::Steps(_) => Do::StepOnly,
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
        let passes = match app.times.stepped {
            true => app.stats().gpu_ms.clone(),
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
            ..Sample::default()
        };
        self.open = Some((start, s));
        self.done += 1;
    }

    fn write(&self, app: &mut ViewerApp) -> Result<(), String> {
        let info = app.renderer().adapter().clone();
        let (w, h) = app.renderer().size();
        let mut j = String::new();
        let q = |s: &str| format!("{s:?}");
        let _ = write!(
            j,
            "{{\"adapter\": {}, \"driver\": {}, \"render\": [{w}, {h}], \"frames\": {FRAMES}, \
             \"kept\": {KEPT}, \"blit\": {}, \"surface\": {}, \"window\": [{}, {}], \
             \"loadavg\": [{}], \"phases\": [",
            q(&info.name),
            q(&info.driver_info),
            q(app.blit.name()),
            q(&self.surface),
            self.window.0,
            self.window.1,
            self.load
                .iter()
                .map(|l| q(l))
                .collect::<Vec<_>>()
                .join(", "),
        );
        for (i, (p, samples)) in self.phases.iter().zip(&self.samples).enumerate() {
            let (kind, mode) = p.names();
            let rows: Vec<String> = samples.iter().map(sample_json).collect();
            let _ = write!(
                j,
                "{}{{\"phase\": \"{kind}\", \"mode\": \"{mode}\", \"samples\": [{}]}}",
                if i == 0 { "" } else { ", " },
                rows.join(", ")
            );
        }
        j.push_str("]}\n");
        std::fs::write(&self.out, j)
            .map_err(|e| format!("cannot write the bench {}: {e}", self.out.display()))
    }
}

fn sample_json(s: &Sample) -> String {
    let passes: Vec<String> = s
        .passes
        .iter()
        .map(|(n, ms)| format!("{n:?}: {ms:.4}"))
        .collect();
    let p = &s.paint;
    format!(
        "{{\"frame_ms\": {:.4}, \"ui_ms\": {:.4}, \"ui_ran\": {}, \"step_ms\": {:.4}, \
         \"compose_ms\": {:.4}, \"stats_ms\": {:.4}, \"acquire_ms\": {:.4}, \"encode_ms\": {:.4}, \
         \"gpu_ms\": {:.4}, \"present_ms\": {:.4}, \"poll_ms\": {:.4}, \"work_ms\": {:.4}, \
         \"passes\": {{{}}}}}",
        s.frame_ms,
        s.ui_ms,
        s.ui_ran,
        s.step.step_ms,
        s.step.compose_ms,
        s.step.stats_ms,
        p.acquire_ms,
        p.encode_ms,
        p.gpu_ms,
        p.present_ms,
        s.poll_ms,
        s.work_ms,
        passes.join(", ")
    )
}
