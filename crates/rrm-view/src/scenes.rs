//! Scenes by name, through the core's registry (`rrm_core::scene::registry`): a built-in scene,
//! an OBJ mesh file, or a scene file that `Scene.to_bytes()` wrote (`.rrmscene`; `rrm.view(scene)`
//! passes its scene that way).

use rrm_core::scene::{registry, Scene};

/// The built-in scenes, as the panel lists them.
pub const BUILTIN: [&str; registry::SCENES.len()] = registry::NAMES;

/// The scene `name` names, at `depth` (None: its own).
pub fn build(name: &str, depth: Option<u32>) -> Result<Scene, String> {
    registry::open(name, depth).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_are_the_registrys_messages() {
        let e = build("cornell", None).unwrap_err();
        assert!(
            e.contains("unknown scene 'cornell'") && e.contains(".rrmscene"),
            "{e}"
        );
        assert_eq!(build("whitted", Some(1)).unwrap().max_depth, 1);
    }
}
