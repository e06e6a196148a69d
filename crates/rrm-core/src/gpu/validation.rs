//! The Khronos validation layer as a test of every GPU call: with `RRM_VALIDATION=1` every
//! instance rrm makes (the renderer's and the viewer's) asks wgpu for `InstanceFlags::VALIDATION`
//! (and `DEBUG`, which brings the debug messenger),
//! and what the layer reports as an error, which wgpu-hal logs through `log`, is caught here and
//! turned into the `Error::Device` of the next call that checks for errors (`Gpu::take_error`,
//! after every frame), so the test that caused it fails. Also printed to stderr as it arrives.
//! Needs the layer installed (Debian: vulkan-validationlayers; `make test-validation` installs
//! it). `RRM_VALIDATION=verbose` also prints the layer's warnings and notes (not failures).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, OnceLock};

/// The environment variable that turns validation on ("1", or "verbose").
pub const ENV: &str = "RRM_VALIDATION";

/// Whether validation is asked for; the logger is installed the first time it is.
pub fn enabled() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| {
        let v = std::env::var(ENV).unwrap_or_default();
        let on = v == "1" || v == "verbose";
        VERBOSE.get_or_init(|| v == "verbose");
        if on && log::set_logger(&LAYER).is_ok() {
            log::set_max_level(log::LevelFilter::Debug);
        }
        on
    })
}

static VERBOSE: OnceLock<bool> = OnceLock::new();

/// The first validation error since the last call, if any (the rest are dropped with it: one
/// failure is enough to fail a test, and the first is the cause).
pub fn take() -> Option<String> {
    let mut found = LAYER.found.lock().unwrap_or_else(|e| e.into_inner());
    let first = (!found.is_empty()).then(|| found.remove(0));
    found.clear();
    first
}

/// Where wgpu-hal's Vulkan debug messenger logs the layer's messages.
const LAYER_TARGET: &str = "wgpu_hal::vulkan::instance";

struct Layer {
    found: Mutex<Vec<String>>,
    /// The last message was not ours: its detail lines are dropped with it.
    skipping: AtomicBool,
}

static LAYER: Layer = Layer {
    found: Mutex::new(Vec::new()),
    skipping: AtomicBool::new(false),
};

/// Messages of the layer that are not errors of ours, each with why (matched on the text):
/// - Debian bookworm's layer (1.3.239, early 2023) predates SPIR-V's SourceLanguage WGSL (10),
///   which naga writes in OpSource when wgpu's DEBUG flag asks for debug info; its spirv-val
///   rejects the module at that operand. naga validates every module itself before it is made.
const NOT_OURS: &[&str] = &["Invalid source language operand: 10"];

/// wgpu-hal's note (at debug level) when the layer asked for is not installed: validation would
/// silently not happen, so it counts as an error.
const NO_LAYER: &str = "unable to find layer";

impl log::Log for Layer {
    fn enabled(&self, m: &log::Metadata<'_>) -> bool {
        m.target().starts_with(LAYER_TARGET)
    }

    fn log(&self, r: &log::Record<'_>) {
        if !self.enabled(r.metadata()) {
            return;
        }
        let mut msg = r.args().to_string();
        if r.level() != log::Level::Error {
            if !msg.contains(NO_LAYER) {
                // The layer's warnings and notes (best practices) are not failures.
                if VERBOSE.get() == Some(&true) {
                    eprintln!("rrm: Vulkan validation ({}): {msg}", r.level());
                }
                return;
            }
            msg = format!("{ENV}=1 but {msg} (Debian: apt-get install vulkan-validationlayers)");
        }
        // wgpu-hal logs a message, then its queues, command buffers and objects on lines of
        // their own (starting with a tab): those follow their message's fate.
        let detail = msg.starts_with('\t');
        if !detail {
            // Errors of type VALIDATION are the layer's findings; GENERAL ones are the
            // loader's (no driver found: the environment, reported where it fails).
            let kind = msg.split(" [").next().unwrap_or("");
            let validation = kind.contains("VALIDATION") || msg.contains(NO_LAYER);
            let ours = validation && !NOT_OURS.iter().any(|n| msg.contains(n));
            self.skipping.store(!ours, Ordering::Relaxed);
        }
        if self.skipping.load(Ordering::Relaxed) {
            return;
        }
        eprintln!("rrm: Vulkan validation: {msg}");
        if !detail {
            let mut found = self.found.lock().unwrap_or_else(|e| e.into_inner());
            found.push(msg);
        }
    }

    fn flush(&self) {}
}

#[cfg(test)]
mod tests {
    use super::*;
    use log::{Level, Log};

    #[test]
    fn errors_of_the_layer_and_a_missing_layer_are_kept_the_rest_not() {
        let layer = Layer {
            found: Mutex::new(Vec::new()),
            skipping: AtomicBool::new(false),
        };
        let rec = |level: Level, target: &str, msg: &str| {
            // One expression: format_args! borrows temporaries that live to its end.
            layer.log(
                &log::Record::builder()
                    .level(level)
                    .target(target)
                    .args(format_args!("{msg}"))
                    .build(),
            );
        };
        rec(Level::Error, LAYER_TARGET, "VALIDATION [VUID-1] bad");
        rec(Level::Error, LAYER_TARGET, "\tobjects: (type: BUFFER)");
        rec(
            Level::Warn,
            LAYER_TARGET,
            "PERFORMANCE [BestPractices] slow",
        );
        rec(Level::Error, "wgpu_core::device", "not the layer");
        rec(Level::Error, LAYER_TARGET, "GENERAL [Loader Message (0x0)]");
        rec(
            Level::Error,
            LAYER_TARGET,
            "VALIDATION [X] Invalid source language operand: 10",
        );
        let missing = "InstanceFlags::VALIDATION requested, but unable to find layer: X";
        rec(Level::Debug, LAYER_TARGET, missing);
        let found = layer.found.lock().unwrap();
        assert_eq!(found.len(), 2, "{found:?}");
        assert_eq!(found[0], "VALIDATION [VUID-1] bad");
        assert!(found[1].starts_with("RRM_VALIDATION=1 but") && found[1].contains("apt-get"));
    }
}
