//! A mesh as a long-lived object answers ray queries: its BVH built (or loaded from the disk
//! cache) on first use for the current build parameters, uploaded once per device, and one
//! tracer per device for the whole process. What `rrm.Mesh` and `rrm.trace` hold, for any
//! program.

use super::{Hits, Rays, Tracer};
use crate::bvh::cache::{self, CacheOutcome};
use crate::bvh::{BuildParams, Bvh, Traversal};
use crate::error::Result;
use crate::gpu::mesh::GpuBvh;
use crate::mesh::Mesh;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard, OnceLock, PoisonError};

/// The BVH a mesh was last built with, and how it was obtained.
#[derive(Clone)]
pub struct Built {
    pub bvh: Arc<Bvh>,
    pub cache: CacheOutcome,
    /// Time to build or load it, ms.
    pub ms: f64,
}

/// A mesh with its BVH and GPU uploads cached.
pub struct CachedMesh {
    mesh: Arc<Mesh>,
    params: Mutex<BuildParams>,
    built: Mutex<Option<Built>>,
    /// Per device selector, build parameters and traversal (the stack and stackless walks
    /// share one upload, keyed as the stack).
    uploads: Mutex<HashMap<(String, BuildParams, Traversal), Arc<GpuBvh>>>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The process's tracer for a device selector, opened on first use and shared by every mesh.
pub fn shared_tracer(device: &str) -> Result<Arc<Tracer>> {
    static TRACERS: OnceLock<Mutex<HashMap<String, Arc<Tracer>>>> = OnceLock::new();
    let mut m = lock(TRACERS.get_or_init(Default::default));
    if let Some(t) = m.get(device) {
        return Ok(t.clone());
    }
    let t = Arc::new(Tracer::new(device)?);
    m.insert(device.to_string(), t.clone());
    Ok(t)
}

impl CachedMesh {
    pub fn new(mesh: Arc<Mesh>, params: BuildParams) -> Self {
        CachedMesh {
            mesh,
            params: Mutex::new(params),
            built: Mutex::new(None),
            uploads: Mutex::new(HashMap::new()),
        }
    }

    pub fn mesh(&self) -> &Arc<Mesh> {
        &self.mesh
    }

    pub fn params(&self) -> BuildParams {
        *lock(&self.params)
    }

    /// Later builds, scenes and queries use `params`; the next use rebuilds (or loads) the BVH.
    pub fn set_params(&self, params: BuildParams) -> Result<()> {
        params.validate()?;
        *lock(&self.params) = params;
        *lock(&self.built) = None;
        Ok(())
    }

    /// The BVH for the current parameters, built or loaded from the disk cache (when
    /// `use_disk_cache`) on first use.
    pub fn bvh(&self, use_disk_cache: bool) -> Result<Built> {
        let p = self.params();
        let mut b = lock(&self.built);
        if let Some(built) = b.as_ref().filter(|b| b.bvh.params == p) {
            return Ok(built.clone());
        }
        let dir = use_disk_cache.then(cache::default_dir).flatten();
        let (bvh, outcome, ms) = cache::load_or_build(&self.mesh, p, dir.as_deref())?;
        let built = Built {
            bvh: Arc::new(bvh),
            cache: outcome,
            ms,
        };
        *b = Some(built.clone());
        Ok(built)
    }

    /// The BVH uploaded to `tracer`'s device for `traversal`.
    fn uploaded(
        &self,
        tracer: &Tracer,
        device: &str,
        bvh: &Bvh,
        traversal: Traversal,
    ) -> Result<Arc<GpuBvh>> {
        // The stack, stackless and both packet walks read the same upload.
        let kind = match traversal {
            Traversal::Stackless
            | Traversal::Subgroup
            | Traversal::Packet
            | Traversal::Interval => Traversal::Stack,
            t => t,
        };
        let key = (device.to_string(), bvh.params, kind);
        let mut m = lock(&self.uploads);
        if let Some(g) = m.get(&key) {
            return Ok(g.clone());
        }
        let g = Arc::new(tracer.upload(bvh, kind)?);
        m.insert(key, g.clone());
        Ok(g)
    }

    /// Closest hits of `rays` on the device `device` (a selector of `Gpu::open`). With
    /// `coherent` (neighbouring rays next to each other, as an image's rays in row order),
    /// "auto" (None) picks the device's walk for coherent rays; the hits are the same either way.
    pub fn trace(
        &self,
        device: &str,
        traversal: Option<Traversal>,
        coherent: bool,
        rays: &Rays,
    ) -> Result<Hits> {
        rays.validate()?;
        let tracer = shared_tracer(device)?;
        let bvh = self.bvh(true)?.bvh;
        let traversal = traversal.unwrap_or_else(|| match coherent {
            true => tracer.gpu.coherent_query_traversal(),
            false => tracer.gpu.default_traversal(),
        });
        let g = self.uploaded(&tracer, device, &bvh, traversal)?;
        tracer.trace(&bvh, &g, Some(traversal), rays)
    }
}
