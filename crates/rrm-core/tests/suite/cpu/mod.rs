//! The integration tests of code that needs no device: the parsers' fuzzer, physics (its one
//! renderer test, `sync`, reads spheres back: nothing that depends on the device's shape) and
//! the shader sources under naga.

mod fuzz_parsers;
mod physics;
mod shaders;
