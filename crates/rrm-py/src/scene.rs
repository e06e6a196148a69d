use crate::convert;
use crate::errors::to_py;
use crate::mesh::PyMesh;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use rrm_core::scene::{self, registry, Scene};

fn depth_arg(depth: Option<i64>) -> PyResult<Option<u32>> {
    depth
        .map(|d| {
            u32::try_from(d).map_err(|_| {
                PyValueError::new_err(format!(
                    "depth must be in 0..={}, got {d}",
                    scene::MAX_DEPTH
                ))
            })
        })
        .transpose()
}

// The constructors' literal defaults (literals, so help() shows them) are the registry's.
const _: () = assert!(
    registry::WHITTED.depth == 3
        && registry::BUNNY_MIRROR.depth == 2
        && registry::RAIN_BODIES == 50
        && registry::RAIN_SEED == 0
);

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

    /// The built-in scene `name` (`rrm.scenes.registry()`) at `depth` (None: its own), around
    /// `mesh` where it has one (None: its own, the bunny read from the models folder by the
    /// OBJ reader, or the procedural mesh). A mesh scene at depth 0 stands on the floor,
    /// above 0 beside a mirror sphere.
    #[staticmethod]
    #[pyo3(signature = (name, depth = None, mesh = None))]
    fn builtin(
        py: Python<'_>,
        name: &str,
        depth: Option<i64>,
        mesh: Option<PyRef<'_, PyMesh>>,
    ) -> PyResult<Self> {
        let b = registry::find(name).map_err(to_py)?;
        let depth = depth_arg(depth)?;
        let m = mesh.as_ref().map(|m| m.mesh().clone());
        let mut s = py.detach(|| b.build(depth, m.as_deref())).map_err(to_py)?;
        if let Some(m) = &mesh {
            s.bvh = m.params();
        }
        Ok(PyScene { inner: s })
    }

    /// The paper's Fig. 11c: `mesh` (scaled to stand 1 unit tall) on a checkered floor, depth 0.
    #[staticmethod]
    fn mesh_floor(mesh: &PyMesh) -> Self {
        let mut s = scene::mesh_floor(mesh.mesh());
        s.bvh = mesh.params();
        PyScene { inner: s }
    }

    /// The physics scene: `mesh` on the floor with `bodies` balls held above it (random for
    /// `seed`), to be dropped by `rrm.physics.World`.
    #[staticmethod]
    #[pyo3(signature = (mesh, bodies = 50, seed = 0))]
    fn mesh_rain(mesh: &PyMesh, bodies: i64, seed: u64) -> PyResult<Self> {
        let n = usize::try_from(bodies)
            .map_err(|_| PyValueError::new_err(format!("bodies must be >= 1, got {bodies}")))?;
        let mut s = scene::mesh_rain(mesh.mesh(), n, seed).map_err(crate::errors::to_py)?;
        s.bvh = mesh.params();
        Ok(PyScene { inner: s })
    }

    /// `mesh` beside a mirror sphere, so secondary rays hit it; `depth` >= 1.
    #[staticmethod]
    #[pyo3(signature = (mesh, depth = 2))]
    fn mesh_mirror(mesh: &PyMesh, depth: i64) -> PyResult<Self> {
        let max = i64::from(scene::MAX_DEPTH);
        if !(1..=max).contains(&depth) {
            return Err(PyValueError::new_err(format!(
                "depth must be in 1..={max}, got {depth}"
            )));
        }
        let mut s = scene::mesh_mirror(mesh.mesh(), depth as u32);
        s.bvh = mesh.params();
        Ok(PyScene { inner: s })
    }

    /// A copy with other mesh settings: `traversal` "stack" | "stackless" | "wide" (the BVH
    /// collapsed to four wide with quantised boxes; bounds "aabb" only) | "hardware" (ray
    /// queries through the device's acceleration structure) | "packet" (the primary pass's
    /// camera and shadow rays four to an invocation, the stack for secondary rays) |
    /// "interval" (the same, entering inner nodes by one interval test of the four rays) |
    /// "subgroup" (the primary pass's rays a subgroup at a time) | "auto" (or None: the faster
    /// one on the device's kind, measured in BENCHMARKS.md; `stats()["bvh"]["traversal_by_pass"]`
    /// says what each pass walks with), and the BVH's `bounds` "aabb" | "sphere", `leaf_size`
    /// and `bins`.
    #[pyo3(signature = (*, traversal = None, bounds = None, leaf_size = None, bins = None))]
    fn with_mesh_options(
        &self,
        traversal: Option<&str>,
        bounds: Option<&str>,
        leaf_size: Option<i64>,
        bins: Option<i64>,
    ) -> PyResult<Self> {
        let mut s = self.inner.clone();
        s.traversal = crate::mesh::traversal(traversal)?;
        let p = s.bvh;
        s.bvh = crate::mesh::build_params(
            leaf_size.unwrap_or(i64::from(p.leaf_size)),
            bounds.unwrap_or(p.bounds.name()),
            bins.unwrap_or(i64::from(p.bins)),
        )?;
        Ok(PyScene { inner: s })
    }

    /// Triangles over all meshes.
    #[getter]
    fn triangles(&self) -> usize {
        self.inner
            .meshes
            .iter()
            .map(|m| m.mesh.triangle_count())
            .sum()
    }

    /// All meshes as one, in world coordinates (as rendered); None without a mesh.
    #[getter]
    fn mesh(&self) -> Option<PyMesh> {
        self.inner
            .combined_mesh()
            .map(|(m, _)| PyMesh::wrap(m, self.inner.bvh))
    }

    /// The spheres as (name, centre, radius).
    #[getter]
    fn spheres(&self) -> Vec<(String, [f32; 3], f32)> {
        convert::spheres(&self.inner)
    }

    /// The scene's camera, as the keywords of `Renderer.set_camera`.
    #[getter]
    fn camera<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::camera(py, &self.inner.camera)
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
        let chunks = rrm_core::gpu::mesh::MeshChunks::default();
        rrm_core::render::constants(&self.inner.features(), chunks)
    }

    /// The whole scene as bytes (meshes included): `Scene.from_bytes` reads it back, in this
    /// process or another; a file of it (`.rrmscene`) opens in `rrm view --scene FILE`.
    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.inner.to_bytes())
    }

    /// The scene `to_bytes` wrote; ValueError for anything else.
    #[staticmethod]
    fn from_bytes(data: &[u8]) -> PyResult<Self> {
        let inner = Scene::from_bytes(data).map_err(crate::errors::to_py)?;
        Ok(PyScene { inner })
    }

    /// Pickling (multiprocessing, `rrm.view` in a child process) goes through `to_bytes`.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let py = slf.py();
        Ok((
            slf.get_type().getattr("from_bytes")?,
            (slf.get().to_bytes(py),),
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene(spheres={}, planes={}, meshes={}, depth={})",
            self.inner.spheres.len(),
            self.inner.planes.len(),
            self.inner.meshes.len(),
            self.inner.max_depth
        )
    }
}
