//! WGSL assembly: WGSL has no includes, so each pass is the shared common/ files followed by the
//! pass's own file.

const MESH: (&str, &str) = (
    "common/mesh.wgsl",
    include_str!("../../../../shaders/common/mesh.wgsl"),
);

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

/// The common declarations alone (what the layout test reflects).
pub fn common_source() -> String {
    COMMON
        .iter()
        .map(|(name, src)| format!("// ---- {name}\n{src}\n"))
        .collect()
}

/// The full WGSL source of one pass.
pub fn source(pass: Pass) -> String {
    let (name, src) = pass.file();
    let common = match pass {
        Pass::Trace => format!("// ---- {}\n{}\n", MESH.0, MESH.1),
        _ => common_source(),
    };
    format!("{common}// ---- {name}\n{src}")
}
