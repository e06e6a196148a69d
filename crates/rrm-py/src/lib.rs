//! The thin PyO3 layer over rrm-core: one file per topic, one error mapping.

mod errors;
mod gaze;
mod renderer;
mod scene;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("DeviceError", m.py().get_type::<errors::DeviceError>())?;
    m.add_class::<scene::PyScene>()?;
    m.add_class::<renderer::PyRenderer>()?;
    m.add_function(wrap_pyfunction!(renderer::adapters, m)?)?;
    m.add_function(wrap_pyfunction!(gaze::gaze_synthetic_trace, m)?)?;
    m.add_function(wrap_pyfunction!(gaze::gaze_load_trace, m)?)?;
    m.add_function(wrap_pyfunction!(gaze::gaze_remap, m)?)?;
    Ok(())
}
