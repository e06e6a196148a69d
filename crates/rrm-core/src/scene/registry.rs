//! The built-in scenes by name, their defaults, and where their model files are found: the one
//! list the viewer, the bindings, the command line, the benches and the eval read.
//!
//! A mesh scene at depth 0 stands its mesh on the floor (the paper's Fig. 11c); at a depth above
//! 0 it puts the mesh beside a mirror sphere, so secondary rays hit it. A name only sets the
//! default depth: `bunny` is the floor scene, `bunny-mirror` the mirror one.

use super::{builtin, Camera, Scene, MAX_DEPTH};
use crate::error::{invalid, Result};
use crate::mesh::{obj, procedural, Mesh};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The image size every API defaults to: the paper's 1080p.
pub const DEFAULT_SIZE: (u32, u32) = (1920, 1080);

/// The bundled Stanford bunnies in the models folder, by triangle count: the paper's 5,000 and
/// the full 69,451.
pub const BUNNY_FILES: [(u32, &str); 2] = [
    (5000, "stanford-bunny-5k.obj"),
    (69451, "stanford-bunny.obj"),
];
/// The bunny the built-in scenes stand on the floor: the paper's.
pub const BUNNY_TRIANGLES: u32 = 5000;
/// The procedural mesh's size (`procedural::lumpy_torus`): 2 x 96 x 32 triangles.
pub const LUMPY_SIZE: (u32, u32) = (96, 32);
/// The physics scene's balls and the seed that places them (`builtin::mesh_rain`).
pub const RAIN_BODIES: usize = 50;
pub const RAIN_SEED: u64 = 0;

/// The shared data's environment variables: the shared folder (models in `models/`, gaze
/// recordings in `gaze/`), and the models folder alone.
pub const SHARED_ENV: &str = "RRM_SHARED";
pub const MODELS_ENV: &str = "RRM_MODELS";

/// The mesh a built-in scene is made around.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshSource {
    /// The paper's Stanford bunny, a model file of the shared data.
    Bunny,
    /// The procedural lumpy torus: the bunny scenes' properties with no model file.
    Lumpy,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Builtin {
    pub name: &'static str,
    /// One line for usage texts.
    pub about: &'static str,
    /// Secondary-ray levels when none is asked for.
    pub depth: u32,
    /// The depths `rrm bench` measures when none are asked for.
    pub bench_depths: &'static [u32],
    /// None: the Whitted scene.
    pub mesh: Option<MeshSource>,
    /// The physics scene: balls held above the mesh, which the viewer drops by default.
    pub rain: bool,
}

pub const WHITTED: Builtin = Builtin {
    name: "whitted",
    about: "the Whitted scene: mirror and glass spheres on a checkerboard",
    depth: 3,
    bench_depths: &[0, 3],
    mesh: None,
    rain: false,
};

pub const BUNNY: Builtin = Builtin {
    name: "bunny",
    about: "the 5k Stanford bunny on a textured floor",
    depth: 0,
    bench_depths: &[0],
    mesh: Some(MeshSource::Bunny),
    rain: false,
};

pub const BUNNY_MIRROR: Builtin = Builtin {
    name: "bunny-mirror",
    about: "the bunny beside a mirror sphere",
    depth: 2,
    bench_depths: &[1, 3],
    ..BUNNY
};

pub const BUNNY_RAIN: Builtin = Builtin {
    name: "bunny-rain",
    about: "balls falling on the bunny, the paper's physics scene",
    rain: true,
    ..BUNNY
};

pub const LUMPY: Builtin = Builtin {
    name: "lumpy",
    about: "a procedural mesh on the floor, no model file needed",
    mesh: Some(MeshSource::Lumpy),
    ..BUNNY
};

pub const LUMPY_MIRROR: Builtin = Builtin {
    name: "lumpy-mirror",
    about: "the procedural mesh beside a mirror sphere",
    mesh: Some(MeshSource::Lumpy),
    ..BUNNY_MIRROR
};

/// Every built-in scene, in the order lists show them.
pub const SCENES: [Builtin; 6] = [
    WHITTED,
    BUNNY,
    BUNNY_MIRROR,
    BUNNY_RAIN,
    LUMPY,
    LUMPY_MIRROR,
];

/// The names of `SCENES`, in order.
pub const NAMES: [&str; SCENES.len()] = {
    let mut names = [""; SCENES.len()];
    let mut i = 0;
    while i < SCENES.len() {
        names[i] = SCENES[i].name;
        i += 1;
    }
    names
};

/// The built-in scene `name`, or an error that lists them.
pub fn find(name: &str) -> Result<&'static Builtin> {
    SCENES
        .iter()
        .find(|s| s.name == name)
        .ok_or_else(|| invalid(format!("unknown scene '{name}'; use {}", NAMES.join(", "))))
}

fn check_depth(d: u32) -> Result<u32> {
    if d > MAX_DEPTH {
        return Err(invalid(format!(
            "depth must be in 0..={MAX_DEPTH}, got {d}"
        )));
    }
    Ok(d)
}

/// A mesh on the floor at depth 0, beside a mirror sphere at any other depth.
pub fn mesh_scene(mesh: &Mesh, depth: u32) -> Result<Scene> {
    Ok(match check_depth(depth)? {
        0 => builtin::mesh_floor(mesh),
        d => builtin::mesh_mirror(mesh, d),
    })
}

impl Builtin {
    /// The depth the scene is built with for `depth` (None: the scene's own).
    pub fn depth_for(&self, depth: Option<u32>) -> Result<u32> {
        check_depth(depth.unwrap_or(self.depth))
    }

    /// The camera the scene starts with at `depth` (None: the scene's own).
    pub fn camera(&self, depth: Option<u32>) -> Result<Camera> {
        let d = self.depth_for(depth)?;
        Ok(match self.mesh {
            None => builtin::WHITTED_CAMERA,
            Some(_) if d == 0 || self.rain => builtin::MESH_CAMERA,
            Some(_) => builtin::MESH_MIRROR_CAMERA,
        })
    }

    /// The scene at `depth` (None: the scene's own) around `mesh`, or, without one, around its
    /// own: the bunny read from the models folder (`models_dir`) by the OBJ reader, or the
    /// procedural mesh. (Python passes the bunny it read with trimesh.) The physics scene caps
    /// the mesh's holes: physics needs a closed surface.
    pub fn build(&self, depth: Option<u32>, mesh: Option<&Mesh>) -> Result<Scene> {
        let d = self.depth_for(depth)?;
        let Some(source) = self.mesh else {
            return Ok(builtin::whitted(d));
        };
        let own;
        let mesh = match mesh {
            Some(m) => m,
            None => {
                own = match source {
                    MeshSource::Bunny => load_model(bunny_file(BUNNY_TRIANGLES)?)?,
                    MeshSource::Lumpy => procedural::lumpy_torus(LUMPY_SIZE.0, LUMPY_SIZE.1),
                };
                &own
            }
        };
        if self.rain {
            let mut s = builtin::mesh_rain(&mesh.capped()?, RAIN_BODIES, RAIN_SEED)?;
            s.max_depth = d;
            return Ok(s);
        }
        mesh_scene(mesh, d)
    }
}

/// The file of the bundled bunny with `triangles` triangles.
pub fn bunny_file(triangles: u32) -> Result<&'static str> {
    BUNNY_FILES
        .iter()
        .find(|(n, _)| *n == triangles)
        .map(|(_, f)| *f)
        .ok_or_else(|| {
            invalid(format!(
                "triangles must be one of {:?} (the bundled bunnies), got {triangles}",
                BUNNY_FILES.map(|(n, _)| n)
            ))
        })
}

fn env_dir(var: &str) -> Option<PathBuf> {
    // An empty variable counts as unset, as in a shell.
    std::env::var_os(var)
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
}

/// The source tree this crate was built from, and the current directory: where `../shared` is
/// looked for by default.
pub fn default_bases() -> Vec<PathBuf> {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    vec![repo, std::env::current_dir().unwrap_or_else(|_| ".".into())]
}

/// The project's shared data: `$RRM_SHARED`, else the first `shared` folder beside one of
/// `bases` (a repository, the current directory), else where it would be beside the first.
pub fn shared_dir_near(bases: &[PathBuf]) -> PathBuf {
    if let Some(d) = env_dir(SHARED_ENV) {
        return d;
    }
    let beside = |b: &PathBuf| b.join("..").join("shared");
    bases
        .iter()
        .map(beside)
        .find(|d| d.is_dir())
        .or_else(|| bases.first().map(beside))
        .unwrap_or_else(|| PathBuf::from("../shared"))
}

/// The models folder: `$RRM_MODELS`, else `models` in `shared_dir_near(bases)`.
pub fn models_dir_near(bases: &[PathBuf]) -> PathBuf {
    env_dir(MODELS_ENV).unwrap_or_else(|| shared_dir_near(bases).join("models"))
}

/// `shared_dir_near` the default bases.
pub fn shared_dir() -> PathBuf {
    shared_dir_near(&default_bases())
}

/// `models_dir_near` the default bases.
pub fn models_dir() -> PathBuf {
    models_dir_near(&default_bases())
}

/// How to provide a missing model file, for error messages.
pub fn model_hint() -> String {
    format!(
        "put the project's shared/ folder beside the repository, or set ${SHARED_ENV} to it \
         (or ${MODELS_ENV} to its models folder)"
    )
}

/// Where the Python package keeps its data (`python/rrm/data`: the 5k bunny), as the package
/// tells it at import (`set_package_data`); without it, that folder in this source tree.
static PACKAGE_DATA: OnceLock<PathBuf> = OnceLock::new();

/// Sets where the package's data is (once per process; later calls are ignored).
pub fn set_package_data(dir: PathBuf) {
    let _ = PACKAGE_DATA.set(dir);
}

fn package_data() -> PathBuf {
    PACKAGE_DATA
        .get()
        .cloned()
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../python/rrm/data"))
}

/// Reads the model `file` of the models folder with the OBJ reader, or, where the folder lacks
/// it, the package's gzipped copy (`file.gz`, as a plain wheel install has only that).
pub fn load_model(file: &str) -> Result<Mesh> {
    let path = models_dir().join(file);
    if !path.is_file() {
        let packaged = package_data().join(format!("{file}.gz"));
        if packaged.is_file() {
            return obj::load(&packaged);
        }
        return Err(invalid(format!(
            "cannot read the mesh file {}: no such file; {}",
            path.display(),
            model_hint()
        )));
    }
    load_obj(&path)
}

fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

fn load_obj(path: &Path) -> Result<Mesh> {
    if !path.is_file() {
        return Err(invalid(format!(
            "cannot read the mesh file {}: no such file",
            path.display()
        )));
    }
    if !has_extension(path, "obj") {
        return Err(invalid(format!(
            "{}: only OBJ meshes are read here; convert others with trimesh, or pass an \
             rrm.Scene from Python",
            path.display()
        )));
    }
    obj::load(path)
        .map_err(|e| invalid(format!("cannot read the mesh file {}: {e}", path.display())))
}

/// The scene `spec` names: a built-in scene, a scene file that `Scene::to_bytes` wrote
/// (`.rrmscene`), or an OBJ mesh file (on the floor, or beside the mirror above depth 0). A
/// depth given replaces the scene's own.
pub fn open(spec: &str, depth: Option<u32>) -> Result<Scene> {
    if let Ok(b) = find(spec) {
        return b.build(depth, None);
    }
    let depth = depth.map(check_depth).transpose()?;
    let path = Path::new(spec);
    if has_extension(path, super::FILE_EXTENSION) {
        let bytes = std::fs::read(path)
            .map_err(|e| invalid(format!("cannot read the scene file {spec}: {e}")))?;
        let mut s = Scene::from_bytes(&bytes)
            .map_err(|e| invalid(format!("cannot read the scene file {spec}: {e}")))?;
        if let Some(d) = depth {
            s.max_depth = d;
        }
        return Ok(s);
    }
    if spec.contains('.') || spec.contains('/') {
        return mesh_scene(&load_obj(path)?, depth.unwrap_or(0));
    }
    Err(invalid(format!(
        "unknown scene '{spec}'; use {}, an OBJ mesh file or a .{} scene file",
        NAMES.join(", "),
        super::FILE_EXTENSION
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_found() {
        for (i, s) in SCENES.iter().enumerate() {
            assert_eq!(find(s.name).unwrap(), s);
            assert_eq!(NAMES[i], s.name);
            assert!(!SCENES[..i].iter().any(|o| o.name == s.name), "{}", s.name);
        }
        assert!(find("cornell")
            .unwrap_err()
            .to_string()
            .contains("whitted, bunny"));
    }

    #[test]
    fn defaults_build_their_scenes_with_their_cameras() {
        for name in ["whitted", "lumpy", "lumpy-mirror"] {
            let b = find(name).unwrap();
            let s = b.build(None, None).unwrap();
            assert_eq!(s.max_depth, b.depth, "{name}");
            assert_eq!(s.camera, b.camera(None).unwrap(), "{name}");
            assert_eq!(s.meshes.is_empty(), b.mesh.is_none(), "{name}");
        }
        let lumpy = find("lumpy").unwrap();
        let m = procedural::lumpy_torus(8, 4);
        assert_eq!(
            lumpy.build(Some(0), Some(&m)).unwrap(),
            builtin::mesh_floor(&m)
        );
        assert_eq!(
            lumpy.build(Some(3), Some(&m)).unwrap(),
            builtin::mesh_mirror(&m, 3)
        );
        assert_eq!(lumpy.camera(Some(3)).unwrap(), builtin::MESH_MIRROR_CAMERA);
        assert_eq!(
            builtin::mesh_mirror(&m, 3).camera,
            builtin::MESH_MIRROR_CAMERA
        );
    }

    #[test]
    fn bad_depths_and_unknown_specs_are_errors() {
        let w = find("whitted").unwrap();
        assert!(w
            .build(Some(MAX_DEPTH + 1), None)
            .unwrap_err()
            .to_string()
            .contains("depth"));
        assert_eq!(open("whitted", Some(1)).unwrap().max_depth, 1);
        assert!(open("cornell", None)
            .unwrap_err()
            .to_string()
            .contains("unknown scene"));
        assert!(open("/no/such.obj", None)
            .unwrap_err()
            .to_string()
            .contains("no such file"));
        assert!(open("mesh.ply", None).is_err());
        assert!(bunny_file(1234).unwrap_err().to_string().contains("5000"));
        assert_eq!(bunny_file(5000).unwrap(), "stanford-bunny-5k.obj");
    }

    #[test]
    fn scene_files_load_with_their_depth_or_the_one_given() {
        let dir = std::env::temp_dir().join(format!("rrm-registry-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("w.rrmscene");
        let w = builtin::whitted(2);
        std::fs::write(&path, w.to_bytes()).unwrap();
        let p = path.to_str().unwrap();
        assert_eq!(open(p, None).unwrap(), w);
        assert_eq!(open(p, Some(0)).unwrap().max_depth, 0);
        std::fs::write(&path, b"RRMSCENE").unwrap();
        assert!(open(p, None)
            .unwrap_err()
            .to_string()
            .contains("cannot read the scene file"));
        let obj = dir.join("tri.obj");
        std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        let s = open(obj.to_str().unwrap(), None).unwrap();
        assert_eq!((s.max_depth, s.meshes.len(), s.spheres.len()), (0, 1, 0));
        let s = open(obj.to_str().unwrap(), Some(2)).unwrap();
        assert_eq!((s.max_depth, s.spheres.len()), (2, 1));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_shared_folder_is_found_beside_the_first_base_that_has_one() {
        // Env-free: these tests run in one process with others; the variables are read, never set.
        if env_dir(SHARED_ENV).is_some() {
            return;
        }
        let root = std::env::temp_dir().join(format!("rrm-shared-{}", std::process::id()));
        let (a, b) = (root.join("a/repo"), root.join("b/repo"));
        std::fs::create_dir_all(&a).unwrap();
        std::fs::create_dir_all(root.join("b/shared")).unwrap();
        std::fs::create_dir_all(&b).unwrap();
        let found = shared_dir_near(&[a.clone(), b.clone()]);
        assert_eq!(found, b.join("../shared"));
        assert_eq!(
            shared_dir_near(std::slice::from_ref(&a)),
            a.join("../shared")
        );
        std::fs::remove_dir_all(&root).unwrap();
    }
}
