//! rrm-view: the live view. An egui window on the renderer's own wgpu device, driven by the
//! mouse or an eye tracker; scriptable (`--frames`, `--screenshot`, `--stats-json`) for tests
//! and experiments. `run` is the whole program; the binary and `rrm view` call it.

pub mod app;
pub mod args;
pub mod display;
pub mod gaze_input;
mod hidraw;
pub mod physics;
pub mod scenes;
mod screenshot;
pub mod stats_log;

use args::{Options, DEFAULT_WINDOW, TRACKER_RENDER_SIZE, USAGE};
use eframe::egui_wgpu::{self, WgpuSetup, WgpuSetupCreateNew};
use std::io::Write;
use std::sync::{Arc, Mutex};

/// The render size before the window has laid out: the window less the side panel, or the
/// fixed size, or the tracker's default.
fn first_render_size(o: &Options, mouse: bool) -> (u32, u32) {
    if let Some(s) = o.size {
        return s;
    }
    if !mouse {
        return TRACKER_RENDER_SIZE;
    }
    let (w, h) = o.window.unwrap_or(DEFAULT_WINDOW);
    (w.saturating_sub(app::PANEL_W as u32).max(16), h.max(16))
}

/// Tall enough for the side panel's controls and stats.
const MIN_WINDOW_H: u32 = 720;

fn window_size(o: &Options, render: (u32, u32)) -> (u32, u32) {
    let fit = |(w, h): (u32, u32)| (w + app::PANEL_W as u32, h.max(MIN_WINDOW_H));
    match (o.window, o.size) {
        (Some(w), _) => w,
        (None, Some(s)) => fit(s),
        (None, None) if o.gaze != "mouse" => fit(render),
        _ => DEFAULT_WINDOW,
    }
}

fn wgpu_options(o: &Options) -> egui_wgpu::WgpuConfiguration {
    let device = o.device.clone();
    let setup = WgpuSetupCreateNew {
        instance_descriptor: rrm_core::gpu::instance_descriptor(),
        native_adapter_selector: Some(Arc::new(move |adapters, _surface| {
            rrm_core::gpu::pick(adapters.to_vec(), &device).map_err(|e| e.to_string())
        })),
        device_descriptor: Arc::new(rrm_core::gpu::device_descriptor),
        ..WgpuSetupCreateNew::without_display_handle()
    };
    egui_wgpu::WgpuConfiguration {
        surface: egui_wgpu::SurfaceConfig {
            present_mode: if o.immediate {
                wgpu::PresentMode::Immediate
            } else {
                wgpu::PresentMode::AutoVsync
            },
            desired_maximum_frame_latency: Some(1),
        },
        wgpu_setup: WgpuSetup::CreateNew(setup),
        ..Default::default()
    }
}

/// The viewer, from its command-line arguments (without the program name). Returns when the
/// window closes; every failure is an `Err` with a message for the user.
pub fn run(args: &[String]) -> Result<(), String> {
    let Some(opts) = args::parse(args)? else {
        // Not println!: it panics when stdout is a closed pipe (`rrm view --help | head`).
        let _ = writeln!(std::io::stdout(), "{USAGE}");
        return Ok(());
    };
    let scene = scenes::build(&opts.scene, opts.depth)?;
    let mouse = gaze_input::GazeSpec::parse(&opts.gaze)?.is_mouse();
    let render = first_render_size(&opts, mouse);
    let gaze = app::start_gaze(&opts, render)?;
    let (ww, wh) = window_size(&opts, render);
    let native = eframe::NativeOptions {
        viewport: eframe::egui::ViewportBuilder::default()
            .with_title("rrm")
            .with_inner_size([ww as f32, wh as f32]),
        wgpu_options: wgpu_options(&opts),
        ..Default::default()
    };
    let outcome: app::Outcome = Arc::new(Mutex::new(None));
    let out = outcome.clone();
    let result = eframe::run_native(
        "rrm",
        native,
        Box::new(move |cc| {
            let rs = cc
                .wgpu_render_state
                .as_ref()
                .ok_or("eframe started without its wgpu renderer")?;
            rs.renderer
                .write()
                .callback_resources
                .insert(app::resources(rs));
            let gpu =
                rrm_core::gpu::Gpu::from_device(&rs.adapter, rs.device.clone(), rs.queue.clone());
            let a = app::ViewerApp::new(opts, scene, gpu, gaze, render, out)?;
            Ok(Box::new(a))
        }),
    );
    if let Some(e) = outcome.lock().unwrap_or_else(|e| e.into_inner()).take() {
        return Err(e);
    }
    result.map_err(|e| {
        format!(
            "cannot open the window: {e} (a display is needed: DISPLAY or WAYLAND_DISPLAY, \
             and a Vulkan driver that can present to it)"
        )
    })
}
