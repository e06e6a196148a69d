//! rrm-core: a Whitted ray tracer on wgpu compute with Refresh Rate Modulation (Smith, Booth and
//! Bailey, GRAPP 2014). The fovea is traced every frame, the periphery once every N frames, and a
//! persistent GPU pixel buffer keeps the stale pixels.

pub mod acuity;
pub mod bvh;
pub mod error;
pub mod gaze;
pub mod gpu;
pub mod mesh;
pub mod physics;
pub mod query;
pub mod reference;
pub mod render;
pub mod rng;
pub mod scene;
pub mod schedule;

pub use error::{Error, Result};
pub use render::{FrameStats, Renderer};
pub use scene::{Camera, Scene};
pub use schedule::{Display, RefreshOrder, Schedule, ScheduleConfig};
