//! The window without eframe: winit's event loop, egui-winit for input and window commands, the
//! device and surface, and each frame's order: the UI when the panel is due (panel.rs), the
//! renderer's step, the paint and present (painter.rs). eframe's wgpu painter configures the
//! surface for rendering only and clears and redraws the whole window in one render pass every
//! frame; here the frame is copied in and only the small things are drawn.

use crate::app::ViewerApp;
use crate::args::Options;
use crate::bench_live::{BenchLive, Do};
use crate::failure::Failure;
use crate::painter::Painter;
use crate::panel::PanelClock;
use crate::prepare::Prepared;
use crate::screenshot;
use crate::surface::Surface;
use egui_winit::winit;
use rrm_core::gpu::Gpu;
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

/// While minimised, how often to look again (nothing is rendered).
const MINIMISED_POLL: Duration = Duration::from_millis(100);

/// Everything the window needs before it opens.
pub struct Start {
    pub opts: Options,
    pub prepared: Prepared,
    pub render: (u32, u32),
    pub window: (u32, u32),
}

struct Running {
    window: Arc<Window>,
    gpu: Gpu,
    ctx: egui::Context,
    input: egui_winit::State,
    info: egui::ViewportInfo,
    painter: Painter,
    app: ViewerApp,
    clock: PanelClock,
    bench: Option<BenchLive>,
    minimised: bool,
}

#[derive(Default)]
struct Shell {
    start: Option<Start>,
    running: Option<Running>,
    error: Option<Failure>,
}

fn no_window(e: impl std::fmt::Display) -> Failure {
    Failure::Display(format!(
        "cannot open the window: {e} (a display is needed: DISPLAY or WAYLAND_DISPLAY, and a \
         Vulkan driver that can present to it)"
    ))
}

/// What ended a run: the device, when it is lost (whichever call noticed first), else `e`.
fn during_run(gpu: &Gpu, e: String) -> Failure {
    match gpu.alive() {
        Err(lost) => Failure::Display(format!("the GPU device was lost: {lost}")),
        Ok(()) => Failure::Run(e),
    }
}

/// Opens the window and runs it until it closes; the first error ends it and is returned.
pub fn run(start: Start) -> Result<(), Failure> {
    let event_loop = EventLoop::new().map_err(no_window)?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut shell = Shell {
        start: Some(start),
        ..Shell::default()
    };
    event_loop.run_app(&mut shell).map_err(no_window)?;
    if let Some(r) = &mut shell.running {
        // How the run ended goes in the summary too; failing to write it fails a run that
        // had not failed already.
        if let Err(e) = r.app.write_summary(shell.error.as_ref()) {
            shell.error.get_or_insert(Failure::Run(e));
        }
    }
    match shell.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

impl Shell {
    fn fail(&mut self, el: &ActiveEventLoop, e: Failure) {
        self.error.get_or_insert(e);
        el.exit();
    }
}

impl ApplicationHandler for Shell {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        let Some(start) = self.start.take() else {
            return;
        };
        match Running::new(el, start) {
            Ok(r) => self.running = Some(r),
            Err(e) => self.fail(el, e),
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(r) = &mut self.running else {
            return;
        };
        if let Err(e) = r.on_event(event) {
            let f = during_run(&r.gpu, e);
            self.fail(el, f);
        }
    }

    fn about_to_wait(&mut self, el: &ActiveEventLoop) {
        let Some(r) = &mut self.running else {
            return;
        };
        if r.app.quit {
            if let Err(e) = r.app.end() {
                let f = during_run(&r.gpu, e);
                self.error.get_or_insert(f);
            }
            el.exit();
        } else if r.minimised && r.window.is_minimized() == Some(true) {
            el.set_control_flow(ControlFlow::WaitUntil(Instant::now() + MINIMISED_POLL));
        } else {
            r.minimised = false;
            el.set_control_flow(ControlFlow::Poll);
            r.window.request_redraw();
        }
    }
}

impl Running {
    fn new(el: &ActiveEventLoop, s: Start) -> Result<Running, Failure> {
        let ctx = egui::Context::default();
        let builder = egui::ViewportBuilder::default()
            .with_title("rrm")
            .with_inner_size([s.window.0 as f32, s.window.1 as f32]);
        let window = Arc::new(egui_winit::create_window(&ctx, el, &builder).map_err(no_window)?);
        let instance = wgpu::Instance::new(rrm_core::gpu::instance_descriptor());
        let surface = instance.create_surface(window.clone()).map_err(no_window)?;
        let all = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::VULKAN));
        let presents: Vec<wgpu::Adapter> = all
            .iter()
            .filter(|a| a.is_surface_supported(&surface))
            .cloned()
            .collect();
        if presents.is_empty() && !all.is_empty() {
            return Err(no_window("no Vulkan adapter here can present to it"));
        }
        let adapter = rrm_core::gpu::pick(presents, &s.opts.device)
            .map_err(|e| Failure::Display(e.to_string()))?;
        let info = adapter.get_info();
        let (device, queue) =
            pollster::block_on(adapter.request_device(&rrm_core::gpu::device_descriptor(&adapter)))
                .map_err(|e| Failure::Display(format!("could not open '{}': {e}", info.name)))?;
        let gpu = Gpu::from_device(&adapter, device, queue);
        let size = window.inner_size();
        let surface = Surface::new(
            surface,
            &adapter,
            &gpu.device,
            (size.width, size.height),
            s.opts.immediate,
        )
        .map_err(Failure::Display)?;
        let painter = Painter::new(&gpu.device, surface);
        let bench = s.opts.bench_live.clone().map(|out| {
            let c = &painter.surface.config;
            let what = format!("{:?}, {:?}", c.format, c.present_mode);
            BenchLive::new(out, what, (c.width, c.height))
        });
        let order = painter.pixel_order();
        let blit = painter.blit();
        let app = ViewerApp::new(s.opts, s.prepared, gpu.clone(), s.render, order, blit)
            .map_err(|e| during_run(&gpu, e))?;
        let input = egui_winit::State::new(
            ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            window.theme(),
            Some(Painter::max_texture_side(&gpu.device)),
        );
        let mut vinfo = egui::ViewportInfo::default();
        egui_winit::update_viewport_info(&mut vinfo, &ctx, &window, true);
        Ok(Running {
            window,
            gpu,
            ctx,
            input,
            info: vinfo,
            painter,
            app,
            clock: PanelClock::default(),
            bench,
            minimised: false,
        })
    }

    fn on_event(&mut self, event: WindowEvent) -> Result<(), String> {
        match &event {
            WindowEvent::RedrawRequested => return self.frame(),
            WindowEvent::CloseRequested => {
                self.app.quit = true;
                return Ok(());
            }
            WindowEvent::Resized(s) => self.painter.surface.resize((s.width, s.height)),
            _ => {}
        }
        let response = self.input.on_window_event(&self.window, &event);
        match event {
            WindowEvent::CursorMoved { position, .. } => {
                let over_panel = position.x < self.app.area()[0] as f64;
                self.clock
                    .pointer(over_panel, self.input.is_any_pointer_button_down());
                self.app.pointer(Some((position.x, position.y)));
            }
            WindowEvent::CursorLeft { .. } => {
                self.clock.pointer(false, false);
                self.app.pointer(None);
            }
            _ => self.clock.event(response.repaint),
        }
        Ok(())
    }

    /// One frame: the UI if due, the step, the paint and present (or, in the live bench's
    /// step phases, the step alone).
    fn frame(&mut self) -> Result<(), String> {
        let start = Instant::now();
        self.minimised = self.window.is_minimized() == Some(true);
        if self.minimised {
            return Ok(());
        }
        let poll_ms = start.elapsed().as_secs_f64() * 1e3;
        self.app.begin(start)?;
        let todo = match &mut self.bench {
            Some(b) => b.begin(start, &mut self.app)?,
            None => Some(Do::Frame),
        };
        match todo {
            None => return Ok(()),
            Some(Do::StepOnly) => {
                let b = self.bench.as_mut().expect("a bench phase");
                return b.step(&mut self.app);
            }
            Some(Do::PresentOnly) => {
                let times = self.painter.present_bare(&self.gpu)?;
                let b = self.bench.as_mut().expect("a bench phase");
                b.frame(start, None, &self.app, times, poll_ms);
                return Ok(());
            }
            Some(Do::Frame) => {}
        }
        let ui = match self.clock.due(start, self.app.ui_wanted) {
            true => {
                let t = Instant::now();
                self.run_ui(t)?;
                Some(t.elapsed().as_secs_f64() * 1e3)
            }
            false => None,
        };
        self.app.tick(false)?;
        // A screenshot shows the panel as it is now: it waits for a frame whose UI ran.
        let shot = ui.and_then(|_| self.app.take_shot());
        let (times, image) = self
            .painter
            .paint(&self.gpu, &self.app.shown(), shot.is_some())?;
        if let Some(b) = times.blit {
            self.app.shown_by(b);
        }
        match (shot, image) {
            (Some(path), Some(img)) => self.app.shot_taken(screenshot::save_png(&path, &img))?,
            (Some(path), None) => self.app.retry_shot(path),
            _ => {}
        }
        if let Some(b) = &mut self.bench {
            b.frame(start, ui, &self.app, times, poll_ms);
        }
        Ok(())
    }

    fn run_ui(&mut self, now: Instant) -> Result<(), String> {
        egui_winit::update_viewport_info(&mut self.info, &self.ctx, &self.window, false);
        let mut raw = self.input.take_egui_input(&self.window);
        raw.viewports
            .insert(egui::ViewportId::ROOT, self.info.clone());
        let mut result = Ok(());
        let app = &mut self.app;
        let out = self.ctx.run_ui(raw, |ui| {
            if let Err(e) = app.ui(ui) {
                result = Err(e);
            }
        });
        self.input
            .handle_platform_output(&self.window, out.platform_output);
        let primitives = self.ctx.tessellate(out.shapes, out.pixels_per_point);
        let panel_w = self.app.area()[0].max(0) as u32;
        self.painter.set_ui(
            &self.gpu,
            primitives,
            out.textures_delta,
            out.pixels_per_point,
            panel_w,
        );
        let mut repaint = Duration::MAX;
        for (id, vo) in out.viewport_output {
            if id == egui::ViewportId::ROOT {
                repaint = vo.repaint_delay;
                let mut actions = Vec::new();
                egui_winit::process_viewport_commands(
                    &self.ctx,
                    &mut self.info,
                    vo.commands,
                    &self.window,
                    &mut actions,
                );
            }
        }
        self.clock.ran(now, repaint);
        result
    }
}
