//! The thin PyO3 layer over rrm-core: one file per topic, one error mapping (`errors`), and one
//! place that builds what the API returns (`convert`).

mod convert;
mod errors;
mod gaze;
mod mesh;
mod physics;
mod registry;
mod renderer;
mod scene;
mod view;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("DeviceError", m.py().get_type::<errors::DeviceError>())?;
    m.add("DEFAULT_SCREEN_SIZE_M", gaze::DEFAULT_SCREEN_SIZE_M)?;
    m.add(
        "DEFAULT_VIEWING_DISTANCE_M",
        gaze::DEFAULT_VIEWING_DISTANCE_M,
    )?;
    m.add(
        "GAZE_MIN_CONFIDENCE",
        rrm_core::gaze::recorded::MIN_CONFIDENCE,
    )?;
    m.add(
        "GAZE_TRACE_FORMATS",
        rrm_core::gaze::recorded::FORMATS.map(|f| f.name()).to_vec(),
    )?;
    registry::add_constants(m)?;
    m.add_function(wrap_pyfunction!(registry::scene_registry, m)?)?;
    m.add_function(wrap_pyfunction!(registry::shared_dir, m)?)?;
    m.add_function(wrap_pyfunction!(registry::models_dir, m)?)?;
    m.add_function(wrap_pyfunction!(registry::set_package_data, m)?)?;
    m.add_function(wrap_pyfunction!(registry::max_period, m)?)?;
    m.add_function(wrap_pyfunction!(registry::eccentricity_deg, m)?)?;
    m.add_class::<scene::PyScene>()?;
    m.add_class::<renderer::PyRenderer>()?;
    m.add_class::<mesh::PyMesh>()?;
    m.add_class::<physics::PyWorld>()?;
    m.add_function(wrap_pyfunction!(mesh::trace, m)?)?;
    m.add_function(wrap_pyfunction!(mesh::trace_reference, m)?)?;
    m.add_function(wrap_pyfunction!(renderer::adapters, m)?)?;
    m.add_function(wrap_pyfunction!(gaze::gaze_synthetic_trace, m)?)?;
    m.add_function(wrap_pyfunction!(gaze::gaze_load_trace, m)?)?;
    m.add_function(wrap_pyfunction!(gaze::gaze_remap, m)?)?;
    m.add_function(wrap_pyfunction!(gaze::gaze_parse_hid_report, m)?)?;
    m.add_function(wrap_pyfunction!(gaze::gaze_hid_example, m)?)?;
    m.add_function(wrap_pyfunction!(gaze::gaze_native_datagram, m)?)?;
    m.add_function(wrap_pyfunction!(gaze::gaze_clock_ns, m)?)?;
    m.add_class::<gaze::PySample>()?;
    m.add_class::<gaze::PyMapping>()?;
    m.add_class::<gaze::PyFilterConfig>()?;
    m.add_class::<gaze::PyOneEuro>()?;
    m.add_class::<gaze::PySource>()?;
    m.add_class::<gaze::PyUdpSource>()?;
    m.add_class::<gaze::PyReplaySource>()?;
    m.add_class::<gaze::PyPushSource>()?;
    m.add_function(wrap_pyfunction!(view::view_main, m)?)?;
    Ok(())
}
