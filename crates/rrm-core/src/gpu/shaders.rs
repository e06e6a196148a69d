//! WGSL assembly: WGSL has no includes, so each program is the generated prelude of shared
//! constants (`prelude.rs`), the common/ files it needs, then its own file. The renderer's passes
//! (`render::shaders`) and the ray queries (`query`) each say which files they take.

use super::prelude::{self, Const};

/// A WGSL file of shaders/, by its path there, compiled into the crate.
macro_rules! shader {
    ($path:literal) => {
        ($path, include_str!(concat!("../../../../shaders/", $path)))
    };
}
pub(crate) use shader;

/// A WGSL file: its path under shaders/ and its text.
pub type File = (&'static str, &'static str);

pub const DISPATCH: File = shader!("common/dispatch.wgsl");
const MESH: File = shader!("common/mesh.wgsl");
const MESH_WIDE: File = shader!("common/mesh_wide.wgsl");
const MESH_PACKET: File = shader!("common/mesh_packet.wgsl");
/// The mesh traversal through ray queries, or its stand-in for programs built without them.
const MESH_HARDWARE: [File; 2] = [
    shader!("common/mesh_hardware_off.wgsl"),
    shader!("common/mesh_hardware.wgsl"),
];
/// The subgroups' packet walk, or its stand-in for programs built without it (a device without
/// subgroup operations rejects any program that names them).
const MESH_SUBGROUP: [File; 2] = [
    shader!("common/mesh_subgroup_off.wgsl"),
    shader!("common/mesh_subgroup.wgsl"),
];
/// WGSL wants extensions enabled before any declaration.
const RAY_QUERY_ENABLE: &str = "enable wgpu_ray_query;\n";

/// The mesh traversals a tracing program includes: the WGSL walks, the ray-query walk
/// (`hardware`, the device must have `EXPERIMENTAL_RAY_QUERY`) or its stand-in, the subgroups'
/// walk (`subgroup`, the device must have `SUBGROUP`) or its stand-in, and the packets of rays
/// in one invocation.
pub fn mesh_files(hardware: bool, subgroup: bool) -> [File; 5] {
    [
        MESH,
        MESH_WIDE,
        MESH_HARDWARE[usize::from(hardware)],
        MESH_SUBGROUP[usize::from(subgroup)],
        MESH_PACKET,
    ]
}

fn file((name, src): File) -> String {
    format!("// ---- {name}\n{src}\n")
}

/// One program's full source: the prelude of `prelude::CORE` and `consts`, `files`, then `main`;
/// with `ray_queries` the extension they need is enabled first.
pub fn assemble(consts: &[Const], files: &[File], main: File, ray_queries: bool) -> String {
    let enable = if ray_queries { RAY_QUERY_ENABLE } else { "" };
    let all: Vec<Const> = prelude::CORE.iter().chain(consts).copied().collect();
    let common: String = files.iter().map(|&f| file(f)).collect();
    let (name, src) = main;
    format!(
        "{enable}{}{common}// ---- {name}\n{src}",
        prelude::wgsl(&all)
    )
}
