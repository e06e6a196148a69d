//! wgpu plumbing: adapter selection, the Pod mirrors of GPU structs, shader assembly, pipelines.

pub mod accel;
mod device;
pub mod mesh;
pub mod pipelines;
pub mod shaders;
pub mod types;

pub use device::{adapters, device_descriptor, instance_descriptor, pick, AdapterSummary, Gpu};
