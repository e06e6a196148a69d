//! The live view (rrm-view) inside the extension, so `rrm view` runs the same Rust viewer.

use crate::errors::DeviceError;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use rrm_view::Failure;

/// Runs the viewer with command-line `args` until its window closes (GIL released). winit
/// allows one event loop per process: `rrm.view()` calls this in a child process. A bad
/// configuration is ValueError, no display or Vulkan driver (or a lost device) DeviceError,
/// any other failure RuntimeError: `rrm view` exits 2, 3 and 1 for them, as rrm-view does.
#[pyfunction]
pub fn view_main(py: Python<'_>, args: Vec<String>) -> PyResult<()> {
    py.detach(|| rrm_view::run(&args)).map_err(|f| match f {
        Failure::Config(m) => PyValueError::new_err(m),
        Failure::Display(m) => DeviceError::new_err(m),
        Failure::Run(m) => PyRuntimeError::new_err(m),
    })
}
