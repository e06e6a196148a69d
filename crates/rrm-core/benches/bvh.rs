//! BVH build time on the 69,451-triangle Stanford bunny (one core), boxes and spheres.
//! The mesh is read from ../shared/models beside the repository ($RRM_MODELS, or $RRM_SHARED
//! for the shared folder, override it).

use criterion::{criterion_group, criterion_main, Criterion};
use rrm_core::bvh::{Bounds, BuildParams, Bvh};
use std::path::PathBuf;

fn bunny() -> rrm_core::mesh::Mesh {
    let dir = std::env::var_os("RRM_MODELS")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/models")
        });
    let path = dir.join("stanford-bunny.obj");
    rrm_core::mesh::obj::load(&path)
        .unwrap_or_else(|e| panic!("the bench needs {}: {e}", path.display()))
}

fn build(c: &mut Criterion) {
    let m = bunny();
    let mut g = c.benchmark_group("bvh_build_69k");
    g.sample_size(20);
    for bounds in [Bounds::Aabb, Bounds::Sphere] {
        let p = BuildParams {
            bounds,
            ..Default::default()
        };
        let sah = Bvh::build(&m, p).unwrap().stats.sah_cost;
        println!("{} bounds: SAH cost {sah:.2}", bounds.name());
        g.bench_function(bounds.name(), |b| b.iter(|| Bvh::build(&m, p).unwrap()));
    }
    g.finish();
}

criterion_group!(benches, build);
criterion_main!(benches);
