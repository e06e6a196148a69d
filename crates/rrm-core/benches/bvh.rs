//! BVH build time on the 69,451-triangle Stanford bunny (one core), boxes and spheres, and the
//! collapse of the box BVH into the wide BVH (`Traversal::Wide`).
//! The mesh is read from the registry's models folder (../shared/models beside the repository;
//! $RRM_MODELS, or $RRM_SHARED for the shared folder, override it).

use criterion::{criterion_group, criterion_main, Criterion};
use rrm_core::bvh::{Bounds, BuildParams, Bvh, WideBvh};

fn bunny() -> rrm_core::mesh::Mesh {
    use rrm_core::scene::registry;
    registry::bunny_file(69451)
        .and_then(registry::load_model)
        .unwrap_or_else(|e| panic!("the bench needs the 69k bunny: {e}"))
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
    let bvh = Bvh::build(&m, BuildParams::default()).unwrap();
    let w = WideBvh::collapse(&bvh).unwrap();
    println!(
        "wide: {} nodes, {} bytes (the BVH2: {} nodes, {} bytes), depth {}",
        w.nodes.len(),
        w.node_bytes(),
        bvh.nodes.len(),
        std::mem::size_of_val(bvh.nodes.as_slice()),
        w.stats.max_depth
    );
    let mut g = c.benchmark_group("bvh_collapse_69k");
    g.sample_size(20);
    g.bench_function("wide", |b| b.iter(|| WideBvh::collapse(&bvh).unwrap()));
    g.finish();
}

criterion_group!(benches, build);
criterion_main!(benches);
