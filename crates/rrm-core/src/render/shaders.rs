//! The renderer's compute passes: which WGSL files each is assembled from (`gpu::shaders`), and
//! the constants the renderer shares with them (its own here, each frame feature's in its module).

use super::{rates, reproject};
use crate::gpu::prelude::Const;
use crate::gpu::shaders::{self, shader, File};

/// Secondary rays add their colour into a per-pixel fixed-point accumulator: integer atomics
/// are order-independent, so a pixel's colour never depends on the order its rays ran in.
pub const FIXED_SCALE: f32 = 65536.0;
/// Colour channels are clamped to this before the fixed-point conversion.
pub const FIXED_MAX: f32 = 1024.0;
// to_fixed (common/accum.wgsl) truncates through i32 (trunc_u).
const _: () = assert!(FIXED_MAX * FIXED_SCALE < 2147483647.0);
/// In a pixel's first accumulator channel: the primary pass finished the pixel itself (it
/// queued no secondary ray), so the resolve pass skips it. Sums stay below 2^26 per ray.
pub const RESOLVED: u32 = u32::MAX;
/// Child rays weaker than this are not traced (the same cut-off in the CPU reference).
pub const MIN_WEIGHT: f32 = 0.001;
/// Marks a pixel that has never been traced in `last_refresh`.
pub const NEVER: u32 = u32::MAX;

const FRAME: &[Const] = &[
    Const::f32("FIXED_SCALE", FIXED_SCALE),
    Const::f32("FIXED_MAX", FIXED_MAX),
    Const::u32("RESOLVED", RESOLVED),
    Const::f32("MIN_WEIGHT", MIN_WEIGHT),
    Const::u32("NEVER", NEVER),
];

/// Every constant the renderer's passes take besides `gpu::prelude::CORE`.
pub fn constants() -> Vec<Const> {
    [FRAME, reproject::CONSTS, rates::CONSTS].concat()
}

const TYPES: File = shader!("common/types.wgsl");
const SCHEDULE: File = shader!("common/schedule.wgsl");
const INTERSECT: File = shader!("common/intersect.wgsl");
const SHADE: File = shader!("common/shade.wgsl");
const ACCUM: File = shader!("common/accum.wgsl");
const SURFACE: File = shader!("common/surface.wgsl");
const REPROJECT: File = shader!("common/reproject.wgsl");
const WARP: File = shader!("common/warp.wgsl");

/// What the tracing passes share: the frame, the schedule, the scene and its shading.
const TRACING: [File; 7] = [
    TYPES,
    shaders::DISPATCH,
    SCHEDULE,
    INTERSECT,
    SHADE,
    ACCUM,
    SURFACE,
];
/// What the reprojection passes need: no tracing, so no mesh (their group 3 is their own).
const REPROJECTION: [File; 6] = [TYPES, shaders::DISPATCH, SCHEDULE, SURFACE, REPROJECT, WARP];

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Pass {
    Primary,
    Secondary,
    Resolve,
    /// The spatial-degradation baseline's fill of the untraced peripheral pixels.
    Upsample,
    /// Reprojection of the stale pixels by backward warping: the seed grid, each tile's guesses,
    /// then each pixel's search for its source.
    ReprojectSeed,
    ReprojectTiles,
    ReprojectWarp,
    /// The reference reprojection: the scatter (one pass with 64-bit atomics, or the z-test and
    /// the claim), then the gather with its holes.
    ReprojectScatter,
    ReprojectDepth,
    ReprojectClaim,
    ReprojectGather,
    /// The floor of any reprojection: the stale pixels' state moved where it was (a debug
    /// method, DebugOptions::reproject_copy).
    ReprojectCopy,
}

impl Pass {
    pub const ALL: [Pass; 12] = [
        Pass::Primary,
        Pass::Secondary,
        Pass::Resolve,
        Pass::Upsample,
        Pass::ReprojectSeed,
        Pass::ReprojectTiles,
        Pass::ReprojectWarp,
        Pass::ReprojectScatter,
        Pass::ReprojectDepth,
        Pass::ReprojectClaim,
        Pass::ReprojectGather,
        Pass::ReprojectCopy,
    ];

    fn file(self) -> File {
        match self {
            Pass::Primary => shader!("primary.wgsl"),
            Pass::Secondary => shader!("secondary.wgsl"),
            Pass::Resolve => shader!("resolve.wgsl"),
            Pass::Upsample => shader!("upsample.wgsl"),
            Pass::ReprojectSeed => shader!("reproject_seed.wgsl"),
            Pass::ReprojectTiles => shader!("reproject_tiles.wgsl"),
            Pass::ReprojectWarp => shader!("reproject_warp.wgsl"),
            Pass::ReprojectScatter => shader!("reproject_scatter.wgsl"),
            Pass::ReprojectDepth => shader!("reproject_depth.wgsl"),
            Pass::ReprojectClaim => shader!("reproject_claim.wgsl"),
            Pass::ReprojectGather => shader!("reproject_gather.wgsl"),
            Pass::ReprojectCopy => shader!("reproject_copy.wgsl"),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Pass::Primary => "primary",
            Pass::Secondary => "secondary",
            Pass::Resolve => "resolve",
            Pass::Upsample => "upsample",
            Pass::ReprojectSeed => "reproject_seed",
            Pass::ReprojectTiles => "reproject_tiles",
            Pass::ReprojectWarp => "reproject_warp",
            Pass::ReprojectScatter => "reproject_scatter",
            Pass::ReprojectDepth => "reproject_depth",
            Pass::ReprojectClaim => "reproject_claim",
            Pass::ReprojectGather => "reproject_gather",
            Pass::ReprojectCopy => "reproject_copy",
        }
    }

    /// Whether the pass traces meshes (and so takes the mesh bind group and, on a device that
    /// walks meshes through ray queries, needs them).
    pub fn traces(self) -> bool {
        !matches!(self, Pass::Resolve | Pass::Upsample) && !self.reprojects()
    }

    /// Whether the pass is one of reprojection's (group 3 is its own, not the mesh).
    pub fn reprojects(self) -> bool {
        matches!(
            self,
            Pass::ReprojectSeed
                | Pass::ReprojectTiles
                | Pass::ReprojectWarp
                | Pass::ReprojectScatter
                | Pass::ReprojectDepth
                | Pass::ReprojectClaim
                | Pass::ReprojectGather
                | Pass::ReprojectCopy
        )
    }

    /// Whether the pass is built the first time a configuration runs it, not with the renderer.
    pub fn on_demand(self) -> bool {
        self == Pass::Upsample || self.reprojects()
    }

    /// Whether the pass needs 64-bit integers and their atomic max (`Gpu::int64_atomics`).
    pub fn needs_int64_atomics(self) -> bool {
        self == Pass::ReprojectScatter
    }
}

/// The full WGSL source of one pass; `hardware` traces meshes through ray queries (the device
/// must have `EXPERIMENTAL_RAY_QUERY`; passes that trace nothing ignore it), `subgroup` through
/// the subgroups' packet walk in the primary pass, whose rays are coherent (the device must have
/// `SUBGROUP`; the secondary rays keep the stack walk).
pub fn source(pass: Pass, hardware: bool, subgroup: bool) -> String {
    let hardware = hardware && pass.traces();
    let subgroup = subgroup && pass == Pass::Primary;
    let files: Vec<File> = match pass.reprojects() {
        true => REPROJECTION.to_vec(),
        false => [&TRACING[..], &shaders::mesh_files(hardware, subgroup)].concat(),
    };
    shaders::assemble(&constants(), &files, pass.file(), hardware)
}
