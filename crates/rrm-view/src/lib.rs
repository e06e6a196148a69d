//! rrm-view: the live view. A window on the renderer's own wgpu device, the frame copied onto
//! the screen, egui's side panel beside it; driven by the mouse or an eye tracker; scriptable
//! (`--frames`, `--seconds`, `--screenshot`, `--stats-json`, `--summary-json`, `--bench-live`)
//! for tests and experiments.
//! `run` is the whole program; the binary and `rrm view` call it.

pub mod app;
pub mod args;
mod bench_live;
pub mod blit;
pub mod display;
pub mod failure;
pub mod gaze_input;
mod hidraw;
pub mod marks;
mod painter;
pub mod panel;
pub mod physics;
pub mod prepare;
pub mod scenes;
mod screenshot;
#[cfg(test)]
mod shader_layout;
pub mod stats_log;
pub mod summary;
mod surface;
mod window;

use args::{Options, DEFAULT_WINDOW, TRACKER_RENDER_SIZE, USAGE};
pub use failure::Failure;
use std::io::Write;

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

/// The viewer, from its command-line arguments (without the program name). Returns when the
/// window closes; every failure is a `Failure` with a message for the user and its exit status.
/// Everything the configuration names (flags, scene, gaze source, output files) is checked
/// before the window opens.
pub fn run(args: &[String]) -> Result<(), Failure> {
    let Some(opts) = args::parse(args).map_err(Failure::Config)? else {
        // Not println!: it panics when stdout is a closed pipe (`rrm view --help | head`).
        let _ = writeln!(std::io::stdout(), "{USAGE}");
        return Ok(());
    };
    let mouse = gaze_input::GazeSpec::parse(&opts.gaze)
        .map_err(Failure::Config)?
        .is_mouse();
    let render = first_render_size(&opts, mouse);
    let prepared = prepare::prepare(&opts, render).map_err(Failure::Config)?;
    let window = window_size(&opts, render);
    window::run(window::Start {
        opts,
        prepared,
        render,
        window,
    })
}
