//! `#[repr(C)]` Pod mirrors of the WGSL structs in shaders/common/types.wgsl. Field comments say
//! the same on both sides; `tests/suite/cpu/shaders.rs` checks every offset against what naga reflects.

use bytemuck::{Pod, Zeroable};

pub use crate::bvh::{NodeGpu, TriGpu, NO_PRIM};

pub use crate::scene::{MAX_MATERIALS, MAX_PLANES, MAX_SPHERES};

/// Invocations per workgroup in every pass; dispatch sizes are divided by the same number.
pub const WG: u32 = 64;
/// Workgroups take the work interleaved in SPREAD slices (shaders/common/dispatch.wgsl); every
/// dispatch is padded to a multiple of SPREAD workgroups (`gpu::dispatch::dims`).
pub const SPREAD: u32 = 16;
/// Counters and dispatch arguments per secondary level: level d <= scene::MAX_DEPTH indexes them.
pub const MAX_LEVELS: usize = 16;
const _: () = assert!((crate::scene::MAX_DEPTH as usize) < MAX_LEVELS);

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
    pub reproject: u32, // 1: stale pixels are reprojected and record their surface
    pub hole_base: u32, // first invocation of the primary and resolve passes that traces holes
    pub listed: u32, // 1: the peripheral blocks are schedule_list's, not one per group
    pub units: u32, // listed: how many blocks schedule_list holds
    pub cells: [u32; 2], // degraded: cells (gw x gh pixels) across, down the image
    pub scored: u32, // 1: the gather scores the cycle groups' motion (adaptive refresh)
    pub _pad: u32,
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
    pub holes: u32,               // pixels reprojection left empty, traced this frame
    pub filled: u32,              // gaps reprojection filled from a neighbour
    pub _pad: u32,
}

/// Indirect dispatch arguments; two alternate by level (see types.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq)]
pub struct DispatchArgsGpu {
    pub args: [u32; 3 * MAX_LEVELS], // [3d..3d+3]: workgroups x, y, z for level d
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

const _: () = assert!(std::mem::size_of::<FrameGpu>() == 176);
const _: () = assert!(std::mem::size_of::<SphereGpu>() == 32);
const _: () = assert!(std::mem::size_of::<PlaneGpu>() == 80);
const _: () = assert!(std::mem::size_of::<MaterialGpu>() == 64);
const _: () = assert!(std::mem::size_of::<SceneGpu>() == 3456);
const _: () = assert!(std::mem::size_of::<RayGpu>() == 40);
const _: () = assert!(std::mem::size_of::<ControlGpu>() == 80);
const _: () = assert!(std::mem::size_of::<DispatchArgsGpu>() == 12 * MAX_LEVELS);
const _: () = assert!(std::mem::size_of::<PassInfoGpu>() == 16);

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

const _: () = assert!(std::mem::size_of::<QueryRayGpu>() == 32);
const _: () = assert!(std::mem::size_of::<QueryHitGpu>() == 16);
const _: () = assert!(std::mem::size_of::<QueryGpu>() == 16);
