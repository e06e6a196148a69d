//! `rrm.physics.World`: conversion and errors only; the logic is in rrm_core::physics.

use crate::convert;
use crate::errors::{floats, to_py, vec3};
use crate::renderer::PyRenderer;
use crate::scene::PyScene;
use numpy::PyArray2;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rrm_core::physics::{BallSpec, Config, Depth, Mode, ProxyKind, World};
use rrm_core::scene::registry::DEFAULT_SIZE;
use rrm_core::scene::Camera;

fn depth(obj: &Bound<'_, PyAny>) -> PyResult<Depth> {
    if let Ok(s) = obj.extract::<String>() {
        return Depth::parse(&s).map_err(to_py);
    }
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err(
            "depth must be 'auto', 'top' or an int, got a bool",
        ));
    }
    let k: i64 = obj
        .extract()
        .map_err(|_| PyTypeError::new_err("depth must be 'auto', 'top' or an int"))?;
    u32::try_from(k)
        .map(Depth::Fixed)
        .map_err(|_| PyValueError::new_err(format!("depth must be >= 0, got {k}")))
}

fn gaze(obj: &Bound<'_, PyAny>) -> PyResult<(f32, f32)> {
    let g = floats("gaze", obj, 2)?;
    Ok((g[0], g[1]))
}

// The literal default size (so help() shows it) is the registry's.
const _: () = assert!(DEFAULT_SIZE.0 == 1920 && DEFAULT_SIZE.1 == 1080);

/// Rigid balls on the static mesh of a scene, stepped by Rapier; outside the fovea each ball
/// collides with a simplified level of the mesh (or a cut of rrm's BVH) instead of the
/// triangles.
#[pyclass(name = "World", module = "rrm._core")]
pub struct PyWorld {
    inner: World,
}

#[pymethods]
impl PyWorld {
    #[new]
    #[pyo3(signature = (scene, *, mode = "perceptual", depth = None, proxy = "offset", fovea_deg = None,
                        margin_deg = None, hysteresis_deg = None, dt = None, skin_m = None,
                        soft_ccd_m = None, width = 1920, height = 1080, screen_size_m = None,
                        viewing_distance_m = None))]
    #[allow(clippy::too_many_arguments)] // one argument per Python keyword
    fn new(
        py: Python<'_>,
        scene: PyScene,
        mode: &str,
        depth: Option<Bound<'_, PyAny>>,
        proxy: &str,
        fovea_deg: Option<f64>,
        margin_deg: Option<f64>,
        hysteresis_deg: Option<f64>,
        dt: Option<f64>,
        skin_m: Option<f64>,
        soft_ccd_m: Option<f64>,
        width: i64,
        height: i64,
        screen_size_m: Option<Bound<'_, PyAny>>,
        viewing_distance_m: Option<f64>,
    ) -> PyResult<Self> {
        let mut c = Config {
            mode: Mode::parse(mode).map_err(to_py)?,
            proxy: ProxyKind::parse(proxy).map_err(to_py)?,
            ..Config::default()
        };
        if let Some(d) = depth {
            c.depth = self::depth(&d)?;
        }
        for (dst, v) in [
            (&mut c.fovea_deg, fovea_deg),
            (&mut c.margin_deg, margin_deg),
            (&mut c.hysteresis_deg, hysteresis_deg),
            (&mut c.dt, dt),
            (&mut c.skin_m, skin_m),
            (&mut c.soft_ccd_m, soft_ccd_m),
        ] {
            if let Some(v) = v {
                *dst = v as f32;
            }
        }
        for (what, v) in [("width", width), ("height", height)] {
            if !(1..=4096).contains(&v) {
                return Err(PyValueError::new_err(format!(
                    "{what} must be in 1..=4096, got {v}"
                )));
            }
        }
        (c.width, c.height) = (width as u32, height as u32);
        if let Some(s) = screen_size_m {
            let v = floats("screen_size_m", &s, 2)?;
            (c.display.width_m, c.display.height_m) = (v[0], v[1]);
        }
        if let Some(d) = viewing_distance_m {
            c.display.distance_m = d as f32;
        }
        let inner = py
            .detach(|| World::from_scene(&scene.inner, c))
            .map_err(to_py)?;
        Ok(PyWorld { inner })
    }

    /// One step of `dt` with the gaze at `gaze` (image pixels, top-left origin).
    fn step(&mut self, gaze: &Bound<'_, PyAny>) -> PyResult<()> {
        let g = self::gaze(gaze)?;
        self.inner.step(g).map_err(to_py)
    }

    /// Body centres, (n, 3) float32, in the order of `names`.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        convert::rows(py, self.inner.positions().into_iter())
    }

    #[getter]
    fn names(&self) -> Vec<String> {
        self.inner.names()
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    #[getter]
    fn steps(&self) -> u64 {
        self.inner.steps()
    }

    /// The deepest level of the mesh's BVH (its root is 0).
    #[getter]
    fn tree_depth(&self) -> u32 {
        self.inner.tree_depth()
    }

    /// An upper bound (m) on how far the proxies of the cut at `depth` lie from the true surface
    /// (perceptual mode only; for a fixed depth, that depth and the ones above it).
    fn cut_gap(&self, depth: u32) -> PyResult<f32> {
        self.inner.cut_gap(depth).ok_or_else(|| {
            PyValueError::new_err(match self.inner.proxy_depth() {
                Some(d) => format!("this world has cut gaps for depths 0..={d}, got depth {depth}"),
                None if !self.inner.proxy_levels().is_empty() => {
                    "this world's proxies are simplified levels, not cuts: see proxy_levels"
                        .to_string()
                }
                None => "cut gaps exist in perceptual mode only".to_string(),
            })
        })
    }

    /// Every body measured against the true surface and `gaze`: a dict of arrays, one row per
    /// body: center, velocity, depth (-1: the exact mesh), eccentricity_deg, limit_deg (acuity
    /// limit there), surface_m (ball surface to true surface; negative: penetration),
    /// surface_deg (the same as a visual angle), energy (J), sleeping, on_mesh, switches.
    fn states<'py>(
        &self,
        py: Python<'py>,
        gaze: &Bound<'_, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let s = self.inner.states(self::gaze(gaze)?).map_err(to_py)?;
        convert::body_states(py, &s)
    }

    /// The simplified levels of proxy "offset", coarsest first (empty for the other kinds):
    /// per level a dict of triangles, reach_m (every true point outside it is within this of
    /// it: its collider's extra skin) and gap_m (its points outside the true solid are within
    /// this of the true surface); a ball resting on one is at most skin_m + reach_m + gap_m
    /// above the true surface.
    #[getter]
    fn proxy_levels<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.inner
            .proxy_levels()
            .iter()
            .map(|l| convert::level_stats(py, l))
            .collect()
    }

    /// What building the coarse proxies took and gave: kind ("hull", "box", "offset"; None in
    /// exact mode), proxies (for "offset": levels), hulls (the rest fell back to boxes), faces,
    /// outside_m (farthest a vertex lies outside its proxy), refused (decimations that were not
    /// a closed, consistently wound surface), build_ms (of the build that made them), origin ("built",
    /// "rebuilt (why)": the cache file was unusable, "memory": kept from an earlier world on the
    /// mesh, "disk": loaded from the proxy cache beside the BVH cache).
    #[getter]
    fn proxy_stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (s, origin) = self.inner.proxy_stats();
        convert::proxy_stats(py, &s, &origin)
    }

    /// The last step's timings (ms), how many bodies were coarse in it and how many probed
    /// the coarse stand-ins near them again.
    fn timing<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::step_timing(py, &self.inner.timing())
    }

    /// Moves `renderer`'s spheres to the bodies of the same names, for its next frame
    /// (`rrm.physics.sync`); ValueError, and nothing moves, if it lacks one of them.
    fn sync(&self, py: Python<'_>, renderer: &PyRenderer) -> PyResult<()> {
        let world = &self.inner;
        renderer
            .with(py, |r| rrm_core::physics::sync(world, r))
            .map_err(to_py)
    }

    /// Adds a ball; bad input (a non-finite centre, radius <= 0, a taken name) changes nothing.
    fn add_ball(&mut self, name: &str, center: &Bound<'_, PyAny>, radius: f64) -> PyResult<()> {
        let b = BallSpec {
            name: name.to_string(),
            center: vec3("center", center)?,
            radius: radius as f32,
        };
        self.inner.add_ball(&b).map_err(to_py)
    }

    /// Puts body `name` at `center` with `velocity` (no spin), awake.
    #[pyo3(signature = (name, center, velocity = None))]
    fn place(
        &mut self,
        name: &str,
        center: &Bound<'_, PyAny>,
        velocity: Option<Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let c = vec3("center", center)?;
        let v = velocity
            .map(|v| vec3("velocity", &v))
            .transpose()?
            .unwrap_or_default();
        self.inner.place(name, c, v).map_err(to_py)
    }

    /// The camera eccentricity is measured through (the renderer's, when it moves).
    #[pyo3(signature = (eye, target, up = None, fov_deg = None))]
    fn set_camera(
        &mut self,
        eye: &Bound<'_, PyAny>,
        target: &Bound<'_, PyAny>,
        up: Option<Bound<'_, PyAny>>,
        fov_deg: Option<f64>,
    ) -> PyResult<()> {
        let cam = Camera {
            eye: vec3("eye", eye)?,
            target: vec3("target", target)?,
            up: up
                .map(|u| vec3("up", &u))
                .transpose()?
                .unwrap_or(glam::Vec3::Y),
            fov_deg: fov_deg.map_or(40.0, |f| f as f32),
        };
        self.inner.set_camera(cam).map_err(to_py)
    }

    /// The settings: mode, depth, fovea_deg, margin_deg, hysteresis_deg, dt, width, height.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::world_config(py, self.inner.config())
    }

    fn __repr__(&self) -> String {
        let c = self.inner.config();
        format!(
            "World(bodies={}, mode={:?}, depth={:?}, steps={})",
            self.inner.len(),
            c.mode,
            c.depth,
            self.inner.steps()
        )
    }
}
