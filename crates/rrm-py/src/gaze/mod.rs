//! Gaze for `rrm.gaze`, by topic: traces and remapping (`traces`), tracker-to-render mapping
//! (`mapping`), the filter stage (`filter`), the live sources and their feeds (`sources`), and
//! the wire formats (`parsers`).

mod filter;
mod mapping;
mod parsers;
mod sources;
mod traces;

pub use filter::{PyFilterConfig, PyOneEuro};
pub use mapping::PyMapping;
pub use parsers::{gaze_clock_ns, gaze_hid_example, gaze_native_datagram, gaze_parse_hid_report};
pub use sources::{feed_of, PyPushSource, PyReplaySource, PySample, PySource, PyUdpSource};
pub use traces::{gaze_load_trace, gaze_remap, gaze_synthetic_trace};

use crate::errors::to_py;
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rrm_core::gaze::Screen;
use rrm_core::schedule::Display;

type Arr<'py> = Bound<'py, PyArray1<f64>>;

/// The default display of every source (`Display::DEFAULT`), exported to Python.
pub const DEFAULT_SCREEN_SIZE_M: (f64, f64) = (
    Display::DEFAULT.width_m as f64,
    Display::DEFAULT.height_m as f64,
);
pub const DEFAULT_VIEWING_DISTANCE_M: f64 = Display::DEFAULT.distance_m as f64;

pub fn display(size_m: (f64, f64), distance_m: f64) -> Display {
    Display {
        width_m: size_m.0 as f32,
        height_m: size_m.1 as f32,
        distance_m: distance_m as f32,
    }
}

fn screen(size_px: (f64, f64), size_m: (f64, f64), distance_m: f64) -> PyResult<Screen> {
    Screen::new(size_px, display(size_m, distance_m)).map_err(to_py)
}

fn finite_pair(what: &str, v: (f64, f64)) -> PyResult<(f64, f64)> {
    if v.0.is_finite() && v.1.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{what} must be finite, got {v:?}"
        )))
    }
}
