use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rrm_core::scene::{self, Scene};

/// A scene description; build one with `rrm.scenes`.
#[pyclass(name = "Scene", module = "rrm._core", frozen, from_py_object)]
#[derive(Clone)]
pub struct PyScene {
    pub inner: Scene,
}

#[pymethods]
impl PyScene {
    /// The classic Whitted scene; `depth` secondary levels (0: primary rays and shadows only).
    #[staticmethod]
    #[pyo3(signature = (depth = 3))]
    fn whitted(depth: i64) -> PyResult<Self> {
        let max = i64::from(scene::MAX_DEPTH);
        if !(0..=max).contains(&depth) {
            return Err(PyValueError::new_err(format!(
                "depth must be in 0..={max}, got {depth}"
            )));
        }
        Ok(PyScene {
            inner: scene::whitted(depth as u32),
        })
    }

    #[getter]
    fn depth(&self) -> u32 {
        self.inner.max_depth
    }

    /// Names of the objects `Renderer.set_object` can move.
    #[getter]
    fn objects(&self) -> Vec<String> {
        self.inner.object_names()
    }

    /// The pipeline features this scene compiles in.
    #[getter]
    fn features(&self) -> Vec<(&'static str, f64)> {
        rrm_core::gpu::pipelines::constants(&self.inner.features())
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene(spheres={}, planes={}, depth={})",
            self.inner.spheres.len(),
            self.inner.planes.len(),
            self.inner.max_depth
        )
    }
}
