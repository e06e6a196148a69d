use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    _core,
    DeviceError,
    PyRuntimeError,
    "No usable GPU adapter, or a GPU operation failed."
);

pub fn to_py(e: rrm_core::Error) -> PyErr {
    match e {
        rrm_core::Error::InvalidArgument(m) => PyValueError::new_err(m),
        rrm_core::Error::Unsupported(m) => PyTypeError::new_err(m),
        rrm_core::Error::Device(m) => DeviceError::new_err(m),
    }
}

/// Reads `n` finite numbers from any sequence or 1-D array; names `what` in the error.
pub fn floats(what: &str, obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f32>> {
    let v: Vec<f64> = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what} must be a sequence of {n} numbers, got {}",
            obj.repr()
                .map(|r| r.to_string())
                .unwrap_or_else(|_| "?".into())
        ))
    })?;
    if v.len() != n {
        return Err(PyValueError::new_err(format!(
            "{what} must have {n} components, got {}",
            v.len()
        )));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what} must be finite, got {v:?}"
        )));
    }
    Ok(v.into_iter().map(|x| x as f32).collect())
}

pub fn vec3(what: &str, obj: &Bound<'_, PyAny>) -> PyResult<glam::Vec3> {
    Ok(glam::Vec3::from_slice(&floats(what, obj, 3)?))
}
