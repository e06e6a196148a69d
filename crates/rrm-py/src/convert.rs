//! Every dict, tuple and array the Python API returns, built from the core's own types, so the
//! topic modules hold only argument parsing and calls.

use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rrm_core::bvh::cache::CacheOutcome;
use rrm_core::bvh::{BuildStats, MeshFeatures, NO_PRIM};
use rrm_core::gaze::hid::TrackingData;
use rrm_core::gaze::recorded::Event;
use rrm_core::gaze::{FilterConfig, Recording, StatsSnapshot, Trace};
use rrm_core::gpu::AdapterSummary;
use rrm_core::physics::{self, BodyState, Depth, LevelStats, ProxyOrigin, ProxyStats, StepTiming};
use rrm_core::query::{Built, Hits};
use rrm_core::render::{BvhInfo, NEVER};
use rrm_core::scene::registry::Builtin;
use rrm_core::scene::{Camera, Scene};
use rrm_core::{FrameStats, Renderer, Schedule, ScheduleConfig};

type Dict<'py> = PyResult<Bound<'py, PyDict>>;

// ---- renderer ---------------------------------------------------------------------------------

pub fn adapter<'py>(py: Python<'py>, a: AdapterSummary) -> Dict<'py> {
    let d = PyDict::new(py);
    d.set_item("name", a.name)?;
    d.set_item("backend", a.backend)?;
    d.set_item("device_type", a.device_type)?;
    d.set_item("driver", a.driver)?;
    Ok(d)
}

/// An f32 as the shortest decimal that reads back as it (1.6, not 1.600000023841858): a value
/// the user or a scene wrote reads back as written.
fn decimal(v: f32) -> f64 {
    v.to_string().parse().unwrap_or(f64::from(v))
}

fn decimals(v: glam::Vec3) -> (f64, f64, f64) {
    (decimal(v.x), decimal(v.y), decimal(v.z))
}

/// The keywords of `Renderer.set_camera`: `r.set_camera(**camera)` sets it back.
pub fn camera<'py>(py: Python<'py>, c: &Camera) -> Dict<'py> {
    let d = PyDict::new(py);
    d.set_item("eye", decimals(c.eye))?;
    d.set_item("target", decimals(c.target))?;
    d.set_item("up", decimals(c.up))?;
    d.set_item("fov_deg", decimal(c.fov_deg))?;
    Ok(d)
}

/// A configuration as `configure()` takes it: the keywords it has in common.
fn config_into(d: &Bound<'_, PyDict>, c: &ScheduleConfig) -> PyResult<()> {
    d.set_item("group", c.group)?;
    d.set_item("block", c.block)?;
    d.set_item("n", c.n())?;
    d.set_item("order", c.order.name())?;
    d.set_item("fovea_deg", c.fovea_deg)?;
    Ok(())
}

fn motion_into(d: &Bound<'_, PyDict>, c: &ScheduleConfig) -> PyResult<()> {
    d.set_item("screen_size_m", (c.display.width_m, c.display.height_m))?;
    d.set_item("viewing_distance_m", c.display.distance_m)?;
    d.set_item("mode", c.mode.name())?;
    d.set_item("upsample", c.upsample.name())?;
    d.set_item("reproject", c.reproject)?;
    d.set_item("adaptive", c.adaptive)?;
    d.set_item("rates", c.rates.name())?;
    d.set_item("saccade_refresh", c.saccade_refresh)?;
    d.set_item("saccade_cap", c.saccade_cap)?;
    d.set_item("saccade_repay", c.saccade_repay)?;
    d.set_item("max_period", c.max_period())?;
    Ok(())
}

/// `Renderer.config`: the configuration and what the schedule derived from it.
pub fn schedule<'py>(py: Python<'py>, s: &Schedule) -> Dict<'py> {
    let d = PyDict::new(py);
    config_into(&d, &s.config)?;
    d.set_item("fovea_radius_px", s.fovea_radius_px)?;
    d.set_item("fovea_blocks", s.fovea_blocks)?;
    motion_into(&d, &s.config)?;
    Ok(d)
}

/// A configuration alone (`rrm._core.SCHEDULE_DEFAULTS`), with `Renderer.config`'s keys less
/// the ones a schedule derives for an image size.
pub fn schedule_config<'py>(py: Python<'py>, c: &ScheduleConfig) -> Dict<'py> {
    let d = PyDict::new(py);
    config_into(&d, c)?;
    motion_into(&d, c)?;
    Ok(d)
}

/// What `Renderer.stats()` reports, gathered with the GIL released.
pub struct Stats {
    frame: FrameStats,
    adapter: String,
    queue_capacity: u32,
    bvh: Option<BvhInfo>,
    mesh: Option<MeshFeatures>,
    shadow_packets: bool,
    ray_queries: bool,
    scatter: &'static str,
    reprojection: &'static str,
}

impl Stats {
    pub fn of(r: &mut Renderer) -> rrm_core::Result<Stats> {
        Ok(Stats {
            frame: r.stats()?,
            adapter: r.adapter().name.clone(),
            queue_capacity: r.queue_capacity(),
            bvh: r.bvh_info().cloned(),
            mesh: r.features().mesh,
            shadow_packets: r.features().shadow_packets(),
            ray_queries: r.ray_queries(),
            scatter: r.scatter().name(),
            reprojection: r.reprojection_method().name(),
        })
    }

    pub fn to_dict<'py>(&self, py: Python<'py>) -> Dict<'py> {
        let s = &self.frame;
        let d = PyDict::new(py);
        d.set_item("adapter", &self.adapter)?;
        d.set_item("kind", s.kind)?;
        d.set_item("frame", s.frame)?;
        let mut rays = vec![s.primary_rays];
        rays.extend(&s.secondary_rays);
        d.set_item("rays", rays)?;
        d.set_item("dropped_rays", s.dropped_rays)?;
        d.set_item("holes", s.holes)?;
        d.set_item("filled", s.filled)?;
        let ms = PyDict::new(py);
        for (name, v) in &s.gpu_ms {
            ms.set_item(name, v)?;
        }
        d.set_item("gpu_ms", ms)?;
        d.set_item("cpu_ms", s.cpu_ms)?;
        d.set_item("frame_ms", s.frame_ms)?;
        d.set_item("gaze", s.gaze)?;
        d.set_item("fovea", s.fovea)?;
        d.set_item("queue_capacity", self.queue_capacity)?;
        d.set_item("ray_queries", self.ray_queries)?;
        d.set_item("scatter", self.scatter)?;
        d.set_item("reprojection", self.reprojection)?;
        d.set_item("reprojected", s.reprojected)?;
        d.set_item("saccade", s.saccade)?;
        d.set_item("saccade_age_ms", s.saccade_age_ms)?;
        d.set_item("saccade_rays", s.saccade_rays)?;
        if let Some(b) = &self.bvh {
            let bd = bvh(py, &b.stats, &b.cache, b.ms)?;
            bd.set_item("gpu_bytes", b.gpu_bytes)?;
            bd.set_item("bindings", b.bindings)?;
            if let Some(m) = self.mesh {
                bd.set_item("traversal", m.traversal.name())?;
                // The walk of each pass: the packet walk keeps the stack for secondary rays.
                let passes = PyDict::new(py);
                passes.set_item("primary", m.traversal.name())?;
                passes.set_item("secondary", m.traversal.incoherent().name())?;
                let shadows = match self.shadow_packets {
                    true => m.traversal,
                    false => m.traversal.incoherent(),
                };
                passes.set_item("primary_shadows", shadows.name())?;
                bd.set_item("traversal_by_pass", passes)?;
                bd.set_item("bounds", m.bounds.name())?;
            }
            d.set_item("bvh", bd)?;
        }
        Ok(d)
    }
}

/// An (H, W, 4) uint8 array of RGBA8 rows.
pub fn image<'py>(
    py: Python<'py>,
    (w, h): (u32, u32),
    v: Vec<u8>,
) -> PyResult<Bound<'py, PyArray3<u8>>> {
    PyArray1::from_vec(py, v).reshape([h as usize, w as usize, 4])
}

/// (H, W) int64 frame indices, -1 for never.
pub fn last_refresh<'py>(
    py: Python<'py>,
    (w, h): (u32, u32),
    v: Vec<u32>,
) -> PyResult<Bound<'py, PyArray2<i64>>> {
    let v: Vec<i64> = v
        .into_iter()
        .map(|f| if f == NEVER { -1 } else { i64::from(f) })
        .collect();
    PyArray1::from_vec(py, v).reshape([h as usize, w as usize])
}

/// An (H, W) float32 map of rows.
pub fn map<'py>(
    py: Python<'py>,
    (w, h): (u32, u32),
    v: Vec<f32>,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    PyArray1::from_vec(py, v).reshape([h as usize, w as usize])
}

// ---- scenes -----------------------------------------------------------------------------------

/// The spheres as (name, centre, radius).
pub fn spheres(s: &Scene) -> Vec<(String, [f32; 3], f32)> {
    s.spheres
        .iter()
        .map(|s| (s.name.clone(), s.center.to_array(), s.radius))
        .collect()
}

/// One built-in scene of the registry: name, about, depth, bench_depths, mesh ("bunny",
/// "lumpy" or None), rain, camera (at its own depth).
pub fn builtin<'py>(py: Python<'py>, b: &Builtin) -> Dict<'py> {
    use rrm_core::scene::registry::MeshSource;
    let d = PyDict::new(py);
    d.set_item("name", b.name)?;
    d.set_item("about", b.about)?;
    d.set_item("depth", b.depth)?;
    d.set_item("bench_depths", b.bench_depths.to_vec())?;
    d.set_item(
        "mesh",
        b.mesh.map(|m| match m {
            MeshSource::Bunny => "bunny",
            MeshSource::Lumpy => "lumpy",
        }),
    )?;
    d.set_item("rain", b.rain)?;
    let cam = b.camera(None).map_err(crate::errors::to_py)?;
    d.set_item("camera", camera(py, &cam)?)?;
    Ok(d)
}

// ---- meshes -----------------------------------------------------------------------------------

/// A BVH's build statistics and how it was obtained, as `build_stats()` and
/// `Renderer.stats()["bvh"]` report them.
pub fn bvh<'py>(py: Python<'py>, s: &BuildStats, cache: &CacheOutcome, load_ms: f64) -> Dict<'py> {
    let d = PyDict::new(py);
    d.set_item("build_ms", s.build_ms)?;
    d.set_item("sah_cost", s.sah_cost)?;
    d.set_item("nodes", s.nodes)?;
    d.set_item("leaves", s.leaves)?;
    d.set_item("max_depth", s.max_depth)?;
    d.set_item("triangles", s.triangles)?;
    d.set_item("cache", cache.describe())?;
    d.set_item("load_ms", load_ms)?;
    Ok(d)
}

/// `Mesh.build_stats()`: `bvh` and the parameters and size of the tree.
pub fn build_stats<'py>(py: Python<'py>, built: &Built) -> Dict<'py> {
    let d = bvh(py, &built.bvh.stats, &built.cache, built.ms)?;
    d.set_item("leaf_size", built.bvh.params.leaf_size)?;
    d.set_item("bounds", built.bvh.params.bounds.name())?;
    d.set_item("bins", built.bvh.params.bins)?;
    d.set_item("bytes", built.bvh.gpu_bytes())?;
    Ok(d)
}

/// `rrm.trace`: arrays t (inf: miss), prim (-1: miss), u, v.
pub fn hits<'py>(py: Python<'py>, h: Hits) -> Dict<'py> {
    let d = PyDict::new(py);
    let prim: Vec<i64> = h
        .prim
        .iter()
        .map(|&p| if p == NO_PRIM { -1 } else { i64::from(p) })
        .collect();
    d.set_item("t", PyArray1::from_vec(py, h.t))?;
    d.set_item("prim", PyArray1::from_vec(py, prim))?;
    d.set_item("u", PyArray1::from_vec(py, h.u))?;
    d.set_item("v", PyArray1::from_vec(py, h.v))?;
    Ok(d)
}

/// Rows of points as an (n, 3) float32 array.
pub fn rows<'py>(
    py: Python<'py>,
    v: impl Iterator<Item = glam::Vec3>,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let r: Vec<Vec<f32>> = v.map(|p| p.to_array().to_vec()).collect();
    PyArray2::from_vec2(py, &r).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// Rows of equal length as a 2-D array.
pub fn table<'py, T: numpy::Element + Copy, const N: usize>(
    py: Python<'py>,
    v: &[[T; N]],
) -> PyResult<Bound<'py, PyArray2<T>>> {
    let r: Vec<Vec<T>> = v.iter().map(|row| row.to_vec()).collect();
    PyArray2::from_vec2(py, &r).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// (min corner, max corner).
pub fn bounds((lo, hi): (glam::Vec3, glam::Vec3)) -> ([f32; 3], [f32; 3]) {
    (lo.to_array(), hi.to_array())
}

// ---- gaze -------------------------------------------------------------------------------------

/// A trace: arrays t_us, x, y, valid.
pub fn trace<'py>(py: Python<'py>, t: Trace) -> Dict<'py> {
    let d = PyDict::new(py);
    d.set_item("t_us", PyArray1::from_vec(py, t.t_us))?;
    d.set_item("x", PyArray1::from_vec(py, t.x))?;
    d.set_item("y", PyArray1::from_vec(py, t.y))?;
    d.set_item("valid", PyArray1::from_vec(py, t.valid))?;
    Ok(d)
}

/// A recorded file: `trace`'s arrays, and `format`, `normalised`, `screen_px` (or None),
/// `blocks`, `skipped` (`{"count", "first_lines"}`) and `events` (None where the format has
/// none, else `kind` and `eye` as lists of names, `start_us`, `end_us` and `block` as arrays).
pub fn recording<'py>(py: Python<'py>, r: Recording) -> Dict<'py> {
    let normalised = r.trace.normalised;
    let d = trace(py, r.trace)?;
    d.set_item("format", r.format.name())?;
    d.set_item("normalised", normalised)?;
    d.set_item("screen_px", r.screen_px)?;
    d.set_item("blocks", r.blocks)?;
    let skipped = PyDict::new(py);
    skipped.set_item("count", r.skipped.count)?;
    skipped.set_item("first_lines", r.skipped.first_lines)?;
    d.set_item("skipped", skipped)?;
    match r.events {
        None => d.set_item("events", py.None())?,
        Some(ev) => {
            let e = PyDict::new(py);
            let names = |f: fn(&Event) -> &'static str| ev.iter().map(f).collect::<Vec<_>>();
            e.set_item("kind", names(|e| e.kind.name()))?;
            e.set_item("eye", names(|e| e.eye.name()))?;
            let col = |f: fn(&Event) -> i64| PyArray1::from_vec(py, ev.iter().map(f).collect());
            e.set_item("start_us", col(|e| e.start_us))?;
            e.set_item("end_us", col(|e| e.end_us))?;
            e.set_item("block", col(|e| e.block as i64))?;
            d.set_item("events", e)?;
        }
    }
    Ok(d)
}

/// A synthetic trace: `trace`'s arrays and `saccade` (whether each sample is in one).
pub fn synthetic_trace<'py>(py: Python<'py>, t: Trace, saccade: Vec<bool>) -> Dict<'py> {
    let d = trace(py, t)?;
    d.set_item("saccade", PyArray1::from_vec(py, saccade))?;
    Ok(d)
}

/// Two float64 columns, as a pair of arrays.
pub fn columns(
    py: Python<'_>,
    a: Vec<f64>,
    b: Vec<f64>,
) -> (Bound<'_, PyArray1<f64>>, Bound<'_, PyArray1<f64>>) {
    (PyArray1::from_vec(py, a), PyArray1::from_vec(py, b))
}

/// `Source.stats()`: the feed's counts, whether it is stale, then the source's own counters.
pub fn feed_stats<'py>(
    py: Python<'py>,
    s: &StatsSnapshot,
    stale: bool,
    counters: Vec<(&'static str, u64)>,
) -> Dict<'py> {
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
    d.set_item("last_drop", &s.last_drop)?;
    d.set_item("stale", stale)?;
    for (k, v) in counters {
        d.set_item(k, v)?;
    }
    Ok(d)
}

pub fn filter<'py>(py: Python<'py>, f: &FilterConfig) -> Dict<'py> {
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

pub fn hid_report<'py>(py: Python<'py>, t: &TrackingData) -> Dict<'py> {
    let d = PyDict::new(py);
    d.set_item("report_id", t.report_id)?;
    d.set_item("timestamp", t.timestamp)?;
    d.set_item("timestamp_us", t.timestamp_us)?;
    d.set_item("gaze_x", t.gaze_x)?;
    d.set_item("gaze_y", t.gaze_y)?;
    d.set_item("valid", t.valid)?;
    Ok(d)
}

// ---- physics ----------------------------------------------------------------------------------

/// `World.states()`: a dict of arrays, one row per body.
pub fn body_states<'py>(py: Python<'py>, s: &[BodyState]) -> Dict<'py> {
    let d = PyDict::new(py);
    d.set_item("center", rows(py, s.iter().map(|b| b.center))?)?;
    d.set_item("velocity", rows(py, s.iter().map(|b| b.velocity))?)?;
    let col = |f: fn(&BodyState) -> f32| PyArray1::from_vec(py, s.iter().map(f).collect());
    d.set_item("eccentricity_deg", col(|b| b.eccentricity_deg))?;
    d.set_item("limit_deg", col(|b| b.limit_deg))?;
    d.set_item("surface_m", col(|b| b.surface_m))?;
    d.set_item("surface_deg", col(|b| b.surface_deg))?;
    d.set_item("energy", col(|b| b.energy))?;
    let depth: Vec<i64> = s.iter().map(|b| b.depth.map_or(-1, i64::from)).collect();
    d.set_item("depth", PyArray1::from_vec(py, depth))?;
    let flag = |f: fn(&BodyState) -> bool| PyArray1::from_vec(py, s.iter().map(f).collect());
    d.set_item("sleeping", flag(|b| b.sleeping))?;
    d.set_item("on_mesh", flag(|b| b.on_mesh))?;
    d.set_item(
        "switches",
        PyArray1::from_vec(py, s.iter().map(|b| b.switches).collect()),
    )?;
    Ok(d)
}

pub fn step_timing<'py>(py: Python<'py>, t: &StepTiming) -> Dict<'py> {
    let d = PyDict::new(py);
    d.set_item("step_ms", t.step_ms)?;
    d.set_item("choose_ms", t.choose_ms)?;
    d.set_item("collision_ms", t.collision_ms)?;
    d.set_item("coarse_bodies", t.coarse_bodies)?;
    d.set_item("probes", t.probes)?;
    Ok(d)
}

pub fn level_stats<'py>(py: Python<'py>, l: &LevelStats) -> Dict<'py> {
    let d = PyDict::new(py);
    d.set_item("triangles", l.triangles)?;
    d.set_item("reach_m", l.reach_m)?;
    d.set_item("gap_m", l.gap_m)?;
    Ok(d)
}

pub fn proxy_stats<'py>(py: Python<'py>, s: &ProxyStats, origin: &ProxyOrigin) -> Dict<'py> {
    let d = PyDict::new(py);
    d.set_item("kind", s.kind.map(|k| k.name()))?;
    d.set_item("proxies", s.proxies)?;
    d.set_item("hulls", s.hulls)?;
    d.set_item("faces", s.faces)?;
    d.set_item("outside_m", s.outside_m)?;
    d.set_item("refused", s.refused)?;
    d.set_item("build_ms", s.build_ms)?;
    d.set_item("origin", origin.describe())?;
    Ok(d)
}

pub fn world_config<'py>(py: Python<'py>, c: &physics::Config) -> Dict<'py> {
    let d = PyDict::new(py);
    d.set_item(
        "mode",
        if c.mode == physics::Mode::Exact {
            "exact"
        } else {
            "perceptual"
        },
    )?;
    match c.depth {
        Depth::Auto => d.set_item("depth", "auto")?,
        Depth::Fixed(k) => d.set_item("depth", k)?,
    }
    d.set_item("proxy", c.proxy.name())?;
    d.set_item("fovea_deg", c.fovea_deg)?;
    d.set_item("margin_deg", c.margin_deg)?;
    d.set_item("hysteresis_deg", c.hysteresis_deg)?;
    d.set_item("dt", c.dt)?;
    d.set_item("skin_m", c.skin_m)?;
    d.set_item("soft_ccd_m", c.soft_ccd_m)?;
    d.set_item("angular_damping", physics::ANGULAR_DAMPING)?;
    d.set_item("width", c.width)?;
    d.set_item("height", c.height)?;
    Ok(d)
}
