//! Gaze: traces (synthetic, CSV), mapping by visual angle. Re-exported by `rrm.gaze`.

use crate::errors::to_py;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rrm_core::gaze::{synthetic, Screen, Trace};
use rrm_core::schedule::Display;

type Arr<'py> = Bound<'py, PyArray1<f64>>;

/// The default display of every source (`Display::DEFAULT`), exported to Python.
pub const DEFAULT_SCREEN_SIZE_M: (f64, f64) = (
    Display::DEFAULT.width_m as f64,
    Display::DEFAULT.height_m as f64,
);
pub const DEFAULT_VIEWING_DISTANCE_M: f64 = Display::DEFAULT.distance_m as f64;

fn display(size_m: (f64, f64), distance_m: f64) -> Display {
    Display {
        width_m: size_m.0 as f32,
        height_m: size_m.1 as f32,
        distance_m: distance_m as f32,
    }
}

fn screen(size_px: (f64, f64), size_m: (f64, f64), distance_m: f64) -> PyResult<Screen> {
    Screen::new(size_px, display(size_m, distance_m)).map_err(to_py)
}

fn trace_dict<'py>(py: Python<'py>, t: Trace) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t_us", PyArray1::from_vec(py, t.t_us))?;
    d.set_item("x", PyArray1::from_vec(py, t.x))?;
    d.set_item("y", PyArray1::from_vec(py, t.y))?;
    d.set_item("valid", PyArray1::from_vec(py, t.valid))?;
    Ok(d)
}

/// A synthetic fixation/saccade trace in render pixels (see rrm.gaze.synthetic_trace).
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn gaze_synthetic_trace<'py>(
    py: Python<'py>,
    duration_s: f64,
    rate_hz: f64,
    size_px: (f64, f64),
    screen_size_m: (f64, f64),
    viewing_distance_m: f64,
    seed: u64,
    blinks_per_min: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let s = screen(size_px, screen_size_m, viewing_distance_m)?;
    let params = synthetic::Params {
        blinks_per_min,
        ..Default::default()
    };
    let (t, sac) = py
        .detach(|| synthetic::generate(&s, duration_s, rate_hz, &params, seed))
        .map_err(to_py)?;
    let d = trace_dict(py, t)?;
    d.set_item("saccade", PyArray1::from_vec(py, sac))?;
    Ok(d)
}

/// A CSV trace in the file's own units.
#[pyfunction]
pub fn gaze_load_trace<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
) -> PyResult<Bound<'py, PyDict>> {
    let t = py.detach(|| Trace::load_csv(&path)).map_err(to_py)?;
    trace_dict(py, t)
}

/// Maps pixel arrays from one screen to another along the same lines of sight.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
pub fn gaze_remap<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    src_size_px: (f64, f64),
    src_screen_m: (f64, f64),
    src_distance_m: f64,
    dst_size_px: (f64, f64),
    dst_screen_m: (f64, f64),
    dst_distance_m: f64,
) -> PyResult<(Arr<'py>, Arr<'py>)> {
    let src = screen(src_size_px, src_screen_m, src_distance_m)?;
    let dst = screen(dst_size_px, dst_screen_m, dst_distance_m)?;
    let (x, y) = (x.as_slice()?, y.as_slice()?);
    if x.len() != y.len() {
        return Err(PyValueError::new_err(format!(
            "x and y must have the same length, got {} and {}",
            x.len(),
            y.len()
        )));
    }
    let (u, v): (Vec<f64>, Vec<f64>) = x
        .iter()
        .zip(y)
        .map(|(&a, &b)| src.remap_to(&dst, a, b))
        .unzip();
    Ok((PyArray1::from_vec(py, u), PyArray1::from_vec(py, v)))
}

// ---- Live sources -------------------------------------------------------------------------

use pyo3::exceptions::PyTypeError;
use pyo3::types::PyBytes;
use rrm_core::gaze::hid::parse_descriptor;
use rrm_core::gaze::{
    clock_ns, native, socket_addr, Config, Feed, FilterConfig, Format, Mapping, OneEuro,
    PushSource, ReplaySource, Sample, Source, UdpSource,
};
use std::sync::{Arc, Mutex};

/// The newest gaze sample of a source (render pixels; see rrm.gaze).
#[pyclass(name = "Sample", module = "rrm._core", frozen, get_all)]
pub struct PySample {
    x: f64,
    y: f64,
    raw_x: f64,
    raw_y: f64,
    t_us: u64,
    valid: bool,
    stale: bool,
    saccade: bool,
    seq: Option<u32>,
    arrival_ns: u64,
    available_ns: u64,
}

#[pymethods]
impl PySample {
    fn __repr__(&self) -> String {
        let b = |v: bool| if v { "True" } else { "False" };
        let seq = self.seq.map_or("None".to_string(), |s| s.to_string());
        format!(
            "Sample(x={:.2}, y={:.2}, t_us={}, valid={}, stale={}, saccade={}, seq={seq})",
            self.x,
            self.y,
            self.t_us,
            b(self.valid),
            b(self.stale),
            b(self.saccade)
        )
    }
}

impl From<Sample> for PySample {
    fn from(s: Sample) -> Self {
        PySample {
            x: s.x,
            y: s.y,
            raw_x: s.raw_x,
            raw_y: s.raw_y,
            t_us: s.t_us,
            valid: s.valid,
            stale: s.stale,
            saccade: s.saccade,
            seq: s.seq,
            arrival_ns: s.arrival_ns,
            available_ns: s.available_ns,
        }
    }
}

fn finite_pair(what: &str, v: (f64, f64)) -> PyResult<(f64, f64)> {
    if v.0.is_finite() && v.1.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!(
            "{what} must be finite, got {v:?}"
        )))
    }
}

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
        let f = &self.inner;
        let d = PyDict::new(py);
        d.set_item("enabled", f.enabled)?;
        d.set_item("min_cutoff", f.min_cutoff)?;
        d.set_item("beta", f.beta)?;
        d.set_item("d_cutoff", f.d_cutoff)?;
        d.set_item("saccade_deg_s", f.saccade_deg_s)?;
        d.set_item("velocity_cutoff_hz", f.velocity_cutoff_hz)?;
        d.set_item("saccade_passthrough", f.saccade_passthrough)?;
        d.set_item("reset_gap_ms", f.reset_gap_ms)?;
        Ok(d)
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

fn config(
    mapping: Option<PyMapping>,
    filter: Option<PyFilterConfig>,
    stale_ms: f64,
    screen_size_m: (f64, f64),
    viewing_distance_m: f64,
) -> Config {
    // Checked where the source's feed is made (Feed::new).
    Config {
        mapping: mapping.map_or_else(Mapping::default, |m| m.inner),
        display: display(screen_size_m, viewing_distance_m),
        filter: filter.map_or_else(FilterConfig::default, |f| f.inner),
        stale_ms,
    }
}

/// Base of every gaze source: `latest()` (never blocks), `stats()`, `stale`, `close()`.
#[pyclass(name = "Source", module = "rrm._core", subclass)]
pub struct PySource {
    pub feed: Arc<Feed>,
    /// None once closed: dropping the source frees what it held (a UDP port).
    source: Mutex<Option<Box<dyn Source>>>,
}

impl PySource {
    fn new(source: Box<dyn Source>) -> Self {
        PySource {
            feed: source.feed().clone(),
            source: Mutex::new(Some(source)),
        }
    }
    fn with<R>(&self, f: impl FnOnce(&mut Option<Box<dyn Source>>) -> R) -> R {
        f(&mut self.source.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

#[pymethods]
impl PySource {
    /// The newest filtered sample, or None before the first. Never blocks.
    fn latest(&self) -> Option<PySample> {
        self.feed.latest().map(PySample::from)
    }

    /// No valid sample within the staleness timeout.
    #[getter]
    fn stale(&self) -> bool {
        self.feed.is_stale_at(clock_ns())
    }

    /// Counts: received, accepted, ignored, invalid, lost, saccades, dropped (by reason),
    /// last_seq, last_drop, stale, and the source's own (socket_errors for UDP).
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.feed.stats();
        let d = PyDict::new(py);
        d.set_item("received", s.received)?;
        d.set_item("accepted", s.accepted)?;
        d.set_item("ignored", s.ignored)?;
        d.set_item("invalid", s.invalid)?;
        d.set_item("lost", s.lost)?;
        d.set_item("saccades", s.saccades)?;
        let dr = PyDict::new(py);
        for (k, v) in &s.dropped {
            dr.set_item(k, v)?;
        }
        d.set_item("dropped", dr)?;
        d.set_item("dropped_total", s.dropped_total())?;
        d.set_item("last_seq", s.last_seq)?;
        d.set_item("last_drop", s.last_drop)?;
        d.set_item("stale", self.feed.is_stale_at(clock_ns()))?;
        for (k, v) in self.with(|s| s.as_ref().map(|s| s.counters()).unwrap_or_default()) {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    /// Whether the receiver is still running.
    #[getter]
    fn running(&self) -> bool {
        self.with(|s| s.as_ref().is_some_and(|s| s.running()))
    }

    #[getter]
    fn mapping(&self) -> PyMapping {
        PyMapping {
            inner: self.feed.config().mapping,
        }
    }

    #[getter]
    fn filter(&self) -> PyFilterConfig {
        PyFilterConfig {
            inner: self.feed.config().filter.clone(),
        }
    }

    /// Stops the receiver thread (for SMI with a tracker address, after sending ET_EST).
    /// Idempotent; `latest()` keeps returning the last sample.
    fn close(&self, py: Python<'_>) {
        let source = self.with(Option::take);
        py.detach(move || {
            if let Some(mut s) = source {
                s.close();
            }
        });
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    #[pyo3(signature = (*_args))]
    fn __exit__(slf: &Bound<'_, Self>, _args: &Bound<'_, pyo3::types::PyTuple>) -> PyResult<()> {
        // Through Python, so a subclass's close() (rrm.gaze.HidSource) runs too.
        slf.call_method0("close").map(drop)
    }
}

fn port(what: &str, p: i64) -> PyResult<u16> {
    u16::try_from(p)
        .map_err(|_| PyValueError::new_err(format!("{what} must be in 0..=65535, got {p}")))
}

/// A UDP gaze receiver on a background thread (see rrm.gaze.UdpSource).
#[pyclass(name = "UdpSource", module = "rrm._core", extends = PySource)]
pub struct PyUdpSource {
    #[pyo3(get)]
    port: u16,
    #[pyo3(get)]
    host: String,
    #[pyo3(get)]
    format: String,
}

#[pymethods]
impl PyUdpSource {
    #[new]
    #[pyo3(signature = (port = 0, format = "native", host = "127.0.0.1", *, tracker = None,
                        mapping = None, filter = None, stale_ms = 100.0,
                        screen_size_m = DEFAULT_SCREEN_SIZE_M, viewing_distance_m = DEFAULT_VIEWING_DISTANCE_M))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        port: i64,
        format: &str,
        host: &str,
        tracker: Option<(String, i64)>,
        mapping: Option<PyMapping>,
        filter: Option<PyFilterConfig>,
        stale_ms: f64,
        screen_size_m: (f64, f64),
        viewing_distance_m: f64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let fmt = Format::parse(format).map_err(to_py)?;
        let bind = socket_addr(host, self::port("port", port)?).map_err(to_py)?;
        let tracker = tracker
            .map(|(h, p)| socket_addr(&h, self::port("tracker port", p)?).map_err(to_py))
            .transpose()?;
        let cfg = config(mapping, filter, stale_ms, screen_size_m, viewing_distance_m);
        let src = py
            .detach(|| UdpSource::start(bind, fmt, tracker, cfg))
            .map_err(to_py)?;
        let local = src.local_addr();
        Ok(
            PyClassInitializer::from(PySource::new(Box::new(src))).add_subclass(PyUdpSource {
                port: local.port(),
                host: local.ip().to_string(),
                format: fmt.name().into(),
            }),
        )
    }

    fn __repr__(slf: PyRef<'_, Self>) -> String {
        format!(
            "UdpSource(port={}, format='{}', host='{}')",
            slf.port, slf.format, slf.host
        )
    }
}

/// Replays a CSV trace in real time x `speed` (see rrm.gaze.ReplaySource).
#[pyclass(name = "ReplaySource", module = "rrm._core", extends = PySource)]
pub struct PyReplaySource {
    #[pyo3(get)]
    samples: usize,
}

#[pymethods]
impl PyReplaySource {
    #[new]
    #[pyo3(signature = (csv_path, speed = 1.0, *, r#loop = false, mapping = None, filter = None,
                        stale_ms = 100.0, screen_size_m = DEFAULT_SCREEN_SIZE_M,
                        viewing_distance_m = DEFAULT_VIEWING_DISTANCE_M))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        csv_path: std::path::PathBuf,
        speed: f64,
        r#loop: bool,
        mapping: Option<PyMapping>,
        filter: Option<PyFilterConfig>,
        stale_ms: f64,
        screen_size_m: (f64, f64),
        viewing_distance_m: f64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let cfg = config(mapping, filter, stale_ms, screen_size_m, viewing_distance_m);
        let trace = py.detach(|| Trace::load_csv(&csv_path)).map_err(to_py)?;
        let n = trace.len();
        let src = ReplaySource::start(trace, speed, r#loop, cfg).map_err(to_py)?;
        Ok(PyClassInitializer::from(PySource::new(Box::new(src)))
            .add_subclass(PyReplaySource { samples: n }))
    }

    /// The whole trace has been played (never, when looping).
    #[getter]
    fn done(slf: PyRef<'_, Self>) -> bool {
        slf.as_super()
            .with(|s| s.as_ref().is_some_and(|s| s.finished()))
    }
}

/// A source fed from Python: samples with `push()`, or HID reports with `push_report()` when
/// made with a HID report descriptor (rrm.gaze.HidSource is one).
#[pyclass(name = "PushSource", module = "rrm._core", extends = PySource, subclass)]
pub struct PyPushSource {
    push: Arc<PushSource>,
}

#[pymethods]
impl PyPushSource {
    #[new]
    #[pyo3(signature = (*, descriptor = None, mapping = None, filter = None, stale_ms = 100.0,
                        screen_size_m = DEFAULT_SCREEN_SIZE_M,
                        viewing_distance_m = DEFAULT_VIEWING_DISTANCE_M, check_clock = true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        descriptor: Option<&[u8]>,
        mapping: Option<PyMapping>,
        filter: Option<PyFilterConfig>,
        stale_ms: f64,
        screen_size_m: (f64, f64),
        viewing_distance_m: f64,
        check_clock: bool,
    ) -> PyResult<PyClassInitializer<Self>> {
        let cfg = config(mapping, filter, stale_ms, screen_size_m, viewing_distance_m);
        let push = Arc::new(PushSource::new(cfg, descriptor, check_clock).map_err(to_py)?);
        Ok(
            PyClassInitializer::from(PySource::new(Box::new(push.clone())))
                .add_subclass(PyPushSource { push }),
        )
    }

    /// One sample in tracker units; returns whether it was accepted (drops are counted).
    #[pyo3(signature = (x, y, t_us, valid = true, *, seq = None, normalised = false))]
    fn push(
        &self,
        x: f64,
        y: f64,
        t_us: u64,
        valid: bool,
        seq: Option<u32>,
        normalised: bool,
    ) -> bool {
        self.push.push(t_us, x, y, valid, seq, normalised)
    }

    /// One HID input report (report-id byte first when the device uses ids).
    fn push_report(&self, report: &[u8]) -> PyResult<bool> {
        self.push.push_report(report).map_err(to_py)
    }
}

/// The feed behind a gaze source object.
pub fn feed_of(obj: &Bound<'_, PyAny>) -> PyResult<Arc<Feed>> {
    if let Ok(s) = obj.cast::<PySource>() {
        return Ok(s.borrow().feed.clone());
    }
    Err(PyTypeError::new_err(format!(
        "attach_gaze needs an rrm.gaze source (UdpSource, ReplaySource, HidSource, PushSource), got {}",
        obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into())
    )))
}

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
    let out = PyDict::new(py);
    out.set_item("report_id", t.report_id)?;
    out.set_item("timestamp", t.timestamp)?;
    out.set_item("timestamp_us", t.timestamp_us)?;
    out.set_item("gaze_x", t.gaze_x)?;
    out.set_item("gaze_y", t.gaze_y)?;
    out.set_item("valid", t.valid)?;
    Ok(out)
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
        PyBytes::new(py, rrm_core::gaze::hid::EXAMPLE_DESCRIPTOR),
        PyBytes::new(
            py,
            &rrm_core::gaze::hid::example_report(timestamp_us, gaze_x, gaze_y),
        ),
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
