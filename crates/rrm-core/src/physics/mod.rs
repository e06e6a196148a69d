//! Perceptual collision detection (the paper's section 3, driven by the gaze as its conclusion
//! asks): Rapier does the dynamics; rrm contributes the coarse stand-ins for the static mesh
//! (simplified levels of it, each one trimesh thickened to contain the true surface, the default;
//! or cuts of its own BVH, each node's convex hull as a part of one compound collider per cut),
//! each with sound bounds on how far it lies from the true surface, and the per-body choice
//! between them and the exact triangles from the body's eccentricity on the display.

mod choice;
mod coarse;
mod hausdorff;
mod level_cache;
mod proxy;
mod proxy_cache;
mod simplified;
mod sync;
mod world;

pub use crate::acuity::{mar_deg, OMEGA0_DEG, SLOPE};
pub use coarse::{Origin as ProxyOrigin, ProxyStats};
pub use proxy::Kind as ProxyKind;
pub use simplified::LevelStats;
pub use sync::sync;
pub use world::{
    BallSpec, BodyState, PlaneSpec, StepTiming, World, ANGULAR_DAMPING, DEFAULT_SKIN_M,
    DEFAULT_SOFT_CCD_M, MAX_COARSE,
};

use crate::error::{invalid, Result};
use crate::schedule::Display;

/// Which cut of the BVH stands for the mesh outside the fovea.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Depth {
    /// Per body, the coarsest stand-in whose worst gap under the body, seen from the camera, is
    /// below the acuity limit at the body's eccentricity.
    Auto,
    /// For every peripheral body the cut at this depth, or the simplified level (0 the
    /// coarsest); 0 ("top") is the paper's choice.
    Fixed(u32),
}

impl Depth {
    /// "auto", "top" (depth 0) or a depth as a number.
    pub fn parse(s: &str) -> Result<Depth> {
        match s {
            "auto" => Ok(Depth::Auto),
            "top" => Ok(Depth::Fixed(0)),
            _ => s.parse::<u32>().map(Depth::Fixed).map_err(|_| {
                invalid(format!(
                    "depth must be 'auto', 'top' or a depth >= 0, got '{s}'"
                ))
            }),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Every body collides with the exact triangles (the reference).
    Exact,
    /// Exact inside the fovea plus a margin, a coarse cut outside.
    Perceptual,
}

impl Mode {
    pub fn parse(s: &str) -> Result<Mode> {
        match s {
            "exact" => Ok(Mode::Exact),
            "perceptual" => Ok(Mode::Perceptual),
            _ => Err(invalid(format!(
                "mode must be 'exact' or 'perceptual', got '{s}'"
            ))),
        }
    }
}

/// Defaults: the renderer's 5 degree fovea; the margin covers a body's own angular size
/// and the gaze's motion during one step; the band is wide enough that tracker noise (a
/// fraction of a degree) does not cross it.
pub const DEFAULT_MARGIN_DEG: f32 = 2.0;
pub const DEFAULT_HYSTERESIS_DEG: f32 = 1.0;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    pub mode: Mode,
    pub depth: Depth,
    /// The coarse stand-ins: simplified levels (the default), or cuts whose nodes stand as their
    /// convex hulls or boxes.
    pub proxy: ProxyKind,
    /// Foveal radius (degrees of visual angle), as the renderer's.
    pub fovea_deg: f32,
    /// Exact also this far outside the fovea (degrees).
    pub margin_deg: f32,
    /// A body made exact is made coarse again only this much farther out (degrees).
    pub hysteresis_deg: f32,
    /// Time step (s).
    pub dt: f32,
    /// Contact skin of the static colliders (m).
    pub skin_m: f32,
    /// Soft-CCD prediction distance of the balls (m); 0 turns it off.
    pub soft_ccd_m: f32,
    /// The image the scene is rendered to, shown full screen on `display`.
    pub width: u32,
    pub height: u32,
    pub display: Display,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            mode: Mode::Perceptual,
            depth: Depth::Auto,
            proxy: ProxyKind::Offset,
            fovea_deg: crate::schedule::ScheduleConfig::default().fovea_deg,
            margin_deg: DEFAULT_MARGIN_DEG,
            hysteresis_deg: DEFAULT_HYSTERESIS_DEG,
            dt: 1.0 / 60.0,
            skin_m: DEFAULT_SKIN_M,
            soft_ccd_m: DEFAULT_SOFT_CCD_M,
            width: crate::scene::registry::DEFAULT_SIZE.0,
            height: crate::scene::registry::DEFAULT_SIZE.1,
            display: Display::default(),
        }
    }
}

impl Config {
    pub fn validate(&self) -> Result<()> {
        for (what, v, hi) in [
            ("fovea_deg", self.fovea_deg, 60.0),
            ("margin_deg", self.margin_deg, 60.0),
            ("hysteresis_deg", self.hysteresis_deg, 60.0),
        ] {
            if !(v.is_finite() && (0.0..hi).contains(&v)) {
                return Err(invalid(format!("{what} must be in [0, {hi}), got {v}")));
            }
        }
        if !(self.dt.is_finite() && self.dt > 0.0 && self.dt <= 1.0) {
            return Err(invalid(format!("dt must be in (0, 1] s, got {}", self.dt)));
        }
        for (what, v, hi) in [
            ("skin_m", self.skin_m, 0.1),
            ("soft_ccd_m", self.soft_ccd_m, 1.0),
        ] {
            if !(v.is_finite() && (0.0..=hi).contains(&v)) {
                return Err(invalid(format!("{what} must be in [0, {hi}] m, got {v}")));
            }
        }
        if self.width == 0 || self.height == 0 {
            return Err(invalid(format!(
                "width and height must be > 0, got {} x {}",
                self.width, self.height
            )));
        }
        self.display.validate()
    }
}
