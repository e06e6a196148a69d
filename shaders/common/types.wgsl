// Shared declarations for every pass. The Rust mirrors live in crates/rrm-core/src/gpu/types.rs;
// a test checks these offsets against them through naga.

// Scene features: each pipeline is specialised to its scene (crates/rrm-core/src/gpu/pipelines.rs),
// so a scene without refraction or with depth 0 compiles none of that code.
override MAX_DEPTH: u32 = 0u;
override NUM_SPHERES: u32 = 0u;
override NUM_PLANES: u32 = 0u;
override HAS_REFLECTION: bool = false;
override HAS_REFRACTION: bool = false;
override SHADOWS: bool = true;
// The persistent buffer's byte order: B, G, R, A where a window's surface wants it
// (Renderer::with_gpu_order), R, G, B, A otherwise; not a scene feature.
override BGRA: bool = false;

// The constants (WG, MAX_SPHERES, FIXED_SCALE, RESOLVED, ...) come from the Rust prelude
// (crates/rrm-core/src/gpu/prelude.rs), where each is documented.

// One frame's schedule and camera (uniform, 176 bytes).
struct Frame {
    eye: vec4<f32>,            // xyz camera position
    corner: vec4<f32>,         // xyz direction from the eye to the top-left corner of the image plane
    du: vec4<f32>,             // xyz image-plane step per pixel to the right
    dv: vec4<f32>,             // xyz image-plane step per pixel downwards
    size: vec2<u32>,           // image width, height in pixels
    block: vec2<u32>,          // pixel block (work unit) width, height in pixels
    blocks: vec2<u32>,         // blocks across, down the image
    group: vec2<u32>,          // cycle group width, height in blocks (N = x * y)
    groups: vec2<u32>,         // cycle groups across, down the image
    cell: vec2<u32>,           // block inside every cycle group traced this frame
    fovea_origin: vec2<i32>,   // top-left block of the foveal rectangle (may be off screen)
    fovea_size: vec2<u32>,     // foveal rectangle in blocks; 0 x 0 for none
    frame: u32,                // frame index written to last_refresh
    queue_capacity: u32,       // rays each secondary queue holds
    mode: u32,                 // 0 RRM; 1 spatial-degradation baseline (cell = traced pixel in each group-sized cell)
    upsample: u32,             // baseline upsample: 0 nearest, 1 blur (tent filter)
    reproject: u32,            // 1: stale pixels are reprojected and record their surface
    hole_base: u32,            // first invocation of the primary and resolve passes that traces holes
    listed: u32,               // 1: the peripheral blocks are schedule_list's, not one per group
    units: u32,                // listed: how many blocks schedule_list holds
    cells: vec2<u32>,          // degraded: cells (gw x gh pixels) across, down the image
    scored: u32,               // 1: the gather scores the cycle groups' motion (adaptive refresh)
    _pad: u32,
}

struct Sphere {
    center_radius: vec4<f32>,  // xyz centre, w radius
    material: vec4<u32>,       // x material index
}

// A finite rectangle: origin + a*u + b*v with |a| <= u.w and |b| <= v.w.
struct Plane {
    origin: vec4<f32>,         // xyz centre
    normal: vec4<f32>,         // xyz unit normal
    u: vec4<f32>,              // xyz unit tangent, w half extent along it
    v: vec4<f32>,              // xyz unit tangent, w half extent along it
    material: vec4<u32>,       // x material index
}

struct Material {
    albedo: vec4<f32>,         // rgb colour; w checker square size (0: plain)
    albedo2: vec4<f32>,        // rgb second checker colour
    coef: vec4<f32>,           // x ambient, y diffuse, z specular, w shininess
    optics: vec4<f32>,         // x mirror reflectivity, y transparency, z index of refraction
}

// Scene constants (uniform, 1920 bytes).
struct Scene {
    light_pos: vec4<f32>,      // xyz point light position
    light_color: vec4<f32>,    // rgb intensity
    sky_top: vec4<f32>,        // rgb sky colour straight up
    sky_horizon: vec4<f32>,    // rgb sky colour at the horizon
    spheres: array<Sphere, MAX_SPHERES>,
    planes: array<Plane, MAX_PLANES>,
    materials: array<Material, MAX_MATERIALS>,
}

// A queued secondary ray (40 bytes, scalars only so the array packs tightly).
struct Ray {
    ox: f32, oy: f32, oz: f32,
    dx: f32, dy: f32, dz: f32,
    wr: f32, wg: f32, wb: f32, // throughput: the weight of this ray's colour in its pixel
    pixel: u32,                // row-major pixel index
}

// Ray counters, shared by all passes of a frame.
struct Control {
    count: array<atomic<u32>, MAX_LEVELS>,    // [d]: rays queued for secondary level d
    dropped: atomic<u32>,                     // rays lost to a full queue
    holes: atomic<u32>,                       // pixels reprojection left empty, traced this frame
    filled: atomic<u32>,                      // gaps reprojection filled from a neighbour
    _pad0: u32,
}

// Indirect dispatch arguments, [3d..3d+3] = workgroups x, y, z for level d. Two of these
// alternate by level: a pass cannot bind as storage the buffer it was dispatched from.
struct DispatchArgs {
    args: array<atomic<u32>, 3u * MAX_LEVELS>,
}

struct PassInfo {
    level: u32,                // the secondary level this pass traces
    _pad0: u32, _pad1: u32, _pad2: u32,
}

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> scene: Scene;

@group(1) @binding(0) var<storage, read_write> pixels: array<u32>;         // persistent RGBA8, never cleared
@group(1) @binding(1) var<storage, read_write> last_refresh: array<u32>;   // frame each pixel was last traced
@group(1) @binding(2) var<storage, read_write> accum: array<atomic<u32>>;  // 3 fixed-point channels per pixel
@group(1) @binding(3) var<storage, read_write> surface: array<vec4<f32>>;  // what each pixel shows (surface.wgsl)
@group(1) @binding(4) var<storage, read_write> holes: array<u32>;          // this frame's holes, x | y << 16
// The listed blocks of this frame (graded rates: schedule/rates.rs): one bit per block, then the
// blocks, bx | by << 16.
@group(1) @binding(5) var<storage, read_write> schedule_list: array<u32>;
// The spatial-degradation baseline's compact target: one RGBA8 sample per gw x gh cell, in rows
// of cells; the upsample pass fills the periphery of `pixels` from it.
@group(1) @binding(6) var<storage, read_write> samples: array<u32>;

@group(2) @binding(0) var<storage, read_write> ray_in: array<Ray>;
@group(2) @binding(1) var<storage, read_write> ray_out: array<Ray>;
@group(2) @binding(2) var<storage, read_write> control: Control;
@group(2) @binding(3) var<uniform> pass_info: PassInfo;
@group(2) @binding(4) var<storage, read_write> next_args: DispatchArgs;  // arguments for level + 1
