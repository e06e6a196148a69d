//! WGSL assembly: WGSL has no includes, so each pass is the shared common/ files followed by the
//! pass's own file.

const MESH: (&str, &str) = (
    "common/mesh.wgsl",
    include_str!("../../../../shaders/common/mesh.wgsl"),
);
/// The mesh traversal through ray queries, or its stand-in for passes built without them.
const MESH_HARDWARE: [(&str, &str); 2] = [
    (
        "common/mesh_hardware_off.wgsl",
        include_str!("../../../../shaders/common/mesh_hardware_off.wgsl"),
    ),
    (
        "common/mesh_hardware.wgsl",
        include_str!("../../../../shaders/common/mesh_hardware.wgsl"),
    ),
];
/// WGSL wants extensions enabled before any declaration.
const RAY_QUERY_ENABLE: &str = "enable wgpu_ray_query;\n";

const COMMON: [(&str, &str); 5] = [
    (
        "common/types.wgsl",
        include_str!("../../../../shaders/common/types.wgsl"),
    ),
    (
        "common/schedule.wgsl",
        include_str!("../../../../shaders/common/schedule.wgsl"),
    ),
    MESH,
    (
        "common/intersect.wgsl",
        include_str!("../../../../shaders/common/intersect.wgsl"),
    ),
    (
        "common/shade.wgsl",
        include_str!("../../../../shaders/common/shade.wgsl"),
    ),
];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pass {
    Primary,
    Secondary,
    Resolve,
    /// Ray queries against a mesh (`rrm.trace`): mesh.wgsl alone, without the renderer's state.
    Trace,
}

impl Pass {
    pub const ALL: [Pass; 4] = [Pass::Primary, Pass::Secondary, Pass::Resolve, Pass::Trace];

    pub fn file(self) -> (&'static str, &'static str) {
        match self {
            Pass::Primary => (
                "primary.wgsl",
                include_str!("../../../../shaders/primary.wgsl"),
            ),
            Pass::Secondary => (
                "secondary.wgsl",
                include_str!("../../../../shaders/secondary.wgsl"),
            ),
            Pass::Resolve => (
                "resolve.wgsl",
                include_str!("../../../../shaders/resolve.wgsl"),
            ),
            Pass::Trace => ("trace.wgsl", include_str!("../../../../shaders/trace.wgsl")),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Pass::Primary => "primary",
            Pass::Secondary => "secondary",
            Pass::Resolve => "resolve",
            Pass::Trace => "trace",
        }
    }
}

fn file(name: &str, src: &str) -> String {
    format!("// ---- {name}\n{src}\n")
}

/// The common declarations alone, without ray queries (what the layout test reflects).
pub fn common_source() -> String {
    common(false)
}

fn common(hardware: bool) -> String {
    let mut out: String = COMMON.iter().map(|(n, s)| file(n, s)).collect();
    let (n, s) = MESH_HARDWARE[usize::from(hardware)];
    out.push_str(&file(n, s));
    out
}

/// The full WGSL source of one pass, built without ray queries.
pub fn source(pass: Pass) -> String {
    source_for(pass, false)
}

/// The full WGSL source of one pass; `hardware` traces meshes through ray queries (the device
/// must have `EXPERIMENTAL_RAY_QUERY`).
pub fn source_for(pass: Pass, hardware: bool) -> String {
    let (name, src) = pass.file();
    let common = match pass {
        Pass::Trace => {
            let (n, s) = MESH_HARDWARE[usize::from(hardware)];
            file(MESH.0, MESH.1) + &file(n, s)
        }
        _ => common(hardware),
    };
    let enable = if hardware { RAY_QUERY_ENABLE } else { "" };
    format!("{enable}{common}// ---- {name}\n{src}")
}
