//! The scene's meshes on the GPU: their combined BVH loaded from the cache or built (and
//! collapsed for the wide walk), sized for the device's bindings, then uploaded.

use crate::bvh::cache::{self, CacheOutcome};
use crate::bvh::{check_packet_nodes, BuildStats, Bvh, Traversal, WideBvh};
use crate::error::Result;
use crate::gpu::mesh::{GpuBvh, MeshChunks};
use crate::gpu::Gpu;
use crate::scene::{Features, Scene};

/// How the scene's BVH was obtained.
#[derive(Debug, Clone, PartialEq)]
pub struct BvhInfo {
    pub stats: BuildStats,
    pub cache: CacheOutcome,
    /// Time to load or build it in this process (and to collapse it, for `Traversal::Wide`).
    pub ms: f64,
    /// Bytes of the GPU buffers.
    pub gpu_bytes: u64,
    /// Storage buffers they occupy: 2 unless the mesh is split over several bindings.
    pub bindings: usize,
}

/// A scene's BVH, ready to upload.
pub struct SceneBvh {
    bvh: Bvh,
    wide: Option<WideBvh>,
    materials: Vec<u32>,
    outcome: CacheOutcome,
    ms: f64,
    /// How the mesh is split over storage bindings (the pipelines are built for it).
    pub chunks: MeshChunks,
}

impl SceneBvh {
    /// The BVH of the scene's meshes (None without any); `max_binding_bytes` overrides the
    /// device's binding size (a debug option).
    pub fn load(
        scene: &Scene,
        features: &Features,
        gpu: &Gpu,
        max_binding_bytes: Option<u64>,
    ) -> Result<Option<SceneBvh>> {
        let Some((m, materials)) = scene.combined_mesh() else {
            return Ok(None);
        };
        let (bvh, outcome, ms) =
            cache::load_or_build(&m, scene.bvh, cache::default_dir().as_deref())?;
        if let Some(f) = features.mesh {
            check_packet_nodes(f.traversal, bvh.nodes.len())?;
        }
        let wide = features
            .mesh
            .is_some_and(|f| f.traversal == Traversal::Wide)
            .then(|| WideBvh::collapse(&bvh))
            .transpose()?;
        let chunks = gpu.mesh_chunks(&bvh, wide.as_ref(), max_binding_bytes)?;
        Ok(Some(SceneBvh {
            bvh,
            wide,
            materials,
            outcome,
            ms,
            chunks,
        }))
    }

    /// Uploads it into the mesh bind group of `layout` (`hardware`: with the device's
    /// acceleration structure for ray queries).
    pub fn upload(
        self,
        gpu: &Gpu,
        layout: &wgpu::BindGroupLayout,
        hardware: bool,
    ) -> Result<(GpuBvh, BvhInfo)> {
        let (w, mats) = (self.wide.as_ref(), Some(self.materials.as_slice()));
        let g = GpuBvh::upload(gpu, layout, &self.bvh, w, mats, self.chunks, hardware)?;
        let info = BvhInfo {
            stats: self.bvh.stats,
            cache: self.outcome,
            // The wide BVH is collapsed from the (cached) BVH2 each time.
            ms: self.ms + self.wide.map_or(0.0, |w| w.stats.collapse_ms),
            gpu_bytes: g.bytes,
            bindings: g.buffer_count(),
        };
        Ok((g, info))
    }
}
