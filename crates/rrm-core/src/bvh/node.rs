//! The flattened BVH's node and triangle, laid out as the GPU reads them (shaders/common/mesh.wgsl
//! declares the same structs; `tests/suite/cpu/shaders.rs` checks every offset through naga).

use bytemuck::{Pod, Zeroable};

/// A flattened BVH node (32 bytes), depth-first: the left child of an inner node is the next node.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq, Default)]
pub struct NodeGpu {
    pub lo: [f32; 3], // box min corner, or the bounding sphere's centre
    pub escape: u32,  // the node after this subtree (stackless traversal goes there on a miss)
    pub hi: [f32; 3], // box max corner, or x: the bounding sphere's radius
    pub packed: u32, // leaf: first triangle << LEAF_COUNT_BITS | count; inner: right child << LEAF_COUNT_BITS
}

/// A triangle in BVH order (48 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq, Default)]
pub struct TriGpu {
    pub v0: [f32; 3],
    pub prim: u32, // index of the face in its mesh, as ray queries report it
    pub v1: [f32; 3],
    pub material: u32, // material index
    pub v2: [f32; 3],
    pub _pad: u32,
}

/// The face index of a miss.
pub const NO_PRIM: u32 = u32::MAX;

const _: () = assert!(std::mem::size_of::<NodeGpu>() == 32);
const _: () = assert!(std::mem::size_of::<TriGpu>() == 48);
