//! wgpu plumbing: adapter selection, the Pod mirrors of GPU structs, the WGSL prelude and shader
//! assembly, dispatch sizing, bind group layouts and the one pipeline builder.

pub mod accel;
mod device;
pub mod dispatch;
pub mod mesh;
pub mod pipelines;
pub mod prelude;
pub mod shaders;
pub mod types;
pub mod validation;

pub use device::{adapters, device_descriptor, instance_descriptor, pick, AdapterSummary, Gpu};
