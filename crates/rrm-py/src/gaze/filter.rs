//! The filter stage between a source and the renderer: One Euro smoothing and saccade
//! detection.

use super::{finite_pair, Arr};
use crate::convert;
use crate::errors::to_py;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rrm_core::gaze::{FilterConfig, OneEuro};

/// The filter stage: One Euro (min_cutoff Hz, beta per deg/s, d_cutoff Hz) and velocity-
/// threshold saccade detection (deg/s), both in degrees of visual angle.
#[pyclass(name = "FilterConfig", module = "rrm._core", frozen, from_py_object)]
#[derive(Clone)]
pub struct PyFilterConfig {
    pub inner: FilterConfig,
}

#[pymethods]
impl PyFilterConfig {
    #[new]
    #[pyo3(signature = (*, enabled = true, min_cutoff = 1.0, beta = 0.3, d_cutoff = 1.0,
                        saccade_deg_s = 100.0, velocity_cutoff_hz = 40.0,
                        saccade_passthrough = true, reset_gap_ms = 100.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        enabled: bool,
        min_cutoff: f64,
        beta: f64,
        d_cutoff: f64,
        saccade_deg_s: f64,
        velocity_cutoff_hz: f64,
        saccade_passthrough: bool,
        reset_gap_ms: f64,
    ) -> PyResult<Self> {
        let inner = FilterConfig {
            enabled,
            min_cutoff,
            beta,
            d_cutoff,
            saccade_deg_s,
            velocity_cutoff_hz,
            saccade_passthrough,
            reset_gap_ms,
        };
        inner.validate().map_err(to_py)?;
        Ok(PyFilterConfig { inner })
    }
    fn as_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::filter(py, &self.inner)
    }
    fn __repr__(&self) -> String {
        format!("FilterConfig({:?})", self.inner)
    }
}

/// The One Euro filter on one coordinate (Casiez, Roussel and Vogel 2012).
#[pyclass(name = "OneEuroFilter", module = "rrm._core")]
pub struct PyOneEuro {
    inner: OneEuro,
}

#[pymethods]
impl PyOneEuro {
    #[new]
    #[pyo3(signature = (min_cutoff = 1.0, beta = 0.3, d_cutoff = 1.0))]
    fn new(min_cutoff: f64, beta: f64, d_cutoff: f64) -> PyResult<Self> {
        let c = FilterConfig {
            min_cutoff,
            beta,
            d_cutoff,
            ..Default::default()
        };
        c.validate().map_err(to_py)?;
        Ok(PyOneEuro {
            inner: OneEuro::new(min_cutoff, beta, d_cutoff),
        })
    }
    /// Filters one value `x` at time `t_s` seconds.
    fn __call__(&mut self, t_s: f64, x: f64) -> PyResult<f64> {
        finite_pair("t_s, x", (t_s, x))?;
        Ok(self.inner.filter(t_s, x))
    }
    /// Filters a whole series (times in seconds), continuing from the current state.
    fn filter<'py>(
        &mut self,
        py: Python<'py>,
        t_s: PyReadonlyArray1<'py, f64>,
        x: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Arr<'py>> {
        let (t, x) = (t_s.as_slice()?, x.as_slice()?);
        if t.len() != x.len() {
            return Err(PyValueError::new_err("t_s and x must have the same length"));
        }
        if !t.iter().chain(x).all(|v| v.is_finite()) {
            return Err(PyValueError::new_err("t_s and x must be finite"));
        }
        let out: Vec<f64> = t
            .iter()
            .zip(x)
            .map(|(&t, &x)| self.inner.filter(t, x))
            .collect();
        Ok(PyArray1::from_vec(py, out))
    }
    fn reset(&mut self) {
        self.inner.clear();
    }
}
