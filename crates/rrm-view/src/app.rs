//! The viewer's state: a core `Renderer` on the window's device, stepped once per shown frame
//! with the newest gaze sample (the core follows the gaze); the side panel's controls, applied
//! between frames; what each frame shows (painter.rs draws it). `ui` runs when the panel is
//! due (panel.rs), `tick` every frame.

use crate::args::{Options, Overlays, ViewMode};
use crate::blit::Blit;
use crate::display::{self, ViewGpu};
use crate::failure::Failure;
use crate::gaze_input::{GazeInput, GazeSpec};
use crate::marks;
use crate::painter::Shown;
use crate::physics::{self, Rain};
use crate::prepare::Prepared;
use crate::scenes;
use crate::stats_log::{self, Record, StatsLog};
use crate::summary::{self, Summary, SummaryFile};
use rrm_core::gpu::Gpu;
use rrm_core::render::PixelOrder;
use rrm_core::scene::MAX_DEPTH;
use rrm_core::schedule::{Mode, Rates, RefreshOrder, ScheduleConfig};
use rrm_core::{FrameStats, Renderer};
use std::collections::VecDeque;
use std::path::PathBuf;
use std::time::Instant;

/// Width of the side panel, points.
pub const PANEL_W: f32 = 300.0;
/// Frames kept for the frame-time graph.
const HISTORY: usize = 240;
/// Smallest render the window follows down to; below it the image letterboxes.
const MIN_RENDER: u32 = 16;
const ORDERS: [&str; 3] = RefreshOrder::NAMES;

struct Panel {
    scene: String,
    depth: u32,
    group: (u32, u32),
    block: (u32, u32),
    order: String,
    fovea_deg: f32,
    screen_m: (f32, f32),
    distance_m: f32,
    mode: ViewMode,
    rates: Rates,
    saccade_refresh: bool,
    saccade_repay: f32,
}

/// Where the image goes in the window, from the last UI pass (physical pixels).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Placement {
    /// The part of the window right of the side panel: [x0, y0, x1, y1).
    pub area: [i64; 4],
    /// The image's top-left corner, the image centred in `area` when smaller (letterbox).
    pub origin: (u32, u32),
}

/// What the last frame's step cost, milliseconds (wall time).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct StepTimes {
    /// `Renderer::step(readback=false)`, which returns when the GPU is done.
    pub step_ms: f64,
    /// The degraded baseline's `Renderer::compose` (0 otherwise), and the stats readback.
    pub compose_ms: f64,
    pub stats_ms: f64,
    /// Whether this frame stepped at all (paused, minimised and finishing frames do not).
    #[serde(skip)]
    pub stepped: bool,
}

pub struct ViewerApp {
    opts: Options,
    gpu: Gpu,
    renderer: Renderer,
    /// The byte order the window's surface takes copies in (the renderer writes it).
    order: PixelOrder,
    /// How the image reaches the screen (the surface's way, and the last frame's).
    pub blit: Blit,
    /// The falling balls, when `--physics` is on for the scene.
    rain: Option<Rain>,
    gaze: GazeInput,
    /// The settings the renderer runs with, and the panel's (applied between frames).
    applied: Panel,
    panel: Panel,
    panel_error: Option<String>,
    /// The panel's mesh-file field.
    mesh_path: String,
    overlays: Overlays,
    paused: bool,
    step_once: bool,
    log: Option<StatsLog>,
    /// `--summary-json`'s file, written when the window closes.
    summary: Option<SummaryFile>,
    /// The first frame's start, for `--seconds` and the summary.
    first_start: Option<Instant>,
    /// The last stepped frame's record, written once its present time is known.
    pending: Option<Record>,
    last_start: Option<Instant>,
    last_end: Option<Instant>,
    shown: u64,
    stats: FrameStats,
    history: VecDeque<(f64, f64, f64)>,
    /// Frame limit reached: no more steps, waiting for the screenshot.
    finishing: bool,
    /// A screenshot to take of the next painted frame.
    shot: Option<PathBuf>,
    shots: u32,
    fullscreen: bool,
    placement: Placement,
    pointer_at: Option<(f64, f64)>,
    /// The last frame's step.
    pub times: StepTimes,
    /// Something changed that the panel shows: run the UI next frame.
    pub ui_wanted: bool,
    /// The window should close (Esc, the frame limit, an error).
    pub quit: bool,
}

/// The panel as the command line sets it.
fn panel_of(o: &Options, depth: u32) -> Panel {
    Panel {
        scene: o.scene.clone(),
        depth,
        group: o.group,
        block: o.block,
        order: o.order.clone(),
        fovea_deg: o.fovea_deg,
        screen_m: (o.display.width_m, o.display.height_m),
        distance_m: o.display.distance_m,
        mode: o.mode,
        rates: o.rates,
        saccade_refresh: o.saccade_refresh,
        saccade_repay: o.saccade_repay,
    }
}

/// The schedule the command line asks for.
pub(crate) fn options_schedule(o: &Options) -> Result<ScheduleConfig, String> {
    schedule_config(&panel_of(o, 0))
}

/// The panel's schedule in the panel's mode (the core's presets).
fn schedule_config(p: &Panel) -> Result<ScheduleConfig, String> {
    let mut c = ScheduleConfig {
        block: p.block,
        group: p.group,
        order: RefreshOrder::parse(&p.order).map_err(|e| e.to_string())?,
        fovea_deg: p.fovea_deg,
        ..ScheduleConfig::default()
    };
    c.display.width_m = p.screen_m.0;
    c.display.height_m = p.screen_m.1;
    c.display.distance_m = p.distance_m;
    let mut c = p.mode.apply(c);
    // Graded rates and the saccade refresh are RRM's: full refresh and the baseline ignore them.
    if c.mode == Mode::Rrm && c.group != (1, 1) {
        c.rates = p.rates;
        c.saccade_refresh = p.saccade_refresh;
        c.saccade_repay = p.saccade_repay;
    }
    Ok(c)
}

impl ViewerApp {
    /// The viewer on the window's device; `before` is what `prepare` made of the options.
    pub fn new(
        opts: Options,
        before: Prepared,
        gpu: Gpu,
        size: (u32, u32),
        order: PixelOrder,
        blit: Blit,
    ) -> Result<Self, String> {
        let Prepared {
            scene,
            gaze,
            rain,
            log,
            summary,
        } = before;
        let panel = panel_of(&opts, scene.max_depth);
        let cfg = schedule_config(&panel)?;
        let mut renderer = Renderer::with_gpu_order(scene, size.0, size.1, gpu.clone(), order)
            .map_err(|e| e.to_string())?;
        renderer.configure(cfg).map_err(|e| e.to_string())?;
        renderer
            .attach_gaze(Some(gaze.feed.clone()))
            .map_err(|e| e.to_string())?;
        Ok(ViewerApp {
            overlays: opts.overlays,
            gpu,
            renderer,
            order,
            blit,
            rain,
            gaze,
            applied: Panel {
                ..panel_copy(&panel)
            },
            panel,
            panel_error: None,
            mesh_path: String::new(),
            paused: false,
            step_once: false,
            log,
            summary,
            first_start: None,
            pending: None,
            last_start: None,
            last_end: None,
            shown: 0,
            stats: FrameStats::default(),
            history: VecDeque::with_capacity(HISTORY),
            finishing: false,
            shot: None,
            shots: 0,
            fullscreen: false,
            placement: Placement::default(),
            pointer_at: None,
            times: StepTimes::default(),
            ui_wanted: true,
            quit: false,
            opts,
        })
    }

    /// Re-creates the renderer (new size or scene) with the applied settings and gaze.
    fn rebuild(&mut self, size: (u32, u32), scene_changed: bool) -> Result<(), String> {
        let scene = if scene_changed {
            scenes::build(&self.panel.scene, Some(self.panel.depth))?
        } else {
            self.renderer.scene().clone()
        };
        let cfg = schedule_config(&self.panel)?;
        let display = cfg.display;
        // A new scene gets a new world; nothing is replaced until everything is built.
        let new_rain = if scene_changed {
            let mode = self
                .opts
                .physics
                .unwrap_or_else(|| physics::default_mode(&self.panel.scene));
            Some(Rain::new(&scene, mode, size, display, cfg.fovea_deg)?)
        } else {
            None
        };
        let mut r = Renderer::with_gpu_order(scene, size.0, size.1, self.gpu.clone(), self.order)
            .map_err(|e| e.to_string())?;
        r.configure(cfg).map_err(|e| e.to_string())?;
        if self.gaze.is_mouse() && r.size() != self.renderer.size() {
            self.gaze = GazeInput::mouse(size, self.opts.display)?;
        }
        r.attach_gaze(Some(self.gaze.feed.clone()))
            .map_err(|e| e.to_string())?;
        r.set_gaze(self.renderer.gaze().0, self.renderer.gaze().1)
            .map_err(|e| e.to_string())?;
        self.renderer = r;
        if let Some(rain) = new_rain {
            self.rain = rain;
        }
        if let Some(rain) = &mut self.rain {
            rain.set_view(size, display)?;
        }
        self.ui_wanted = true;
        Ok(())
    }

    /// Applies the panel's settings between frames; a bad one is shown, and nothing changes.
    fn apply_panel(&mut self) {
        let p = &self.panel;
        let a = &self.applied;
        let scene_changed = p.scene != a.scene || p.depth != a.depth;
        let sched_changed = p.group != a.group
            || p.block != a.block
            || p.order != a.order
            || p.fovea_deg != a.fovea_deg
            || p.screen_m != a.screen_m
            || p.distance_m != a.distance_m
            || p.mode != a.mode
            || p.rates != a.rates
            || p.saccade_refresh != a.saccade_refresh
            || p.saccade_repay != a.saccade_repay;
        if !(scene_changed || sched_changed) {
            return;
        }
        let result = if scene_changed {
            let size = self.renderer.size();
            self.rebuild(size, true)
        } else {
            schedule_config(p).and_then(|c| {
                let display = c.display;
                self.renderer.configure(c).map_err(|e| e.to_string())?;
                match &mut self.rain {
                    Some(rain) => rain.set_view(self.renderer.size(), display),
                    None => Ok(()),
                }
            })
        };
        self.ui_wanted = true;
        match result {
            Ok(()) => {
                self.applied = panel_copy(&self.panel);
                self.panel_error = None;
            }
            Err(e) => {
                self.panel = panel_copy(&self.applied);
                self.panel_error = Some(e);
            }
        }
    }

    fn keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let pressed = |k| ctx.input(|i| i.key_pressed(k));
        use egui::Key;
        if pressed(Key::Escape) {
            self.quit = true;
        }
        if pressed(Key::Space) {
            self.paused = !self.paused;
        }
        if pressed(Key::N) {
            self.step_once = true;
        }
        if pressed(Key::F) {
            self.panel.mode = if self.panel.mode == ViewMode::Full {
                ViewMode::Rrm
            } else {
                ViewMode::Full
            };
        }
        if pressed(Key::O) {
            self.overlays.shown = !self.overlays.shown;
        }
        for (k, o) in [
            (Key::Num1, &mut self.overlays.fovea),
            (Key::Num2, &mut self.overlays.cursor),
            (Key::Num3, &mut self.overlays.age),
            (Key::Num4, &mut self.overlays.phase),
        ] {
            if pressed(k) {
                *o = !*o;
            }
        }
        if pressed(Key::S) {
            self.shots += 1;
            let path = self
                .opts
                .screenshot
                .clone()
                .unwrap_or_else(|| format!("rrm-screenshot-{}.png", self.shots).into());
            self.request_shot(path);
        }
        if pressed(Key::F11) {
            self.fullscreen = !self.fullscreen;
            ctx.send_viewport_cmd(egui::ViewportCommand::Fullscreen(self.fullscreen));
        }
    }

    /// The next painted frame is saved to `path`, panel and all.
    fn request_shot(&mut self, path: PathBuf) {
        self.shot = Some(path);
        self.ui_wanted = true;
    }

    /// The screenshot to take of this frame, if one was asked for.
    pub fn take_shot(&mut self) -> Option<PathBuf> {
        self.shot.take()
    }

    /// The frame to screenshot was skipped (no surface texture to draw into): take the next.
    pub fn retry_shot(&mut self, path: PathBuf) {
        self.request_shot(path);
    }

    /// The screenshot was written (or failed); after the frame limit, that ends the session.
    pub fn shot_taken(&mut self, r: Result<(), String>) -> Result<(), String> {
        r?;
        if self.finishing {
            self.quit = true;
        }
        Ok(())
    }

    /// The full-image overlays' flags (display.rs); the small ones are marks.
    fn image_flags(&self) -> u32 {
        let o = &self.overlays;
        let on = |b: bool, f: u32| if o.shown && b { f } else { 0 };
        on(o.age, display::FLAG_AGE) | on(o.phase, display::FLAG_PHASE)
    }

    fn side_panel(&mut self, ui: &mut egui::Ui) {
        ui.heading("rrm");
        ui.label(format!("{} · {}", self.gpu.info.name, self.gaze.name));
        ui.separator();
        let p = &mut self.panel;
        egui::ComboBox::from_label("scene")
            .selected_text(p.scene.clone())
            .show_ui(ui, |ui| {
                for s in scenes::BUILTIN {
                    ui.selectable_value(&mut p.scene, s.to_string(), s);
                }
            });
        ui.horizontal(|ui| {
            ui.add(
                egui::TextEdit::singleline(&mut self.mesh_path)
                    .hint_text("mesh.obj")
                    .desired_width(180.0),
            );
            if ui.button("load").clicked() && !self.mesh_path.is_empty() {
                p.scene = self.mesh_path.clone();
            }
        });
        ui.add(egui::Slider::new(&mut p.depth, 0..=MAX_DEPTH).text("depth"));
        ui.horizontal(|ui| {
            ui.label("group");
            ui.add(egui::DragValue::new(&mut p.group.0).range(1..=64));
            ui.label("x");
            ui.add(egui::DragValue::new(&mut p.group.1).range(1..=64));
            ui.label(format!("N = {}", p.group.0 * p.group.1));
        });
        ui.horizontal(|ui| {
            ui.label("block");
            ui.add(egui::DragValue::new(&mut p.block.0).range(1..=8));
            ui.label("x");
            ui.add(egui::DragValue::new(&mut p.block.1).range(1..=8));
        });
        egui::ComboBox::from_label("order")
            .selected_text(p.order.clone())
            .show_ui(ui, |ui| {
                for o in ORDERS {
                    ui.selectable_value(&mut p.order, o.to_string(), o);
                }
            });
        ui.add(egui::Slider::new(&mut p.fovea_deg, 0.0..=30.0).text("fovea deg"));
        ui.horizontal(|ui| {
            for m in ViewMode::ALL {
                ui.radio_value(&mut p.mode, m, m.name());
            }
        });
        ui.horizontal(|ui| {
            ui.label("rates");
            for r in [Rates::Uniform, Rates::Eccentricity] {
                ui.radio_value(&mut p.rates, r, r.name());
            }
            ui.checkbox(&mut p.saccade_refresh, "saccade refresh");
            ui.add_enabled(
                p.saccade_refresh,
                egui::DragValue::new(&mut p.saccade_repay)
                    .range(0.0..=1.0)
                    .speed(0.01)
                    .prefix("repay "),
            );
        });
        ui.horizontal(|ui| {
            ui.label("screen m");
            ui.add(
                egui::DragValue::new(&mut p.screen_m.0)
                    .range(0.05..=5.0)
                    .speed(0.01),
            );
            ui.add(
                egui::DragValue::new(&mut p.screen_m.1)
                    .range(0.05..=5.0)
                    .speed(0.01),
            );
        });
        ui.add(egui::Slider::new(&mut p.distance_m, 0.1..=3.0).text("distance m"));
        ui.horizontal(|ui| {
            ui.checkbox(&mut self.paused, "pause (Space)");
            if ui.button("step (N)").clicked() {
                self.step_once = true;
            }
        });
        ui.separator();
        let o = &mut self.overlays;
        ui.checkbox(&mut o.shown, "overlays (O)");
        ui.horizontal(|ui| {
            ui.checkbox(&mut o.fovea, "fovea 1");
            ui.checkbox(&mut o.cursor, "gaze 2");
            ui.checkbox(&mut o.age, "age 3");
            ui.checkbox(&mut o.phase, "phase 4");
        });
        if let Some(e) = &self.panel_error {
            ui.colored_label(egui::Color32::LIGHT_RED, e);
        }
        ui.separator();
        self.stats_panel(ui);
    }

    fn stats_panel(&self, ui: &mut egui::Ui) {
        let s = &self.stats;
        let mean = |f: fn(&(f64, f64, f64)) -> f64| {
            let n = self.history.len().max(1) as f64;
            self.history.iter().map(f).sum::<f64>() / n
        };
        let frame_ms = mean(|h| h.0);
        ui.label(format!(
            "{:.1} fps  frame {:.2} ms  cpu {:.2} ms  gpu {:.2} ms",
            if frame_ms > 0.0 { 1e3 / frame_ms } else { 0.0 },
            frame_ms,
            mean(|h| h.1),
            mean(|h| h.2)
        ));
        for (name, ms) in &s.gpu_ms {
            ui.label(format!("  {name}: {ms:.2} ms"));
        }
        let mut rays = vec![s.primary_rays];
        rays.extend(&s.secondary_rays);
        ui.label(format!("rays per pass: {rays:?}"));
        let g = s.followed.unwrap_or_default();
        let drops = self.gaze.feed.stats().dropped_total();
        ui.label(format!(
            "gaze ({:.0}, {:.0})  age {}  drops {drops}{}",
            s.gaze.0,
            s.gaze.1,
            g.age_ms.map_or("-".into(), |a| format!("{a:.1} ms")),
            if g.stale { "  STALE (fovea holds)" } else { "" }
        ));
        if let Some(r) = &self.rain {
            ui.label(format!(
                "physics {:.2} ms  {}/{} balls on coarse stand-ins ({})",
                r.step_ms,
                r.coarse_bodies,
                r.balls(),
                r.proxy()
            ));
        }
        frame_graph(ui, &self.history);
    }

    /// One RRM frame, and its record.
    fn step(&mut self) -> Result<(), String> {
        if let Some(rain) = &mut self.rain {
            rain.step(&mut self.renderer)?;
        }
        let t0 = Instant::now();
        self.renderer.step(false).map_err(|e| e.to_string())?;
        let t1 = Instant::now();
        // The degraded baseline's periphery is filled in where it is shown (nothing for RRM).
        self.renderer.compose().map_err(|e| e.to_string())?;
        let t2 = Instant::now();
        self.stats = self.renderer.stats().map_err(|e| e.to_string())?;
        self.times = StepTimes {
            step_ms: ms(t1 - t0),
            compose_ms: ms(t2 - t1),
            stats_ms: ms(t2.elapsed()),
            stepped: true,
        };
        self.shown += 1;
        let s = &self.stats;
        let gpu: f64 = if s.gpu_ms.is_empty() {
            s.frame_ms - s.cpu_ms
        } else {
            s.gpu_ms.iter().map(|p| p.1).sum()
        };
        let [ox, oy] = [self.placement.origin.0, self.placement.origin.1];
        let (w, h) = self.renderer.size();
        self.pending = Some(Record {
            frame: s.frame,
            gaze: s.gaze,
            fovea: s.fovea,
            cpu_ms: s.cpu_ms,
            gpu_ms: gpu,
            gaze_age_ms: s.followed.and_then(|f| f.age_ms),
            gaze_stale: s.followed.is_some_and(|f| f.stale),
            gaze_drops: self.gaze.feed.stats().dropped_total(),
            mode: self.applied.mode.name(),
            overlays: self.overlays.names(),
            paused: self.paused,
            image: [ox, oy, w, h],
            rays: s.rays(),
            physics_ms: self.rain.as_ref().map(|r| r.step_ms),
            coarse_bodies: self.rain.as_ref().map(|r| r.coarse_bodies),
            blit: self.blit.name(),
            n: self.renderer.schedule().n(),
            rates: self.renderer.schedule().config.rates.name(),
            saccade: s.saccade,
            saccade_rays: s.saccade_rays,
            ..Record::default()
        });
        Ok(())
    }

    /// Writes the previous frame's record now that its present time is known.
    fn flush_record(&mut self, now: Instant) -> Result<(), String> {
        let Some(mut r) = self.pending.take() else {
            return Ok(());
        };
        if let (Some(s), Some(e)) = (self.last_start, self.last_end) {
            r.present_ms = now.duration_since(e).as_secs_f64() * 1e3;
            r.frame_ms = now.duration_since(s).as_secs_f64() * 1e3;
        }
        r.present_clock_us = stats_log::monotonic_us(now);
        if self.history.len() == HISTORY {
            self.history.pop_front();
        }
        self.history.push_back((r.frame_ms, r.cpu_ms, r.gpu_ms));
        match &mut self.log {
            Some(l) => l.write(&r),
            None => Ok(()),
        }
    }

    /// The side panel and the layout: keys, controls, the image's place in the window, a render
    /// that follows the window's size. Runs when the panel is due, not every frame.
    pub fn ui(&mut self, ui: &mut egui::Ui) -> Result<(), String> {
        let ctx = ui.ctx().clone();
        self.keys(&ctx);
        egui::Panel::left("controls")
            .resizable(false)
            .exact_size(PANEL_W)
            .show(ui, |ui| self.side_panel(ui));
        let ppp = ctx.pixels_per_point();
        let minimised = ctx.input(|i| i.viewport().minimized) == Some(true);
        let rect = egui::CentralPanel::no_frame()
            .show(ui, |ui| {
                let rect = ui.available_rect_before_wrap();
                ui.allocate_rect(rect, egui::Sense::hover());
                rect
            })
            .inner;
        let px = |v: f32| (v * ppp).round() as i64;
        let area = [
            px(rect.min.x),
            px(rect.min.y),
            px(rect.max.x),
            px(rect.max.y),
        ];
        let avail = (
            (rect.width() * ppp).floor().max(0.0) as u32,
            (rect.height() * ppp).floor().max(0.0) as u32,
        );
        if self.opts.size.is_none()
            && self.gaze.is_mouse()
            && !minimised
            && avail.0 >= MIN_RENDER
            && avail.1 >= MIN_RENDER
            && avail != self.renderer.size()
        {
            self.rebuild(avail, false)?;
        }
        let (w, h) = self.renderer.size();
        // 1:1 at whole physical pixels, centred when the image is smaller (letterbox).
        let ox = area[0].max(0) as u32 + avail.0.saturating_sub(w) / 2;
        let oy = area[1].max(0) as u32 + avail.1.saturating_sub(h) / 2;
        self.placement = Placement {
            area,
            origin: (ox, oy),
        };
        self.apply_panel();
        self.ui_wanted = false;
        Ok(())
    }

    /// The pointer is at `pos` (physical pixels in the window; None: it left the window).
    pub fn pointer(&mut self, pos: Option<(f64, f64)>) {
        self.pointer_at = pos;
    }

    /// With the mouse as the gaze source, the fovea follows the pointer while it is over the
    /// image's part of the window: one sample a frame, so the source never goes stale there.
    fn follow_pointer(&mut self) {
        let Some(p) = self.pointer_at else { return };
        let a = self.placement.area;
        let inside =
            p.0 >= a[0] as f64 && p.0 < a[2] as f64 && p.1 >= a[1] as f64 && p.1 < a[3] as f64;
        if inside {
            let (ox, oy) = self.placement.origin;
            self.gaze
                .push_pointer(p.0 - f64::from(ox), p.1 - f64::from(oy));
        }
    }

    /// The part of the window right of the side panel, physical pixels.
    pub fn area(&self) -> [i64; 4] {
        self.placement.area
    }

    /// The start of a frame: the last frame's record is written with its whole time.
    pub fn begin(&mut self, now: Instant) -> Result<(), String> {
        self.flush_record(now)?;
        self.last_start = Some(now);
        self.first_start.get_or_insert(now);
        Ok(())
    }

    /// The session ends: the last frame's record is written (its time runs to now).
    pub fn end(&mut self) -> Result<(), String> {
        self.flush_record(Instant::now())
    }

    /// The frame's step (unless paused, minimised or past the frame limit); the frame limit
    /// asks for the final screenshot or ends the session.
    pub fn tick(&mut self, minimised: bool) -> Result<(), String> {
        self.times = StepTimes::default();
        if self.opts.lose_device_after == Some(self.shown) {
            // The test hook: as a driver reset would, between two frames.
            self.renderer.lose_device();
        }
        if !minimised
            && !self.finishing
            && !self.limit_reached()
            && (!self.paused || self.step_once)
        {
            self.follow_pointer();
            self.step()?;
            self.step_once = false;
        }
        if !self.finishing && self.limit_reached() {
            self.finishing = true;
            match self.opts.screenshot.clone() {
                Some(p) => self.request_shot(p),
                None => self.quit = true,
            }
        }
        self.last_end = Some(Instant::now());
        Ok(())
    }

    /// `--frames` or `--seconds` reached.
    fn limit_reached(&self) -> bool {
        let frames = self.opts.frames.is_some_and(|n| self.shown >= n);
        let ran = self.first_start.map(|t| t.elapsed().as_secs_f64());
        frames || self.opts.seconds.zip(ran).is_some_and(|(s, r)| r >= s)
    }

    /// Writes `--summary-json` (once) with how the run ended.
    pub fn write_summary(&mut self, outcome: Option<&Failure>) -> Result<(), String> {
        let Some(file) = self.summary.take() else {
            return Ok(());
        };
        let feed = self.gaze.feed.stats();
        file.write(&Summary::new(
            self.shown,
            self.first_start.map_or(0.0, |t| t.elapsed().as_secs_f64()),
            summary::Gaze::new(&self.gaze.name, &feed, self.gaze.counters()),
            outcome,
        ))
    }

    /// What this frame shows: the renderer's newest buffers (asked after every step, as
    /// reprojection alternates two targets), where, and with which overlays.
    pub fn shown(&self) -> Shown<'_> {
        let s = &self.stats;
        let o = &self.overlays;
        let (w, h) = self.renderer.size();
        let (pixels, last) = self.renderer.display_buffers();
        let (ox, oy) = self.placement.origin;
        Shown {
            pixels,
            last,
            view: ViewGpu {
                origin: [ox as f32, oy as f32],
                size: [w, h],
                frame: self.renderer.frame().saturating_sub(1) as u32,
                n: self.renderer.schedule().n(),
                flags: self.image_flags(),
                _pad: 0,
            },
            marks: marks::Layout {
                area: self.placement.area,
                origin: (i64::from(ox), i64::from(oy)),
                size: (w, h),
                fovea: s.fovea.filter(|_| o.shown && o.fovea),
                cursor: (o.shown && o.cursor).then_some(s.gaze),
            },
        }
    }

    /// How the frame just painted reached the screen (for its record).
    pub fn shown_by(&mut self, blit: Blit) {
        if let Some(r) = &mut self.pending {
            r.blit = blit.name();
        }
    }

    /// The last stepped frame's statistics.
    pub fn stats(&self) -> &FrameStats {
        &self.stats
    }

    pub fn renderer(&mut self) -> &mut Renderer {
        &mut self.renderer
    }

    /// The panel's mode, applied at once (the live bench switches modes between phases).
    pub fn set_mode(&mut self, mode: ViewMode) -> Result<(), String> {
        self.panel.mode = mode;
        self.apply_panel();
        match self.panel_error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    pub fn set_overlays(&mut self, o: Overlays) {
        self.overlays = o;
        self.ui_wanted = true;
    }

    pub fn set_paused(&mut self, paused: bool) {
        self.paused = paused;
    }
}

fn ms(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn panel_copy(p: &Panel) -> Panel {
    Panel {
        scene: p.scene.clone(),
        order: p.order.clone(),
        ..*p
    }
}

/// Frame time (white), renderer CPU (green) and GPU (orange) over the last frames.
fn frame_graph(ui: &mut egui::Ui, history: &VecDeque<(f64, f64, f64)>) {
    let (rect, _) =
        ui.allocate_exact_size(egui::vec2(ui.available_width(), 80.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, egui::Color32::from_gray(20));
    let max = history
        .iter()
        .map(|h| h.0.max(h.1).max(h.2))
        .fold(1.0, f64::max);
    let point = |i: usize, v: f64| {
        egui::pos2(
            rect.left() + rect.width() * i as f32 / HISTORY as f32,
            rect.bottom() - rect.height() * (v / max) as f32,
        )
    };
    for (k, colour) in [
        (0, egui::Color32::WHITE),
        (1, egui::Color32::GREEN),
        (2, egui::Color32::ORANGE),
    ] {
        let pts: Vec<egui::Pos2> = history
            .iter()
            .enumerate()
            .map(|(i, h)| point(i, [h.0, h.1, h.2][k]))
            .collect();
        painter.add(egui::Shape::line(pts, egui::Stroke::new(1.0, colour)));
    }
    painter.text(
        rect.left_top(),
        egui::Align2::LEFT_TOP,
        format!("{max:.1} ms"),
        egui::FontId::monospace(10.0),
        egui::Color32::GRAY,
    );
}

/// The spec is checked and the source started before the window opens, so a bad spec or a
/// port in use fails at once with a clear message.
pub fn start_gaze(opts: &Options, render: (u32, u32)) -> Result<GazeInput, String> {
    let spec = GazeSpec::parse(&opts.gaze)?;
    let tracker = opts.tracker_size.unwrap_or(render);
    GazeInput::start(&spec, tracker, render, opts.display)
}
