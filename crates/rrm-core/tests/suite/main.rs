//! rrm-core's integration tests, in one test binary: each binary thin-LTO-links the whole
//! dependency tree (about a minute on 2 cores), so one, not one per file. `gpu::` holds the
//! tests that run passes on the device, `cpu::` the rest.

mod common;
mod cpu;
mod gpu;
