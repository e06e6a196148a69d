//! WGSL assembly: WGSL has no includes, so each pass is the generated prelude of shared
//! constants (`prelude.rs`), the common/ files it needs, then the pass's own file.

use super::prelude;

macro_rules! shader {
    ($path:literal) => {
        ($path, include_str!(concat!("../../../../shaders/", $path)))
    };
}

type File = (&'static str, &'static str);

const TYPES: File = shader!("common/types.wgsl");
const DISPATCH: File = shader!("common/dispatch.wgsl");
const SCHEDULE: File = shader!("common/schedule.wgsl");
const MESH: File = shader!("common/mesh.wgsl");
const MESH_WIDE: File = shader!("common/mesh_wide.wgsl");
const INTERSECT: File = shader!("common/intersect.wgsl");
const SHADE: File = shader!("common/shade.wgsl");
const ACCUM: File = shader!("common/accum.wgsl");
const SURFACE: File = shader!("common/surface.wgsl");
const REPROJECT: File = shader!("common/reproject.wgsl");
/// The mesh traversal through ray queries, or its stand-in for passes built without them.
const MESH_HARDWARE: [File; 2] = [
    shader!("common/mesh_hardware_off.wgsl"),
    shader!("common/mesh_hardware.wgsl"),
];
/// WGSL wants extensions enabled before any declaration.
const RAY_QUERY_ENABLE: &str = "enable wgpu_ray_query;\n";

/// What the renderer's passes share: the frame, the schedule, the scene and its shading.
const RENDERER: [File; 9] = [
    TYPES, DISPATCH, SCHEDULE, MESH, MESH_WIDE, INTERSECT, SHADE, ACCUM, SURFACE,
];
/// What the reprojection passes need: no tracing, so no mesh (its group 3 is theirs).
const REPROJECTION: [File; 5] = [TYPES, DISPATCH, SCHEDULE, SURFACE, REPROJECT];

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Pass {
    Primary,
    Secondary,
    Resolve,
    /// The spatial-degradation baseline's fill of the untraced peripheral pixels.
    Upsample,
    /// Reprojection of the stale pixels: the scatter (one pass with 64-bit atomics, or the z-test
    /// and the claim), then the gather with its holes.
    ReprojectScatter,
    ReprojectDepth,
    ReprojectClaim,
    ReprojectGather,
    /// Ray queries against a mesh (`rrm.trace`): mesh.wgsl alone, without the renderer's state.
    Trace,
}

impl Pass {
    pub const ALL: [Pass; 9] = [
        Pass::Primary,
        Pass::Secondary,
        Pass::Resolve,
        Pass::Upsample,
        Pass::ReprojectScatter,
        Pass::ReprojectDepth,
        Pass::ReprojectClaim,
        Pass::ReprojectGather,
        Pass::Trace,
    ];

    pub fn file(self) -> File {
        match self {
            Pass::Primary => shader!("primary.wgsl"),
            Pass::Secondary => shader!("secondary.wgsl"),
            Pass::Resolve => shader!("resolve.wgsl"),
            Pass::Upsample => shader!("upsample.wgsl"),
            Pass::ReprojectScatter => shader!("reproject_scatter.wgsl"),
            Pass::ReprojectDepth => shader!("reproject_depth.wgsl"),
            Pass::ReprojectClaim => shader!("reproject_claim.wgsl"),
            Pass::ReprojectGather => shader!("reproject_gather.wgsl"),
            Pass::Trace => shader!("trace.wgsl"),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Pass::Primary => "primary",
            Pass::Secondary => "secondary",
            Pass::Resolve => "resolve",
            Pass::Upsample => "upsample",
            Pass::ReprojectScatter => "reproject_scatter",
            Pass::ReprojectDepth => "reproject_depth",
            Pass::ReprojectClaim => "reproject_claim",
            Pass::ReprojectGather => "reproject_gather",
            Pass::Trace => "trace",
        }
    }

    /// Whether the pass traces meshes (and so takes the mesh bind group).
    pub fn traces(self) -> bool {
        !matches!(self, Pass::Resolve | Pass::Upsample) && !self.reprojects()
    }

    /// Whether the pass is one of reprojection's (group 3 is its own, not the mesh).
    pub fn reprojects(self) -> bool {
        matches!(
            self,
            Pass::ReprojectScatter
                | Pass::ReprojectDepth
                | Pass::ReprojectClaim
                | Pass::ReprojectGather
        )
    }

    /// Whether the pass needs 64-bit integers and their atomic max (`Gpu::int64_atomics`).
    pub fn needs_int64_atomics(self) -> bool {
        self == Pass::ReprojectScatter
    }
}

fn file((name, src): File) -> String {
    format!("// ---- {name}\n{src}\n")
}

/// The prelude and the renderer's common declarations, without ray queries (what the layout
/// test reflects).
pub fn common_source() -> String {
    prelude::wgsl(prelude::CORE) + &common(&RENDERER, false)
}

fn common(files: &[File], hardware: bool) -> String {
    let mut out: String = files.iter().map(|&f| file(f)).collect();
    out.push_str(&file(MESH_HARDWARE[usize::from(hardware)]));
    out
}

/// The full WGSL source of one pass, built without ray queries.
pub fn source(pass: Pass) -> String {
    source_for(pass, false)
}

/// The full WGSL source of one pass; `hardware` traces meshes through ray queries (the device
/// must have `EXPERIMENTAL_RAY_QUERY`).
pub fn source_for(pass: Pass, hardware: bool) -> String {
    let hardware = hardware && pass.traces();
    let common = match pass {
        Pass::Trace => common(&[DISPATCH, MESH, MESH_WIDE], hardware),
        p if p.reprojects() => REPROJECTION.iter().map(|&f| file(f)).collect(),
        _ => common(&RENDERER, hardware),
    };
    let enable = if hardware { RAY_QUERY_ENABLE } else { "" };
    let (name, src) = pass.file();
    format!(
        "{enable}{}{common}// ---- {name}\n{src}",
        prelude::wgsl(prelude::CORE)
    )
}
