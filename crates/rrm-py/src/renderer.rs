use crate::convert;
use crate::errors::{floats, to_py, vec3};
use crate::scene::PyScene;
use numpy::{PyArray2, PyArray3};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rrm_core::render::DebugOptions;
use rrm_core::scene::registry::DEFAULT_SIZE;
use rrm_core::scene::{Camera, ObjectUpdate};
use rrm_core::schedule::{Display, Mode, Preset, Rates, Upsample};
use rrm_core::{RefreshOrder, Renderer};
use std::sync::{Mutex, PoisonError};

/// Every Vulkan adapter: a list of dicts with name, backend, device_type, driver.
#[pyfunction]
pub fn adapters(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    py.detach(rrm_core::gpu::adapters)
        .into_iter()
        .map(|a| convert::adapter(py, a))
        .collect()
}

fn dim(what: &str, v: i64) -> PyResult<u32> {
    if v <= 0 || v > 16384 {
        return Err(PyValueError::new_err(format!(
            "{what} must be in 1..=16384, got {v}"
        )));
    }
    Ok(v as u32)
}

fn pair(what: &str, obj: &Bound<'_, PyAny>) -> PyResult<(u32, u32)> {
    let v: (i64, i64) = obj
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{what} must be a pair of integers (x, y)")))?;
    if v.0 <= 0 || v.1 <= 0 || v.0 > 4096 || v.1 > 4096 {
        return Err(PyValueError::new_err(format!(
            "{what} must be positive integers (x, y >= 1); got {v:?}"
        )));
    }
    Ok((v.0 as u32, v.1 as u32))
}

/// `debug=` of the constructor: keys of `DebugOptions`, integers.
fn debug_options(d: &Bound<'_, PyDict>) -> PyResult<DebugOptions> {
    let mut o = DebugOptions::default();
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        // Zero passes through: the core rejects it with the other bad values.
        let n: u64 = v.extract().map_err(|_| {
            PyTypeError::new_err(format!("debug['{key}'] must be a non-negative integer"))
        })?;
        match key.as_str() {
            "queue_capacity" => {
                o.queue_capacity = Some(u32::try_from(n).map_err(|_| {
                    PyValueError::new_err(format!("debug['queue_capacity'] is too large: {n}"))
                })?)
            }
            "max_binding_bytes" => o.max_binding_bytes = Some(n),
            "unchecked_shaders" => o.unchecked_shaders = n != 0,
            "two_pass_scatter" => o.two_pass_scatter = n != 0,
            "scatter_reprojection" => o.scatter_reprojection = n != 0,
            "reproject_copy" => o.reproject_copy = n != 0,
            _ => {
                return Err(PyValueError::new_err(format!(
                    "unknown debug option '{key}'; use queue_capacity, max_binding_bytes, \
                     unchecked_shaders, two_pass_scatter, scatter_reprojection or \
                     reproject_copy"
                )))
            }
        }
    }
    Ok(o)
}

// The constructor's literal default size (a literal, so help() shows it) is the registry's.
const _: () = assert!(DEFAULT_SIZE.0 == 1920 && DEFAULT_SIZE.1 == 1080);

/// The renderer: a scene, an image size and an adapter. Frames are stepped with `step()`.
/// Calls from several Python threads take turns on one lock, taken with the GIL released.
#[pyclass(name = "Renderer", module = "rrm._core", frozen)]
pub struct PyRenderer {
    inner: Mutex<Renderer>,
    /// The LSL frame outlet of `publish_lsl` (an rrm.lsl.FrameOutlet), pushed after each step.
    frames_out: Mutex<Option<Py<PyAny>>>,
}

impl PyRenderer {
    /// Runs `f` on the renderer with the GIL released, so other Python threads run meanwhile
    /// (and one waiting for the lock never holds the GIL that the holder needs to return).
    pub fn with<T: Send>(&self, py: Python<'_>, f: impl FnOnce(&mut Renderer) -> T + Send) -> T {
        py.detach(|| f(&mut self.inner.lock().unwrap_or_else(PoisonError::into_inner)))
    }
}

#[pymethods]
impl PyRenderer {
    /// `debug` is for tests of the failure paths: `{"queue_capacity": rays}` forces queue
    /// overflows, `{"max_binding_bytes": bytes}` splits a small mesh over several bindings;
    /// and for a measurement: `{"unchecked_shaders": 1}` builds the passes without naga's
    /// runtime checks (benchmarks/bounds_checks.py), `{"two_pass_scatter": 1}` reprojects
    /// through the two-pass scatter of devices without 64-bit atomics, `{"scatter_reprojection":
    /// 1}` through the reference scatter and gather instead of the backward warp, and
    /// `{"reproject_copy": 1}` moves the stale pixels' state in place, the floor of any
    /// reprojection's cost (frames as plain RRM's).
    #[new]
    #[pyo3(signature = (scene, width = 1920, height = 1080, device = "auto", debug = None))]
    fn new(
        py: Python<'_>,
        scene: PyScene,
        width: i64,
        height: i64,
        device: &str,
        debug: Option<Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let (w, h) = (dim("width", width)?, dim("height", height)?);
        let debug = debug
            .map(|d| debug_options(&d))
            .transpose()?
            .unwrap_or_default();
        let device = device.to_string();
        let inner = py
            .detach(move || Renderer::with_debug(scene.inner, w, h, &device, debug))
            .map_err(to_py)?;
        Ok(PyRenderer {
            inner: Mutex::new(inner),
            frames_out: Mutex::new(None),
        })
    }

    /// Changes any subset of the schedule between frames; nothing on the GPU is rebuilt.
    /// `preset` ("rrm", "reproject", "adaptive", "full", "degraded") puts the current
    /// configuration in that mode first; the other keywords then change what they name.
    // One argument per Python keyword: the signature is the Python API.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (*, group = None, order = None, fovea_deg = None, block = None,
                        screen_size_m = None, viewing_distance_m = None, mode = None,
                        upsample = None, reproject = None, adaptive = None, rates = None,
                        saccade_refresh = None, saccade_cap = None, saccade_repay = None,
                        preset = None))]
    fn configure(
        &self,
        py: Python<'_>,
        group: Option<Bound<'_, PyAny>>,
        order: Option<Bound<'_, PyAny>>,
        fovea_deg: Option<f64>,
        block: Option<Bound<'_, PyAny>>,
        screen_size_m: Option<Bound<'_, PyAny>>,
        viewing_distance_m: Option<f64>,
        mode: Option<&str>,
        upsample: Option<&str>,
        reproject: Option<bool>,
        adaptive: Option<bool>,
        rates: Option<&str>,
        saccade_refresh: Option<bool>,
        saccade_cap: Option<f64>,
        saccade_repay: Option<f64>,
        preset: Option<&str>,
    ) -> PyResult<()> {
        let mut c = self.with(py, |r| r.schedule().config.clone());
        if let Some(p) = preset {
            c = Preset::parse(p).map_err(to_py)?.apply(c);
        }
        if let Some(g) = group {
            c.group = pair("group", &g)?;
        }
        if let Some(b) = block {
            c.block = pair("block", &b)?;
        }
        if let Some(o) = order {
            c.order = if let Ok(s) = o.extract::<String>() {
                RefreshOrder::parse(&s).map_err(to_py)?
            } else if let Ok(p) = o.extract::<Vec<u32>>() {
                RefreshOrder::Custom(p)
            } else {
                return Err(PyTypeError::new_err(
                    "order must be 'horizontal', 'serpentine', 'scattered' or a permutation of range(N)",
                ));
            };
        }
        if let Some(f) = fovea_deg {
            c.fovea_deg = f as f32;
        }
        if let Some(s) = screen_size_m {
            let v = floats("screen_size_m", &s, 2)?;
            c.display = Display {
                width_m: v[0],
                height_m: v[1],
                ..c.display
            };
        }
        if let Some(d) = viewing_distance_m {
            c.display.distance_m = d as f32;
        }
        if let Some(m) = mode {
            c.mode = Mode::parse(m).map_err(to_py)?;
        }
        if let Some(u) = upsample {
            c.upsample = Upsample::parse(u).map_err(to_py)?;
        }
        if let Some(r) = reproject {
            c.reproject = r;
        }
        if let Some(a) = adaptive {
            c.adaptive = a;
        }
        if let Some(r) = rates {
            c.rates = Rates::parse(r).map_err(to_py)?;
        }
        if let Some(b) = saccade_refresh {
            c.saccade_refresh = b;
        }
        if let Some(cap) = saccade_cap {
            c.saccade_cap = cap as f32;
        }
        if let Some(r) = saccade_repay {
            c.saccade_repay = r as f32;
        }
        self.with(py, move |r| r.configure(c)).map_err(to_py)
    }

    /// The current schedule as a dict.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.with(py, |r| r.schedule().clone());
        convert::schedule(py, &s)
    }

    /// Gaze in image pixels, top-left origin; off-screen positions are allowed. `saccade`
    /// says the eye is in a saccade (for `saccade_refresh`; an attached source says it itself).
    #[pyo3(signature = (x, y, *, saccade = false))]
    fn set_gaze(&self, py: Python<'_>, x: f64, y: f64, saccade: bool) -> PyResult<()> {
        self.with(py, |r| {
            r.set_gaze(x as f32, y as f32)?;
            r.set_saccade(saccade);
            Ok(())
        })
        .map_err(to_py)
    }

    #[getter]
    fn gaze(&self, py: Python<'_>) -> (f32, f32) {
        self.with(py, |r| r.gaze())
    }

    /// Drives the fovea from a gaze source (None detaches): each step() takes its newest
    /// filtered sample without blocking; while the source is stale or the eye lost, the
    /// fovea holds its last position. The source must map to this render's size.
    fn attach_gaze(&self, py: Python<'_>, source: Option<Bound<'_, PyAny>>) -> PyResult<()> {
        let feed = source.map(|s| crate::gaze::feed_of(&s)).transpose()?;
        self.with(py, |r| r.attach_gaze(feed)).map_err(to_py)
    }

    /// The camera the next frame is traced from, as the keywords of `set_camera`.
    #[getter]
    fn camera<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.with(py, |r| r.scene().camera);
        convert::camera(py, &c)
    }

    #[pyo3(signature = (eye, target, up = None, fov_deg = 45.0))]
    fn set_camera(
        &self,
        py: Python<'_>,
        eye: Bound<'_, PyAny>,
        target: Bound<'_, PyAny>,
        up: Option<Bound<'_, PyAny>>,
        fov_deg: f64,
    ) -> PyResult<()> {
        let up = match up {
            Some(u) => vec3("up", &u)?,
            None => glam::Vec3::Y,
        };
        let cam = Camera {
            eye: vec3("eye", &eye)?,
            target: vec3("target", &target)?,
            up,
            fov_deg: fov_deg as f32,
        };
        self.with(py, |r| r.set_camera(cam)).map_err(to_py)
    }

    /// Moves (`center`) or resizes (`radius`) a named object from the next frame on.
    #[pyo3(signature = (name, *, center = None, radius = None))]
    fn set_object(
        &self,
        py: Python<'_>,
        name: &str,
        center: Option<Bound<'_, PyAny>>,
        radius: Option<f64>,
    ) -> PyResult<()> {
        let center = center.map(|c| vec3("center", &c)).transpose()?;
        let update = ObjectUpdate {
            center,
            radius: radius.map(|r| r as f32),
        };
        self.with(py, |r| r.update_object(name, update))
            .map_err(to_py)
    }

    #[getter]
    fn objects(&self, py: Python<'_>) -> Vec<String> {
        self.with(py, |r| r.scene().object_names())
    }

    /// One RRM frame. Returns the persistent buffer as an (H, W, 4) uint8 array, or None
    /// without `readback` (the frame is still complete on the GPU when this returns).
    #[pyo3(signature = (readback = true))]
    fn step<'py>(
        slf: &Bound<'py, Self>,
        readback: bool,
    ) -> PyResult<Option<Bound<'py, PyArray3<u8>>>> {
        let py = slf.py();
        let (size, out) = slf
            .get()
            .with(py, |r| {
                Ok::<_, rrm_core::Error>((r.size(), r.step(readback)?))
            })
            .map_err(to_py)?;
        let outlet = slf
            .get()
            .frames_out
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .as_ref()
            .map(|o| o.clone_ref(py));
        if let Some(o) = outlet {
            o.call_method1(py, "push", (slf,))?;
        }
        out.map(|v| convert::image(py, size, v)).transpose()
    }

    /// Publishes every frame step() makes as a sample of an LSL stream called `name`
    /// (rrm.lsl.FrameOutlet: frame index, gaze, foveal rectangle, N, mode, stamped when the
    /// step returns), for LabRecorder to record beside the tracker; returns the outlet. None
    /// stops publishing. Needs pylsl (pip install 'rrm[lsl]').
    fn publish_lsl(&self, py: Python<'_>, name: Option<&str>) -> PyResult<Option<Py<PyAny>>> {
        let outlet = match name {
            Some(n) => Some(
                py.import("rrm.lsl")?
                    .getattr("FrameOutlet")?
                    .call1((n,))?
                    .unbind(),
            ),
            None => None,
        };
        let old = std::mem::replace(
            &mut *self
                .frames_out
                .lock()
                .unwrap_or_else(PoisonError::into_inner),
            outlet.as_ref().map(|o| o.clone_ref(py)),
        );
        if let Some(o) = old {
            o.call_method0(py, "close")?;
        }
        Ok(outlet)
    }

    /// A full refresh of the current state, (H, W, 4) uint8; the RRM state is untouched.
    fn render_full<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let (size, v) = self
            .with(py, |r| {
                Ok::<_, rrm_core::Error>((r.size(), r.render_full()?))
            })
            .map_err(to_py)?;
        convert::image(py, size, v)
    }

    /// (H, W) int64: the frame index at which each pixel was last traced, -1 for never.
    fn last_refresh<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let (size, v) = self
            .with(py, |r| {
                Ok::<_, rrm_core::Error>((r.size(), r.last_refresh()?))
            })
            .map_err(to_py)?;
        convert::last_refresh(py, size, v)
    }

    /// Statistics of the last frame: adapter, frame, rays per pass, GPU ms per pass, CPU ms.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.with(py, convert::Stats::of).map_err(to_py)?;
        s.to_dict(py)
    }

    #[getter]
    fn width(&self, py: Python<'_>) -> u32 {
        self.with(py, |r| r.size().0)
    }
    #[getter]
    fn height(&self, py: Python<'_>) -> u32 {
        self.with(py, |r| r.size().1)
    }
    /// Index of the next RRM frame.
    #[getter]
    fn frame(&self, py: Python<'_>) -> u64 {
        self.with(py, |r| r.frame())
    }
    #[getter]
    fn adapter(&self, py: Python<'_>) -> String {
        self.with(py, |r| r.adapter().name.clone())
    }
    #[getter]
    fn depth(&self, py: Python<'_>) -> u32 {
        self.with(py, |r| r.features().max_depth)
    }

    /// Loses the GPU device as a driver reset would: every later call raises DeviceError.
    /// For tests of that path.
    fn _lose_device(&self, py: Python<'_>) {
        self.with(py, |r| r.lose_device());
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        self.with(py, |r| {
            let (w, h) = r.size();
            let s = r.schedule();
            format!(
                "Renderer({w}x{h}, N={} ({}x{}), order={}, fovea={} deg, adapter='{}')",
                s.n(),
                s.config.group.0,
                s.config.group.1,
                s.config.order.name(),
                s.config.fovea_deg,
                r.adapter().name
            )
        })
    }
}
