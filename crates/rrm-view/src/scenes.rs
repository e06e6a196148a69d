//! Scenes by name (the built-in ones), from an OBJ mesh file, or from a scene file that
//! `Scene.to_bytes()` wrote (`.rrmscene`; `rrm.view(scene)` passes its scene that way).

use rrm_core::mesh::obj;
use rrm_core::scene::{self, Scene, MAX_DEPTH};
use std::path::{Path, PathBuf};

pub const BUILTIN: [&str; 4] = ["whitted", "bunny", "bunny-mirror", RAIN];
/// The paper's physics scene: balls held above the 5k bunny, dropped by `--physics`.
pub const RAIN: &str = "bunny-rain";
const RAIN_BODIES: usize = 50;
const RAIN_SEED: u64 = 0;
/// The paper's 5,000-triangle bunny, in the shared models folder.
const BUNNY_FILE: &str = "stanford-bunny-5k.obj";
/// Depths of the built-in scenes when none is given.
const WHITTED_DEPTH: u32 = 3;
const MIRROR_DEPTH: u32 = 2;

/// `$RRM_MODELS`, else `$RRM_SHARED/models`, else `../shared/models` beside the repository (as
/// `rrm.scenes.models_dir()` finds them).
fn models_dir() -> PathBuf {
    if let Some(m) = std::env::var_os("RRM_MODELS") {
        return m.into();
    }
    if let Some(s) = std::env::var_os("RRM_SHARED") {
        return PathBuf::from(s).join("models");
    }
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for base in [repo, PathBuf::from(".")] {
        let d = base.join("../shared/models");
        if d.is_dir() {
            return d;
        }
    }
    PathBuf::from("../shared/models")
}

fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

fn load(path: &Path) -> Result<rrm_core::mesh::Mesh, String> {
    if !path.is_file() {
        return Err(format!(
            "cannot read the mesh file {}: no such file",
            path.display()
        ));
    }
    if !has_extension(path, "obj") {
        return Err(format!(
            "{}: the viewer reads OBJ meshes; convert others with trimesh or use rrm.view()",
            path.display()
        ));
    }
    obj::load(path).map_err(|e| format!("cannot read the mesh file {}: {e}", path.display()))
}

fn check_depth(d: u32) -> Result<u32, String> {
    if d > MAX_DEPTH {
        return Err(format!("depth must be in 0..={MAX_DEPTH}, got {d}"));
    }
    Ok(d)
}

/// The scene `name` names: a built-in one, or a mesh file on the floor (mirror with depth > 0).
pub fn build(name: &str, depth: Option<u32>) -> Result<Scene, String> {
    let depth = depth.map(check_depth).transpose()?;
    match name {
        "whitted" => Ok(scene::whitted(depth.unwrap_or(WHITTED_DEPTH))),
        "bunny" | "bunny-mirror" => {
            let mesh = load(&models_dir().join(BUNNY_FILE))?;
            let d = depth.unwrap_or(if name == "bunny" { 0 } else { MIRROR_DEPTH });
            Ok(if d == 0 {
                scene::mesh_floor(&mesh)
            } else {
                scene::mesh_mirror(&mesh, d)
            })
        }
        RAIN => {
            // Physics needs a closed surface: the bunny's base holes are capped, as in Python.
            let mesh = load(&models_dir().join(BUNNY_FILE))?
                .capped()
                .map_err(|e| e.to_string())?;
            let mut s =
                scene::mesh_rain(&mesh, RAIN_BODIES, RAIN_SEED).map_err(|e| e.to_string())?;
            if let Some(d) = depth {
                s.max_depth = d;
            }
            Ok(s)
        }
        file if has_extension(Path::new(file), scene::FILE_EXTENSION) => {
            let bytes = std::fs::read(file)
                .map_err(|e| format!("cannot read the scene file {file}: {e}"))?;
            let mut s = Scene::from_bytes(&bytes)
                .map_err(|e| format!("cannot read the scene file {file}: {e}"))?;
            if let Some(d) = depth {
                s.max_depth = d;
            }
            Ok(s)
        }
        file if file.contains('.') || file.contains('/') => {
            let mesh = load(Path::new(file))?;
            Ok(match depth.unwrap_or(0) {
                0 => scene::mesh_floor(&mesh),
                d => scene::mesh_mirror(&mesh, d),
            })
        }
        _ => Err(format!(
            "unknown scene '{name}'; use {}, an OBJ mesh file or a .{} scene file",
            BUILTIN.join(", "),
            scene::FILE_EXTENSION
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_names_and_missing_files_are_errors() {
        assert!(build("cornell", None)
            .unwrap_err()
            .contains("unknown scene"));
        assert!(build("/no/such.obj", None)
            .unwrap_err()
            .contains("no such file"));
        assert!(build("whitted", Some(99)).unwrap_err().contains("depth"));
        assert_eq!(build("whitted", Some(1)).unwrap().max_depth, 1);
    }

    #[test]
    fn scene_files_load_with_their_depth_or_the_one_given() {
        let dir = std::env::temp_dir().join(format!("rrm-view-scenes-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("w.rrmscene");
        let w = scene::whitted(2);
        std::fs::write(&path, w.to_bytes()).unwrap();
        let p = path.to_str().unwrap();
        assert_eq!(build(p, None).unwrap(), w);
        assert_eq!(build(p, Some(0)).unwrap().max_depth, 0);
        std::fs::write(&path, b"RRMSCENE").unwrap();
        assert!(build(p, None)
            .unwrap_err()
            .contains("cannot read the scene file"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
