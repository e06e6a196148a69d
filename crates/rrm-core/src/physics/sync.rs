//! The world's bodies into the renderer: each ball moves the renderer's sphere of the same
//! name (its dynamic-object path), for the next frame. The viewer and `rrm.physics.sync` both
//! call this.

use super::World;
use crate::error::{invalid, Result};
use crate::render::Renderer;
use crate::scene::ObjectUpdate;

/// Moves the renderer's spheres to the world's bodies. A renderer without a sphere of some
/// body's name is an error, and then nothing moves.
pub fn sync(world: &World, renderer: &mut Renderer) -> Result<()> {
    let names = world.names();
    let objects = renderer.scene().object_names();
    if let Some(missing) = names.iter().find(|n| !objects.contains(n)) {
        return Err(invalid(format!(
            "the renderer's scene has no object '{missing}' for the world's body of that name \
             (the world and the renderer must come from the same scene)"
        )));
    }
    for (name, c) in names.iter().zip(world.positions()) {
        let u = ObjectUpdate {
            center: Some(c),
            radius: None,
        };
        renderer.update_object(name, u)?;
    }
    Ok(())
}
