//! The live sources (UDP, replay, pushed from Python) over the core's feed: the newest
//! sample, the feed's counts and staleness, and closing.

use super::filter::PyFilterConfig;
use super::mapping::PyMapping;
use super::{display, DEFAULT_SCREEN_SIZE_M, DEFAULT_VIEWING_DISTANCE_M};
use crate::convert;
use crate::errors::to_py;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rrm_core::gaze::{
    clock_ns,
    recorded::{self, RecordFormat},
    socket_addr, Config, Feed, FilterConfig, Format, Mapping, PushSource, ReplaySource, Sample,
    Source, UdpSource,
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
        let stale = self.feed.is_stale_at(clock_ns());
        let counters = self.with(|s| s.as_ref().map(|s| s.counters()).unwrap_or_default());
        convert::feed_stats(py, &s, stale, counters)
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

/// Replays a recorded gaze file in real time x `speed` (see rrm.gaze.ReplaySource).
#[pyclass(name = "ReplaySource", module = "rrm._core", extends = PySource)]
pub struct PyReplaySource {
    #[pyo3(get)]
    samples: usize,
    /// The file's format, as named or detected ("csv", "eyelink", "pupil", "pupil-surface",
    /// "tobii").
    #[pyo3(get)]
    format: &'static str,
}

#[pymethods]
impl PyReplaySource {
    #[new]
    #[pyo3(signature = (path, speed = 1.0, *, r#loop = false, format = None,
                        min_confidence = recorded::MIN_CONFIDENCE, mapping = None, filter = None,
                        stale_ms = 100.0, screen_size_m = DEFAULT_SCREEN_SIZE_M,
                        viewing_distance_m = DEFAULT_VIEWING_DISTANCE_M))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        path: std::path::PathBuf,
        speed: f64,
        r#loop: bool,
        format: Option<&str>,
        min_confidence: f64,
        mapping: Option<PyMapping>,
        filter: Option<PyFilterConfig>,
        stale_ms: f64,
        screen_size_m: (f64, f64),
        viewing_distance_m: f64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let cfg = config(mapping, filter, stale_ms, screen_size_m, viewing_distance_m);
        let format = format.map(RecordFormat::parse).transpose().map_err(to_py)?;
        let rec = py
            .detach(|| recorded::load(&path, format, min_confidence))
            .map_err(to_py)?;
        let n = rec.trace.len();
        let src = ReplaySource::start(rec.trace, speed, r#loop, cfg).map_err(to_py)?;
        Ok(
            PyClassInitializer::from(PySource::new(Box::new(src))).add_subclass(PyReplaySource {
                samples: n,
                format: rec.format.name(),
            }),
        )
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
