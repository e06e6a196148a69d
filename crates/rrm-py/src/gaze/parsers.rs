//! The wire formats: HID Tracking Data reports, the native datagram, and the clock samples
//! are stamped with.

use crate::convert;
use crate::errors::to_py;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use rrm_core::gaze::hid::{self, parse_descriptor};
use rrm_core::gaze::{clock_ns, native};

/// Parses a HID Tracking Data input report by its report descriptor.
#[pyfunction]
pub fn gaze_parse_hid_report<'py>(
    py: Python<'py>,
    descriptor: &[u8],
    report: &[u8],
) -> PyResult<Bound<'py, PyDict>> {
    let t = parse_descriptor(descriptor)
        .and_then(|d| d.tracking_data(report))
        .map_err(to_py)?;
    convert::hid_report(py, &t)
}

/// The example eye-tracker report descriptor and a report for it (for tests and docs).
#[pyfunction]
pub fn gaze_hid_example<'py>(
    py: Python<'py>,
    timestamp_us: u64,
    gaze_x: i32,
    gaze_y: i32,
) -> (Bound<'py, PyBytes>, Bound<'py, PyBytes>) {
    (
        PyBytes::new(py, hid::EXAMPLE_DESCRIPTOR),
        PyBytes::new(py, &hid::example_report(timestamp_us, gaze_x, gaze_y)),
    )
}

/// A native datagram (see the layout in rrm.gaze).
#[pyfunction]
#[pyo3(signature = (seq, t_us, x, y, valid = true, normalised = false))]
pub fn gaze_native_datagram<'py>(
    py: Python<'py>,
    seq: u32,
    t_us: u64,
    x: f32,
    y: f32,
    valid: bool,
    normalised: bool,
) -> Bound<'py, PyBytes> {
    PyBytes::new(py, &native::encode(seq, t_us, x, y, valid, normalised))
}

/// The monotonic clock (ns) that stamps samples' arrival_ns and available_ns.
#[pyfunction]
pub fn gaze_clock_ns() -> u64 {
    clock_ns()
}
