//! Gaze traces (synthetic, recorded files) and the mapping of pixels between screens by visual angle.

use super::{screen, Arr};
use crate::convert;
use crate::errors::to_py;
use numpy::PyReadonlyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rrm_core::gaze::recorded::{self, RecordFormat};
use rrm_core::gaze::synthetic;

/// A synthetic fixation/saccade trace in render pixels (see rrm.gaze.synthetic_trace).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn gaze_synthetic_trace<'py>(
    py: Python<'py>,
    duration_s: f64,
    rate_hz: f64,
    size_px: (f64, f64),
    screen_size_m: (f64, f64),
    viewing_distance_m: f64,
    seed: u64,
    blinks_per_min: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let s = screen(size_px, screen_size_m, viewing_distance_m)?;
    let params = synthetic::Params {
        blinks_per_min,
        ..Default::default()
    };
    let (t, sac) = py
        .detach(|| synthetic::generate(&s, duration_s, rate_hz, &params, seed))
        .map_err(to_py)?;
    convert::synthetic_trace(py, t, sac)
}

/// A recorded gaze file in its own units, of `format` (None: detected), with its format,
/// whether it is normalised, its screen where the file gives one, its events, blocks and
/// skipped lines; `block` picks one of an ASC file's recording blocks (None: all).
#[pyfunction]
#[pyo3(signature = (path, format = None, min_confidence = recorded::MIN_CONFIDENCE, block = None))]
pub fn gaze_load_trace<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    format: Option<&str>,
    min_confidence: f64,
    block: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let format = format.map(RecordFormat::parse).transpose().map_err(to_py)?;
    let opts = recorded::Options {
        min_confidence,
        block,
    };
    let rec = py
        .detach(|| recorded::load_with(&path, format, &opts))
        .map_err(to_py)?;
    convert::recording(py, rec)
}

/// Maps pixel arrays from one screen to another along the same lines of sight.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn gaze_remap<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    src_size_px: (f64, f64),
    src_screen_m: (f64, f64),
    src_distance_m: f64,
    dst_size_px: (f64, f64),
    dst_screen_m: (f64, f64),
    dst_distance_m: f64,
) -> PyResult<(Arr<'py>, Arr<'py>)> {
    let src = screen(src_size_px, src_screen_m, src_distance_m)?;
    let dst = screen(dst_size_px, dst_screen_m, dst_distance_m)?;
    let (x, y) = (x.as_slice()?, y.as_slice()?);
    if x.len() != y.len() {
        return Err(PyValueError::new_err(format!(
            "x and y must have the same length, got {} and {}",
            x.len(),
            y.len()
        )));
    }
    let (u, v): (Vec<f64>, Vec<f64>) = x
        .iter()
        .zip(y)
        .map(|(&a, &b)| src.remap_to(&dst, a, b))
        .unzip();
    Ok(convert::columns(py, u, v))
}
