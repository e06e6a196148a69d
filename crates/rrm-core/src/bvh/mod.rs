//! Bounding volume hierarchies over triangle meshes: a binned SAH build, the depth-first layout
//! with escape indices the GPU traverses, an on-disk cache, and a CPU traversal for tests.

mod build;
pub mod cache;
mod node;
pub mod traverse;
pub mod wide;

use crate::error::{invalid, Result};
use crate::mesh::Mesh;
pub use node::{NodeGpu, TriGpu, NO_PRIM};
pub use wide::{WideBvh, WideNodeGpu};

/// Bits of `NodeGpu::packed` that hold a leaf's triangle count.
pub const LEAF_COUNT_BITS: u32 = 4;
pub const MAX_LEAF_SIZE: u32 = (1 << LEAF_COUNT_BITS) - 1;
pub const MAX_BINS: usize = 32;
/// Entries of the GPU's traversal stack: the build bounds every tree's depth below it.
pub const STACK_SIZE: u32 = 64;
/// Rays in a packet of `Traversal::Packet` and `Interval`, one invocation's
/// (shaders/common/mesh_packet.wgsl holds them in the components of a vec4, so it is 4); a stack
/// entry is node << PACKET_RAYS | the packet's mask, which bounds the nodes of a packet-walked
/// BVH.
pub const PACKET_RAYS: u32 = 4;
const MAX_PACKET_NODES: usize = 1 << (32 - PACKET_RAYS);

/// Fails, naming the limit, when `traversal` is the packet walk and its stack entries cannot
/// address a tree of `nodes` nodes (over 268M: beyond what four bindings hold on most devices).
pub fn check_packet_nodes(traversal: Traversal, nodes: usize) -> Result<()> {
    if traversal.in_packets() && nodes > MAX_PACKET_NODES {
        return Err(invalid(format!(
            "traversal '{}' addresses at most {MAX_PACKET_NODES} BVH nodes, this mesh has \
             {nodes}: use 'stack'",
            traversal.name()
        )));
    }
    Ok(())
}

/// What bounds each node: boxes, or the bounding spheres the paper's framework used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Bounds {
    Aabb,
    Sphere,
}

/// How the GPU walks the tree: an ordered stack (nearer child first), stackless through the
/// escape indices (the paper's layout), the tree collapsed to four wide with quantised child
/// boxes (`wide`, ordered like the stack), the device's own acceleration structure through
/// ray queries (the RT cores of a GPU that has them; `Gpu::ray_queries` says whether it can), or
/// packets of coherent rays (`rrm.trace(coherent=True)`, the renderer's primary pass; the stack
/// walk for the others): `subgroup`, the lanes of a subgroup walking the tree together
/// (`Gpu::subgroups`), or `packet`, PACKET_RAYS rays in each invocation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Traversal {
    Stack,
    Stackless,
    Wide,
    Hardware,
    Subgroup,
    Packet,
    /// The packet walk entering inner nodes by one interval test of its four rays.
    Interval,
}

impl Bounds {
    pub fn parse(s: &str) -> Result<Bounds> {
        match s {
            "aabb" | "box" => Ok(Bounds::Aabb),
            "sphere" => Ok(Bounds::Sphere),
            _ => Err(invalid(format!(
                "bounds must be 'aabb' or 'sphere', got '{s}'"
            ))),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Bounds::Aabb => "aabb",
            Bounds::Sphere => "sphere",
        }
    }
}

impl Traversal {
    pub fn parse(s: &str) -> Result<Traversal> {
        match s {
            "stack" => Ok(Traversal::Stack),
            "stackless" | "escape" => Ok(Traversal::Stackless),
            "wide" => Ok(Traversal::Wide),
            "hardware" => Ok(Traversal::Hardware),
            "subgroup" => Ok(Traversal::Subgroup),
            "packet" => Ok(Traversal::Packet),
            "interval" => Ok(Traversal::Interval),
            _ => Err(invalid(format!(
                "traversal must be 'stack', 'stackless', 'wide', 'hardware', 'subgroup', \
                 'packet' or 'interval', got '{s}'"
            ))),
        }
    }
    /// A traversal or "auto" (None: the device kind's faster one, `Gpu::default_traversal`, or
    /// for coherent rays `Gpu::coherent_traversal`).
    pub fn parse_choice(s: &str) -> Result<Option<Traversal>> {
        match s {
            "auto" => Ok(None),
            _ => Traversal::parse(s).map(Some).map_err(|_| {
                invalid(format!(
                    "traversal must be 'auto', 'stack', 'stackless', 'wide', 'hardware', \
                     'subgroup', 'packet' or 'interval', got '{s}'"
                ))
            }),
        }
    }
    /// The walk of rays that are not coherent (the renderer's secondary rays): the packet
    /// walks' is the stack, every other traversal's is itself.
    pub fn incoherent(self) -> Traversal {
        match self {
            Traversal::Subgroup | Traversal::Packet | Traversal::Interval => Traversal::Stack,
            t => t,
        }
    }
    /// The walks of four rays in one invocation (shaders/common/mesh_packet.wgsl).
    pub fn in_packets(self) -> bool {
        matches!(self, Traversal::Packet | Traversal::Interval)
    }
    pub fn name(self) -> &'static str {
        match self {
            Traversal::Stack => "stack",
            Traversal::Stackless => "stackless",
            Traversal::Wide => "wide",
            Traversal::Hardware => "hardware",
            Traversal::Subgroup => "subgroup",
            Traversal::Packet => "packet",
            Traversal::Interval => "interval",
        }
    }
}

/// How a pipeline traces a mesh: the walk and the node bounds it was compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MeshFeatures {
    pub traversal: Traversal,
    pub bounds: Bounds,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct BuildParams {
    /// Most triangles in a leaf (1..=15); the SAH may stop earlier.
    pub leaf_size: u32,
    pub bounds: Bounds,
    /// SAH bins per axis (2..=32).
    pub bins: u32,
}

impl Default for BuildParams {
    fn default() -> Self {
        BuildParams {
            leaf_size: 4,
            bounds: Bounds::Aabb,
            bins: 16,
        }
    }
}

impl BuildParams {
    pub fn validate(&self) -> Result<()> {
        if !(1..=MAX_LEAF_SIZE).contains(&self.leaf_size) {
            return Err(invalid(format!(
                "leaf_size must be in 1..={MAX_LEAF_SIZE}, got {}",
                self.leaf_size
            )));
        }
        if !(2..=MAX_BINS as u32).contains(&self.bins) {
            return Err(invalid(format!(
                "bins must be in 2..={MAX_BINS}, got {}",
                self.bins
            )));
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BuildStats {
    pub build_ms: f64,
    /// (sum of inner-node areas + sum of leaf area x triangles) / root area, C_trav = C_int = 1,
    /// with box areas whatever the node bounds.
    pub sah_cost: f64,
    pub nodes: u32,
    pub leaves: u32,
    pub max_depth: u32,
    pub triangles: u32,
}

/// A flattened BVH: nodes in depth-first order and the triangles in leaf order.
#[derive(Debug, Clone, PartialEq)]
pub struct Bvh {
    pub nodes: Vec<NodeGpu>,
    pub tris: Vec<TriGpu>,
    pub params: BuildParams,
    pub stats: BuildStats,
}

impl Bvh {
    /// Builds on every core the process may use (the tree does not depend on how many).
    pub fn build(mesh: &Mesh, params: BuildParams) -> Result<Bvh> {
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        Self::build_on(mesh, params, threads)
    }

    /// Builds on `threads` threads at most.
    pub fn build_on(mesh: &Mesh, params: BuildParams, threads: usize) -> Result<Bvh> {
        params.validate()?;
        let (nodes, tris, stats) = build::build(mesh, params, threads);
        Ok(Bvh {
            nodes,
            tris,
            params,
            stats,
        })
    }

    /// Bytes the GPU buffers take.
    pub fn gpu_bytes(&self) -> u64 {
        (self.nodes.len() * std::mem::size_of::<NodeGpu>()
            + self.tris.len() * std::mem::size_of::<TriGpu>()) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::icosphere;

    fn check_structure(b: &Bvh) {
        let n = b.nodes.len() as u32;
        assert_eq!(b.nodes[0].escape, n, "the root's escape is the end");
        let mut seen = vec![0u32; b.tris.len()];
        for (i, node) in b.nodes.iter().enumerate() {
            let count = node.packed & MAX_LEAF_SIZE;
            let first = node.packed >> LEAF_COUNT_BITS;
            assert!(node.escape > i as u32 && node.escape <= n);
            if count > 0 {
                assert!(count <= b.params.leaf_size);
                assert_eq!(node.escape, i as u32 + 1, "a leaf's subtree is itself");
                for t in first..first + count {
                    seen[t as usize] += 1;
                }
            } else {
                // The right child starts where the left child's subtree ends.
                assert_eq!(first, b.nodes[i + 1].escape);
                assert_eq!(b.nodes[first as usize].escape, node.escape);
            }
        }
        assert!(seen.iter().all(|&s| s == 1), "every triangle in one leaf");
    }

    #[test]
    fn builds_a_valid_depth_first_tree() {
        for bounds in [Bounds::Aabb, Bounds::Sphere] {
            for leaf_size in [1, 4, 15] {
                let b = Bvh::build(
                    &icosphere(3),
                    BuildParams {
                        leaf_size,
                        bounds,
                        ..Default::default()
                    },
                )
                .unwrap();
                check_structure(&b);
                assert_eq!(b.stats.nodes, b.nodes.len() as u32);
                assert_eq!(b.stats.nodes, 2 * b.stats.leaves - 1);
                assert!(b.stats.sah_cost > 1.0 && b.stats.sah_cost < 200.0);
            }
        }
    }

    #[test]
    fn coincident_centroids_still_respect_the_leaf_size() {
        // 40 copies of one triangle: no SAH split separates them.
        let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let m = Mesh::new(v, vec![[0, 1, 2]; 40]).unwrap();
        let b = Bvh::build(&m, BuildParams::default()).unwrap();
        check_structure(&b);
        assert!(b.stats.max_depth < 64);
    }

    #[test]
    fn the_tree_does_not_depend_on_the_threads() {
        // Large enough for subtree tasks at every task depth (build::TASK_MIN triangles), and a
        // pile of coincident triangles whose tasks split at the object median.
        let pile = Mesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            vec![[0, 1, 2]; 20_000],
        )
        .unwrap();
        for m in [crate::mesh::procedural::lumpy_torus(320, 160), pile] {
            let one = Bvh::build_on(&m, BuildParams::default(), 1).unwrap();
            check_structure(&one);
            for threads in [2, 3, 8] {
                let b = Bvh::build_on(&m, BuildParams::default(), threads).unwrap();
                assert_eq!(b.nodes, one.nodes, "{threads} threads");
                assert_eq!(b.tris, one.tris, "{threads} threads");
                let strip = |s: BuildStats| BuildStats { build_ms: 0.0, ..s };
                assert_eq!(strip(b.stats), strip(one.stats), "{threads} threads");
            }
        }
    }

    #[test]
    fn rejects_bad_parameters() {
        let m = icosphere(0);
        for p in [
            BuildParams {
                leaf_size: 0,
                ..Default::default()
            },
            BuildParams {
                leaf_size: 16,
                ..Default::default()
            },
            BuildParams {
                bins: 1,
                ..Default::default()
            },
        ] {
            assert!(Bvh::build(&m, p).is_err());
        }
    }
}
