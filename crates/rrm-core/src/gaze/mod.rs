//! Gaze input: samples, sources (UDP, replay, pushed from Python), parsers for the wire formats
//! and HID reports, the filter stage between a source and the renderer, and coordinate mapping.

pub mod map;
pub mod replay;
pub mod synthetic;

pub use map::{Mapping, Screen};
pub use replay::Trace;
