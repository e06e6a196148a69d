//! The core's registry of scenes, presets and defaults, and the schedule's own numbers, for
//! Python: `rrm.scenes`, the CLI, the benches and the eval read them here.

use crate::convert;
use crate::errors::{floats, to_py};
use numpy::PyArray2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rrm_core::gaze::hid;
use rrm_core::scene::registry;
use rrm_core::schedule::{Preset, Rates, Schedule};
use rrm_core::ScheduleConfig;
use std::path::PathBuf;

/// The built-in scenes, in order: one dict each (see `convert::builtin`).
#[pyfunction]
pub fn scene_registry(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    registry::SCENES
        .iter()
        .map(|b| convert::builtin(py, b))
        .collect()
}

/// The shared data folder: `$RRM_SHARED`, else `../shared` beside the first of `bases` that
/// has one, else beside the first.
#[pyfunction]
pub fn shared_dir(bases: Vec<PathBuf>) -> PathBuf {
    registry::shared_dir_near(&bases)
}

/// The models folder: `$RRM_MODELS`, else `models` in `shared_dir(bases)`.
#[pyfunction]
pub fn models_dir(bases: Vec<PathBuf>) -> PathBuf {
    registry::models_dir_near(&bases)
}

/// Tells the core where the package's data is (rrm.scenes does, at import), so that its own
/// OBJ reader finds the packaged bunny (the viewer's bunny scenes on a wheel install).
#[pyfunction]
pub fn set_package_data(dir: PathBuf) {
    registry::set_package_data(dir);
}

/// The most frames between two traces of a peripheral pixel for a cycle of `n` blocks: `n`,
/// or the longest period adaptive refresh, eccentricity-graded rates or both allow, plus the
/// pause of a repaid saccade refresh (`Renderer.config["max_period"]`).
#[pyfunction]
#[pyo3(signature = (n, adaptive = false, rates = "uniform", *, saccade_repay = 0.0, saccade_cap = 1.0))]
pub fn max_period(
    n: i64,
    adaptive: bool,
    rates: &str,
    saccade_repay: f64,
    saccade_cap: f64,
) -> PyResult<u32> {
    let n = u32::try_from(n)
        .ok()
        .filter(|n| (1..=4096).contains(n))
        .ok_or_else(|| PyValueError::new_err(format!("n must be in 1..=4096, got {n}")))?;
    let c = ScheduleConfig {
        group: (n, 1),
        reproject: adaptive,
        adaptive,
        rates: Rates::parse(rates).map_err(to_py)?,
        saccade_refresh: saccade_repay > 0.0,
        saccade_repay: saccade_repay as f32,
        saccade_cap: saccade_cap as f32,
        ..ScheduleConfig::default()
    };
    // Validates the saccade refresh's share and cap as configure() would.
    Schedule::new(n, 1, c.clone()).map_err(to_py)?;
    Ok(c.max_period())
}

/// (H, W) float32: the visual angle in degrees between each pixel centre of a `width` x
/// `height` image, shown full screen on the display, and `gaze` (image pixels).
#[pyfunction]
#[pyo3(signature = (width, height, gaze, screen_size_m = crate::gaze::DEFAULT_SCREEN_SIZE_M,
                    viewing_distance_m = crate::gaze::DEFAULT_VIEWING_DISTANCE_M))]
pub fn eccentricity_deg<'py>(
    py: Python<'py>,
    width: i64,
    height: i64,
    gaze: Bound<'py, PyAny>,
    screen_size_m: (f64, f64),
    viewing_distance_m: f64,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let side = |what: &str, v: i64| {
        u32::try_from(v)
            .ok()
            .filter(|v| (1..=16384).contains(v))
            .ok_or_else(|| PyValueError::new_err(format!("{what} must be in 1..=16384, got {v}")))
    };
    let (w, h) = (side("width", width)?, side("height", height)?);
    let g = floats("gaze", &gaze, 2)?;
    let d = crate::gaze::display(screen_size_m, viewing_distance_m);
    d.validate().map_err(to_py)?;
    let v = py.detach(|| d.eccentricity_deg(w, h, (g[0], g[1])));
    convert::map(py, (w, h), v)
}

/// The module's constants: the registry's names and defaults, and the HID usages `rrm.gaze`
/// enumerates devices by.
pub fn add_constants(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("DEFAULT_SIZE", registry::DEFAULT_SIZE)?;
    m.add("PRESETS", Preset::ALL.map(Preset::name).to_vec())?;
    m.add(
        "SCHEDULE_DEFAULTS",
        convert::schedule_config(py, &ScheduleConfig::default())?,
    )?;
    m.add(
        "BUNNY_FILES",
        registry::BUNNY_FILES
            .iter()
            .copied()
            .collect::<std::collections::BTreeMap<_, _>>(),
    )?;
    m.add("BUNNY_TRIANGLES", registry::BUNNY_TRIANGLES)?;
    m.add("LUMPY_SIZE", registry::LUMPY_SIZE)?;
    m.add("RAIN_BODIES", registry::RAIN_BODIES)?;
    m.add("RAIN_SEED", registry::RAIN_SEED)?;
    m.add("HID_USAGE_PAGE", hid::PAGE_EYE_HEAD_TRACKERS)?;
    m.add("HID_USAGE_EYE_TRACKER", hid::USAGE_EYE_TRACKER)?;
    Ok(())
}
