//! `#[repr(C)]` Pod mirrors of the WGSL structs in shaders/common/types.wgsl. Field comments say
//! the same on both sides; `tests/shaders.rs` checks every offset against what naga reflects.

use bytemuck::{Pod, Zeroable};

pub const WG: u32 = 64;
pub const MAX_SPHERES: usize = crate::scene::MAX_SPHERES;
pub const MAX_PLANES: usize = crate::scene::MAX_PLANES;
pub const MAX_MATERIALS: usize = crate::scene::MAX_MATERIALS;
pub const MAX_LEVELS: usize = 16;
pub const FIXED_SCALE: f32 = 65536.0;
pub const FIXED_MAX: f32 = 1024.0;
pub const MIN_WEIGHT: f32 = 0.001;

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct FrameGpu {
    pub eye: [f32; 4],          // xyz camera position
    pub corner: [f32; 4], // xyz direction from the eye to the top-left corner of the image plane
    pub du: [f32; 4],     // xyz image-plane step per pixel to the right
    pub dv: [f32; 4],     // xyz image-plane step per pixel downwards
    pub size: [u32; 2],   // image width, height in pixels
    pub block: [u32; 2],  // pixel block (work unit) width, height in pixels
    pub blocks: [u32; 2], // blocks across, down the image
    pub group: [u32; 2],  // cycle group width, height in blocks (N = x * y)
    pub groups: [u32; 2], // cycle groups across, down the image
    pub cell: [u32; 2],   // block inside every cycle group traced this frame
    pub fovea_origin: [i32; 2], // top-left block of the foveal rectangle (may be off screen)
    pub fovea_size: [u32; 2], // foveal rectangle in blocks; 0 x 0 for none
    pub frame: u32,       // frame index written to last_refresh
    pub queue_capacity: u32, // rays each secondary queue holds
    pub mode: u32, // 0 RRM; 1 spatial-degradation baseline (cell = traced pixel in each group-sized cell)
    pub upsample: u32, // baseline upsample: 0 nearest, 1 blur (tent filter)
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct SphereGpu {
    pub center_radius: [f32; 4], // xyz centre, w radius
    pub material: [u32; 4],      // x material index
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct PlaneGpu {
    pub origin: [f32; 4],   // xyz centre
    pub normal: [f32; 4],   // xyz unit normal
    pub u: [f32; 4],        // xyz unit tangent, w half extent along it
    pub v: [f32; 4],        // xyz unit tangent, w half extent along it
    pub material: [u32; 4], // x material index
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct MaterialGpu {
    pub albedo: [f32; 4],  // rgb colour; w checker square size (0: plain)
    pub albedo2: [f32; 4], // rgb second checker colour
    pub coef: [f32; 4],    // x ambient, y diffuse, z specular, w shininess
    pub optics: [f32; 4],  // x mirror reflectivity, y transparency, z index of refraction
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct SceneGpu {
    pub light_pos: [f32; 4],   // xyz point light position
    pub light_color: [f32; 4], // rgb intensity
    pub sky_top: [f32; 4],     // rgb sky colour straight up
    pub sky_horizon: [f32; 4], // rgb sky colour at the horizon
    pub spheres: [SphereGpu; MAX_SPHERES],
    pub planes: [PlaneGpu; MAX_PLANES],
    pub materials: [MaterialGpu; MAX_MATERIALS],
}

/// A queued secondary ray; only its size matters on the host.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct RayGpu {
    pub o: [f32; 3],
    pub d: [f32; 3],
    pub w: [f32; 3], // throughput: the weight of this ray's colour in its pixel
    pub pixel: u32,  // row-major pixel index
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct ControlGpu {
    pub count: [u32; MAX_LEVELS], // [d]: rays queued for secondary level d
    pub dropped: u32,             // rays lost to a full queue
    pub _pad: [u32; 3],
}

/// Indirect dispatch arguments; two alternate by level (see types.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct DispatchArgsGpu {
    pub args: [u32; 48], // [3d..3d+3]: workgroups x, y, z for level d
}

impl DispatchArgsGpu {
    /// Every level at (0, 1, 1): the producers count x up.
    pub fn reset() -> Self {
        let mut a = DispatchArgsGpu::zeroed();
        for d in 0..MAX_LEVELS {
            a.args[3 * d + 1] = 1;
            a.args[3 * d + 2] = 1;
        }
        a
    }

    pub fn offset(level: u32) -> u64 {
        12 * u64::from(level)
    }
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct PassInfoGpu {
    pub level: u32, // the secondary level this pass traces
    pub _pad: [u32; 3],
}

const _: () = assert!(std::mem::size_of::<FrameGpu>() == 144);
const _: () = assert!(std::mem::size_of::<SphereGpu>() == 32);
const _: () = assert!(std::mem::size_of::<PlaneGpu>() == 80);
const _: () = assert!(std::mem::size_of::<MaterialGpu>() == 64);
const _: () = assert!(std::mem::size_of::<SceneGpu>() == 3456);
const _: () = assert!(std::mem::size_of::<RayGpu>() == 40);
const _: () = assert!(std::mem::size_of::<ControlGpu>() == 80);
const _: () = assert!(std::mem::size_of::<DispatchArgsGpu>() == 192);
const _: () = assert!(std::mem::size_of::<PassInfoGpu>() == 16);

fn v4(v: glam::Vec3, w: f32) -> [f32; 4] {
    [v.x, v.y, v.z, w]
}

impl SceneGpu {
    pub fn from_scene(s: &crate::scene::Scene) -> Self {
        let mut g = SceneGpu::zeroed();
        g.light_pos = v4(s.light.position, 1.0);
        g.light_color = v4(s.light.color, 0.0);
        g.sky_top = v4(s.sky_top, 0.0);
        g.sky_horizon = v4(s.sky_horizon, 0.0);
        for (dst, sp) in g.spheres.iter_mut().zip(&s.spheres) {
            dst.center_radius = v4(sp.center, sp.radius);
            dst.material = [sp.material as u32, 0, 0, 0];
        }
        for (dst, p) in g.planes.iter_mut().zip(&s.planes) {
            dst.origin = v4(p.origin, 1.0);
            dst.normal = v4(p.normal(), 0.0);
            dst.u = v4(p.u.normalize(), p.half_extent.0);
            dst.v = v4(p.v.normalize(), p.half_extent.1);
            dst.material = [p.material as u32, 0, 0, 0];
        }
        for (dst, m) in g.materials.iter_mut().zip(&s.materials) {
            let (c2, size) = m.checker.unwrap_or((m.albedo, 0.0));
            dst.albedo = v4(m.albedo, size);
            dst.albedo2 = v4(c2, 0.0);
            dst.coef = [m.ambient, m.diffuse, m.specular, m.shininess];
            dst.optics = [m.reflectivity, m.transparency, m.ior, 0.0];
        }
        g
    }
}

/// A flattened BVH node (32 bytes), depth-first: the left child of an inner node is the next node.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq, Default)]
pub struct NodeGpu {
    pub lo: [f32; 3], // box min corner, or the bounding sphere's centre
    pub escape: u32,  // the node after this subtree (stackless traversal goes there on a miss)
    pub hi: [f32; 3], // box max corner, or x: the bounding sphere's radius
    pub packed: u32,  // leaf: first triangle << 4 | count (1..=15); inner: right child << 4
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

/// A ray query (32 bytes), shaders/trace.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq, Default)]
pub struct QueryRayGpu {
    pub o: [f32; 3],
    pub tmax: f32, // along the given direction, as the caller measures t
    pub d: [f32; 3],
    pub _pad: u32,
}

/// A ray query's answer (16 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq, Default)]
pub struct QueryHitGpu {
    pub t: f32,    // along the given direction; -1 for a miss (the host turns it into inf)
    pub prim: u32, // face index, NO_PRIM for a miss
    pub u: f32,    // barycentric weight of v1
    pub v: f32,    // barycentric weight of v2
}

/// A ray-query batch (uniform, 16 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq, Default)]
pub struct QueryGpu {
    pub count: u32, // rays in this batch
    pub _pad: [u32; 3],
}

pub const NO_PRIM: u32 = u32::MAX;
pub const QUERY_WG: u32 = 64;

const _: () = assert!(std::mem::size_of::<QueryRayGpu>() == 32);
const _: () = assert!(std::mem::size_of::<QueryHitGpu>() == 16);
const _: () = assert!(std::mem::size_of::<QueryGpu>() == 16);
const _: () = assert!(std::mem::size_of::<NodeGpu>() == 32);
const _: () = assert!(std::mem::size_of::<TriGpu>() == 48);
