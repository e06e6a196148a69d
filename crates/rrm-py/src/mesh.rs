//! Meshes, their BVH and ray queries (`rrm.Mesh`, `rrm.trace`).

use crate::convert;
use crate::errors::to_py;
use numpy::{PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rrm_core::bvh::{Bounds, BuildParams, Traversal};
use rrm_core::mesh::Mesh;
use rrm_core::query::{trace_cpu, CachedMesh, Rays};
use std::sync::Arc;

// `lumpy_torus`'s literal default size (a literal, so help() shows it) is the registry's.
const _: () = assert!(
    rrm_core::scene::registry::LUMPY_SIZE.0 == 96 && rrm_core::scene::registry::LUMPY_SIZE.1 == 32
);

/// A validated triangle mesh. Degenerate faces are dropped (counted in `dropped`).
#[pyclass(name = "Mesh", module = "rrm._core", frozen)]
pub struct PyMesh {
    pub inner: CachedMesh,
}

fn kind(obj: &Bound<'_, PyAny>) -> String {
    obj.getattr("dtype")
        .and_then(|d| d.str().map(|s| s.to_string()))
        .unwrap_or_else(|_| {
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        })
}

/// An (n, 3) float32 or float64 array as rows of f32.
pub fn points(what: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<[f32; 3]>> {
    let mut v = Vec::new();
    points_into(what, obj, &mut v)?;
    Ok(v)
}

/// `points` into `out` (cleared first), reusing its memory.
pub fn points_into(what: &str, obj: &Bound<'_, PyAny>, out: &mut Vec<[f32; 3]>) -> PyResult<()> {
    out.clear();
    let rows = |shape: &[usize]| -> PyResult<()> {
        if shape.len() != 2 || shape[1] != 3 {
            return Err(PyValueError::new_err(format!(
                "{what} must have shape (n, 3), got {shape:?}"
            )));
        }
        Ok(())
    };
    if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, f32>>() {
        rows(a.shape())?;
        if let Ok(flat) = a.as_slice() {
            // C-contiguous: one copy, no per-row work.
            out.extend_from_slice(bytemuck::cast_slice::<f32, [f32; 3]>(flat));
            return Ok(());
        }
        out.extend(a.as_array().rows().into_iter().map(|r| [r[0], r[1], r[2]]));
        return Ok(());
    }
    if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, f64>>() {
        rows(a.shape())?;
        let rows = a.as_array();
        out.extend(
            rows.rows()
                .into_iter()
                .map(|r| [r[0] as f32, r[1] as f32, r[2] as f32]),
        );
        return Ok(());
    }
    if obj.hasattr("shape")? {
        let shape: Vec<usize> = obj.getattr("shape")?.extract().unwrap_or_default();
        if shape.len() != 2 || shape[1] != 3 {
            return Err(PyValueError::new_err(format!(
                "{what} must have shape (n, 3), got {shape:?}"
            )));
        }
    }
    Err(PyTypeError::new_err(format!(
        "{what} must be a float32 or float64 numpy array of shape (n, 3), got {}",
        kind(obj)
    )))
}

fn faces(obj: &Bound<'_, PyAny>) -> PyResult<Vec<[u32; 3]>> {
    fn conv<T: Copy + TryInto<u32> + std::fmt::Display>(
        a: numpy::ndarray::ArrayView2<'_, T>,
    ) -> PyResult<Vec<[u32; 3]>> {
        if a.shape()[1] != 3 {
            return Err(PyValueError::new_err(format!(
                "faces must have shape (m, 3) (triangles), got {:?}",
                a.shape()
            )));
        }
        a.rows()
            .into_iter()
            .enumerate()
            .map(|(i, r)| {
                let mut f = [0u32; 3];
                for k in 0..3 {
                    f[k] = r[k].try_into().map_err(|_| {
                        PyValueError::new_err(format!(
                            "face {i} has a negative or huge index {}",
                            r[k]
                        ))
                    })?;
                }
                Ok(f)
            })
            .collect()
    }
    if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, i64>>() {
        return conv(a.as_array());
    }
    if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, i32>>() {
        return conv(a.as_array());
    }
    if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, u32>>() {
        return conv(a.as_array());
    }
    if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, u64>>() {
        return conv(a.as_array());
    }
    Err(PyTypeError::new_err(format!(
        "faces must be an integer numpy array of shape (m, 3), got {}",
        kind(obj)
    )))
}

pub fn build_params(leaf_size: i64, bounds: &str, bins: i64) -> PyResult<BuildParams> {
    let p = BuildParams {
        leaf_size: u32::try_from(leaf_size).unwrap_or(0),
        bounds: Bounds::parse(bounds).map_err(to_py)?,
        bins: u32::try_from(bins).unwrap_or(0),
    };
    p.validate().map_err(to_py)?;
    Ok(p)
}

pub fn traversal(t: Option<&str>) -> PyResult<Option<Traversal>> {
    Ok(t.map(|s| Traversal::parse_choice(s).map_err(to_py))
        .transpose()?
        .flatten())
}

impl PyMesh {
    /// A Python mesh over `mesh`, built with `params` on first use.
    pub fn wrap(mesh: Arc<Mesh>, params: BuildParams) -> Self {
        PyMesh {
            inner: CachedMesh::new(mesh, params),
        }
    }

    pub fn params(&self) -> BuildParams {
        self.inner.params()
    }

    pub fn mesh(&self) -> &Arc<Mesh> {
        self.inner.mesh()
    }
}

impl From<Mesh> for PyMesh {
    fn from(m: Mesh) -> Self {
        PyMesh::wrap(Arc::new(m), BuildParams::default())
    }
}

#[pymethods]
impl PyMesh {
    /// `vertices`: (n, 3) float32/float64; `faces`: (m, 3) integer indices into `vertices`.
    #[new]
    fn new(
        py: Python<'_>,
        vertices: &Bound<'_, PyAny>,
        faces: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let v = points("vertices", vertices)?;
        let f = self::faces(faces)?;
        let m = py.detach(|| Mesh::new(v, f)).map_err(to_py)?;
        Ok(PyMesh::from(m))
    }

    /// A procedural closed mesh of 2 * nu * nv triangles: a torus whose tube is dented by
    /// bumps (non-convex, self-shadowing; nu >> nv gives sliver triangles). For tests and
    /// benchmarks that need no model file, at any size.
    #[staticmethod]
    #[pyo3(signature = (nu = 96, nv = 32))]
    fn lumpy_torus(py: Python<'_>, nu: i64, nv: i64) -> PyResult<Self> {
        let side = |what, n: i64| {
            u32::try_from(n)
                .ok()
                .filter(|n| (3..=1 << 14).contains(n))
                .ok_or_else(|| {
                    PyValueError::new_err(format!("{what} must be in 3..=16384, got {n}"))
                })
        };
        let (nu, nv) = (side("nu", nu)?, side("nv", nv)?);
        Ok(PyMesh::from(py.detach(|| {
            rrm_core::mesh::procedural::lumpy_torus(nu, nv)
        })))
    }

    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        convert::rows(py, self.mesh().vertices().iter().copied())
    }

    /// Whether every edge is shared by two faces running it in opposite directions (physics
    /// needs a closed surface).
    #[getter]
    fn is_closed(&self) -> bool {
        self.mesh().check_closed().is_ok()
    }

    /// A copy with every hole filled by a fan around its boundary loop's centroid (the
    /// Stanford bunny's base has such holes); ValueError where a boundary is not a simple loop.
    fn capped(&self) -> PyResult<Self> {
        let m = self.mesh().capped().map_err(to_py)?;
        Ok(PyMesh::wrap(Arc::new(m), self.params()))
    }

    /// The kept faces (degenerate ones dropped); `prim` in ray queries indexes these.
    #[getter]
    fn faces<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<u32>>> {
        convert::table(py, self.mesh().faces())
    }

    #[getter]
    fn triangle_count(&self) -> usize {
        self.mesh().triangle_count()
    }

    /// Faces dropped as degenerate (repeated vertices or zero area).
    #[getter]
    fn dropped(&self) -> usize {
        self.mesh().dropped()
    }

    /// (min corner, max corner) of the faces' vertices.
    #[getter]
    fn bounds(&self) -> ([f32; 3], [f32; 3]) {
        convert::bounds(self.mesh().bounds())
    }

    /// Builds the BVH (binned SAH) with these parameters, or loads it from the cache; returns
    /// `build_stats()`. Later scenes and ray queries of this mesh use the same parameters.
    #[pyo3(signature = (leaf_size = 4, bounds = "aabb", bins = 16, cache = true))]
    fn build<'py>(
        &self,
        py: Python<'py>,
        leaf_size: i64,
        bounds: &str,
        bins: i64,
        cache: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        self.inner
            .set_params(build_params(leaf_size, bounds, bins)?)
            .map_err(to_py)?;
        let built = py.detach(|| self.inner.bvh(cache)).map_err(to_py)?;
        convert::build_stats(py, &built)
    }

    /// build_ms, sah_cost, nodes, leaves, max_depth, triangles, bytes, cache, load_ms.
    fn build_stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let built = py.detach(|| self.inner.bvh(true)).map_err(to_py)?;
        convert::build_stats(py, &built)
    }

    fn __len__(&self) -> usize {
        self.mesh().triangle_count()
    }

    fn __repr__(&self) -> String {
        format!(
            "Mesh(vertices={}, triangles={}, dropped={})",
            self.mesh().vertices().len(),
            self.mesh().triangle_count(),
            self.mesh().dropped()
        )
    }
}

fn tmax_values(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<f32>>> {
    let Some(obj) = obj else { return Ok(None) };
    if obj.is_none() {
        return Ok(None);
    }
    if let Ok(x) = obj.extract::<f64>() {
        return Ok(Some(vec![x as f32]));
    }
    if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f32>>() {
        return Ok(Some(a.as_array().to_vec()));
    }
    if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f64>>() {
        return Ok(Some(a.as_array().iter().map(|&x| x as f32).collect()));
    }
    Err(PyTypeError::new_err(format!(
        "tmax must be None, a number or a 1-D float array, got {}",
        kind(obj)
    )))
}

/// A call's ray origins and directions.
type RayRows = (Vec<[f32; 3]>, Vec<[f32; 3]>);

thread_local! {
    /// The last `trace` call's rays on this thread, their memory kept for the next: copying 2M
    /// rays into fresh memory cost about 40 ms, most of it page faults.
    static QUERY_RAYS: std::cell::RefCell<RayRows> = std::cell::RefCell::default();
}

/// Closest hits of rays against `mesh` on the GPU: a dict of numpy arrays `t` (inf for a
/// miss), `prim` (face index, -1 for a miss), `u`, `v` (barycentrics of the face's 2nd and 3rd
/// vertex). Directions need not be unit length; t is measured along them. `traversal` as
/// `Scene.with_mesh_options` takes it ("stack", "stackless", "wide", "hardware", "packet",
/// "interval", "subgroup", "auto"); `coherent=True` says neighbouring rays come next to each
/// other (an image's rays in row order), so that "auto" may walk them in packets (on lavapipe
/// "interval"). The hits are the same either way.
#[pyfunction]
#[pyo3(signature = (mesh, origins, directions, tmax = None, *, device = "auto", traversal = None, coherent = false))]
#[allow(clippy::too_many_arguments)]
pub fn trace<'py>(
    py: Python<'py>,
    mesh: &PyMesh,
    origins: &Bound<'py, PyAny>,
    directions: &Bound<'py, PyAny>,
    tmax: Option<&Bound<'py, PyAny>>,
    device: &str,
    traversal: Option<&str>,
    coherent: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let t = tmax_values(tmax)?;
    let trav = self::traversal(traversal)?;
    let hits = QUERY_RAYS.with(|cell| {
        let (o, d) = &mut *cell.borrow_mut();
        points_into("origins", origins, o)?;
        points_into("directions", directions, d)?;
        let rays = Rays {
            origins: o,
            directions: d,
            tmax: t.as_deref(),
        };
        py.detach(|| mesh.inner.trace(device, trav, coherent, &rays))
            .map_err(to_py)
    })?;
    convert::hits(py, hits)
}

/// `trace` on the CPU (the tests' oracle): the BVH's CPU traversal, or every triangle with
/// `brute_force=True`.
#[pyfunction]
#[pyo3(signature = (mesh, origins, directions, tmax = None, *, brute_force = false))]
pub fn trace_reference<'py>(
    py: Python<'py>,
    mesh: &PyMesh,
    origins: &Bound<'py, PyAny>,
    directions: &Bound<'py, PyAny>,
    tmax: Option<&Bound<'py, PyAny>>,
    brute_force: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let o = points("origins", origins)?;
    let d = points("directions", directions)?;
    let t = tmax_values(tmax)?;
    let rays = Rays {
        origins: &o,
        directions: &d,
        tmax: t.as_deref(),
    };
    let bvh = if brute_force {
        None
    } else {
        Some(py.detach(|| mesh.inner.bvh(true)).map_err(to_py)?.bvh)
    };
    let hits = py
        .detach(|| trace_cpu(mesh.mesh(), bvh.as_deref(), &rays))
        .map_err(to_py)?;
    convert::hits(py, hits)
}
