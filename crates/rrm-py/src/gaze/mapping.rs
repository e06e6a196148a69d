//! Tracker coordinates to render pixels.

use super::finite_pair;
use crate::errors::to_py;
use pyo3::prelude::*;
use rrm_core::gaze::Mapping;

/// Tracker coordinates to render pixels: the tracker's screen size in its units, where the
/// render window sits on it (offset, size, in tracker units) and the render's resolution.
#[pyclass(name = "Mapping", module = "rrm._core", frozen, from_py_object)]
#[derive(Clone)]
pub struct PyMapping {
    pub inner: Mapping,
}

#[pymethods]
impl PyMapping {
    #[new]
    #[pyo3(signature = (tracker_size = (1920.0, 1080.0), window_offset = (0.0, 0.0), window_size = None, render_size = None))]
    fn new(
        tracker_size: (f64, f64),
        window_offset: (f64, f64),
        window_size: Option<(f64, f64)>,
        render_size: Option<(f64, f64)>,
    ) -> PyResult<Self> {
        let window_size = window_size.unwrap_or(tracker_size);
        let inner = Mapping {
            tracker_size,
            window_offset,
            window_size,
            render_size: render_size.unwrap_or(window_size),
        };
        inner.validate().map_err(to_py)?;
        Ok(PyMapping { inner })
    }
    #[getter]
    fn tracker_size(&self) -> (f64, f64) {
        self.inner.tracker_size
    }
    #[getter]
    fn window_offset(&self) -> (f64, f64) {
        self.inner.window_offset
    }
    #[getter]
    fn window_size(&self) -> (f64, f64) {
        self.inner.window_size
    }
    #[getter]
    fn render_size(&self) -> (f64, f64) {
        self.inner.render_size
    }
    /// Tracker coordinates (fractions of the screen if `normalised`) to render pixels.
    #[pyo3(signature = (x, y, normalised = false))]
    fn to_render(&self, x: f64, y: f64, normalised: bool) -> PyResult<(f64, f64)> {
        let (x, y) = finite_pair("x, y", (x, y))?;
        let (tx, ty) = self.inner.to_tracker(x, y, normalised);
        Ok(self.inner.to_render(tx, ty))
    }
    fn __repr__(&self) -> String {
        let m = &self.inner;
        format!(
            "Mapping(tracker_size={:?}, window_offset={:?}, window_size={:?}, render_size={:?})",
            m.tracker_size, m.window_offset, m.window_size, m.render_size
        )
    }
}
