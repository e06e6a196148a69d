//! The integration tests that run passes on the device. CI runs them again at a second device
//! shape under the validation layer (`make test-4wide`: `--test suite -- gpu::`).

mod failure_paths;
mod gpu_vs_reference;
mod mesh_gpu;
mod pixel_order;
