//! Falling balls in the window (`--physics`, on by default for `--scene bunny-rain`): the core's
//! perceptual physics stepped once per rendered frame with the gaze the last frame used, its
//! balls moved through the renderer's dynamic-object path before the frame is traced
//! (`rrm_core::physics::sync`, as `rrm.physics.sync` does).

use rrm_core::physics::{self, Config, Depth, Mode, World};
use rrm_core::scene::{registry, Scene};
use rrm_core::schedule::Display;
use rrm_core::Renderer;
use std::time::Instant;

/// `--physics`: off, or the collision mode of every ball.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PhysicsMode {
    Off,
    Exact,
    Perceptual,
}

impl PhysicsMode {
    pub fn parse(s: &str) -> Result<PhysicsMode, String> {
        match s {
            "off" => Ok(PhysicsMode::Off),
            "exact" => Ok(PhysicsMode::Exact),
            "perceptual" => Ok(PhysicsMode::Perceptual),
            _ => Err(format!("--physics is off, exact or perceptual, got '{s}'")),
        }
    }
}

/// What `--physics` is when not given: on for the scenes made for it.
pub fn default_mode(scene: &str) -> PhysicsMode {
    if registry::find(scene).is_ok_and(|b| b.rain) {
        PhysicsMode::Perceptual
    } else {
        PhysicsMode::Off
    }
}

pub struct Rain {
    world: World,
    /// Wall time of the last step (ms), and how many balls collided with a coarse proxy.
    pub step_ms: f64,
    pub coarse_bodies: u32,
}

impl Rain {
    /// The world of `scene` (its spheres fall onto its meshes), or None when `mode` is off.
    pub fn new(
        scene: &Scene,
        mode: PhysicsMode,
        size: (u32, u32),
        display: Display,
        fovea_deg: f32,
    ) -> Result<Option<Rain>, String> {
        let mode = match mode {
            PhysicsMode::Off => return Ok(None),
            PhysicsMode::Exact => Mode::Exact,
            PhysicsMode::Perceptual => Mode::Perceptual,
        };
        let config = Config {
            mode,
            depth: Depth::Auto,
            fovea_deg,
            width: size.0,
            height: size.1,
            display,
            ..Config::default()
        };
        let world = World::from_scene(scene, config).map_err(|e| format!("--physics: {e}"))?;
        Ok(Some(Rain {
            world,
            step_ms: 0.0,
            coarse_bodies: 0,
        }))
    }

    /// What stands for the mesh outside the fovea ("offset", "hull" or "box").
    pub fn proxy(&self) -> &'static str {
        self.world.config().proxy.name()
    }

    /// How many balls fall.
    pub fn balls(&self) -> usize {
        self.world.len()
    }

    pub fn set_view(&mut self, size: (u32, u32), display: Display) -> Result<(), String> {
        self.world
            .set_view(size.0, size.1, display)
            .map_err(|e| e.to_string())
    }

    /// One step of the world, then the balls where it put them.
    pub fn step(&mut self, renderer: &mut Renderer) -> Result<(), String> {
        let t = Instant::now();
        self.world
            .step(renderer.gaze())
            .map_err(|e| e.to_string())?;
        self.step_ms = t.elapsed().as_secs_f64() * 1e3;
        self.coarse_bodies = self.world.timing().coarse_bodies;
        physics::sync(&self.world, renderer).map_err(|e| e.to_string())
    }
}
