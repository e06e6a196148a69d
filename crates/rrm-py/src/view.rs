//! The live view (rrm-view) inside the extension, so `rrm view` runs the same Rust viewer.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// Runs the viewer with command-line `args` until its window closes (GIL released). winit
/// allows one event loop per process: `rrm.view()` calls this in a child process.
#[pyfunction]
pub fn view_main(py: Python<'_>, args: Vec<String>) -> PyResult<()> {
    py.detach(|| rrm_view::run(&args))
        .map_err(PyRuntimeError::new_err)
}
