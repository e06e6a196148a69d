//! BVH build time on the 69,451-triangle Stanford bunny, boxes and spheres, on one thread and on
//! every core, against a second builder on the same mesh in the same run (obvhs: PLOC, then
//! reinsertion and a SAH leaf collapse, in rayon's threads: a pool of one and the global pool),
//! with the SAH cost of every tree under one formula; and the collapse of the box BVH into the
//! wide BVH (`Traversal::Wide`).
//! The mesh is read from the registry's models folder (../shared/models beside the repository;
//! $RRM_MODELS, or $RRM_SHARED for the shared folder, override it).

use criterion::{criterion_group, criterion_main, Criterion};
use obvhs::{bvh2::builder::build_bvh2_from_tris, triangle::Triangle, BvhBuildParams};
use rrm_core::bvh::{Bounds, BuildParams, Bvh, WideBvh};
use std::time::Duration;

fn bunny() -> rrm_core::mesh::Mesh {
    use rrm_core::scene::registry;
    registry::bunny_file(69451)
        .and_then(registry::load_model)
        .unwrap_or_else(|e| panic!("the bench needs the 69k bunny: {e}"))
}

/// obvhs's presets, with rrm's leaf limit and cost model: at most `leaf_size` triangles a leaf,
/// and a traversal step costing one triangle test (rrm's C_trav = C_int = 1), so both builders
/// minimise the same SAH.
fn obvhs_presets(leaf_size: u32) -> [(&'static str, BvhBuildParams); 3] {
    [
        ("obvhs_very_fast", BvhBuildParams::very_fast_build()),
        ("obvhs_fast", BvhBuildParams::fast_build()),
        ("obvhs_medium", BvhBuildParams::medium_build()),
    ]
    .map(|(name, p)| {
        (
            name,
            BvhBuildParams {
                max_prims_per_leaf: leaf_size,
                collapse_traversal_cost: 1.0,
                ..p
            },
        )
    })
}

/// rrm's `BuildStats::sah_cost` of an obvhs tree: (sum of inner-node half areas + sum of leaf
/// half area x triangles) / the root's half area.
fn obvhs_sah(b: &obvhs::bvh2::Bvh2) -> f64 {
    let (mut inner, mut leaf) = (0.0f64, 0.0f64);
    let mut stack = vec![0usize];
    while let Some(i) = stack.pop() {
        let n = &b.nodes[i];
        let a = f64::from(n.aabb().half_area());
        if n.is_leaf() {
            leaf += a * f64::from(n.prim_count);
        } else {
            inner += a;
            let c = n.first_index as usize;
            stack.extend([c, c + 1]);
        }
    }
    (inner + leaf) / f64::from(b.nodes[0].aabb().half_area()).max(f64::MIN_POSITIVE)
}

fn build(c: &mut Criterion) {
    let m = bunny();
    let leaf_size = BuildParams::default().leaf_size;
    // obvhs's input; converting the mesh is left out of its time.
    let tris: Vec<Triangle> = (0..m.triangle_count())
        .map(|i| {
            let [v0, v1, v2] = m.triangle(i).map(glam::Vec3A::from);
            Triangle { v0, v1, v2 }
        })
        .collect();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a rayon pool of one thread");
    println!("{cores} cores");
    let mut g = c.benchmark_group("bvh_build_69k");
    g.sample_size(20);
    for (bounds, bins) in [(Bounds::Aabb, 16), (Bounds::Aabb, 8), (Bounds::Sphere, 16)] {
        let p = BuildParams {
            bounds,
            bins,
            ..Default::default()
        };
        let s = Bvh::build(&m, p).unwrap().stats;
        let name = format!("rrm_{}_{bins}bins", bounds.name());
        println!(
            "{name}: SAH cost {:.2}, {} nodes, {} leaves",
            s.sah_cost, s.nodes, s.leaves
        );
        for threads in [1, cores] {
            g.bench_function(format!("{name}/{threads}_threads"), |b| {
                b.iter(|| Bvh::build_on(&m, p, threads).unwrap())
            });
        }
    }
    for (name, p) in obvhs_presets(leaf_size) {
        let t = build_bvh2_from_tris(&tris, p, &mut Duration::default());
        let leaves = t.nodes.iter().filter(|n| n.is_leaf()).count();
        println!(
            "{name}: SAH cost {:.2}, {} nodes, {leaves} leaves",
            obvhs_sah(&t),
            t.nodes.len()
        );
        g.bench_function(format!("{name}/1_threads"), |b| {
            one.install(|| b.iter(|| build_bvh2_from_tris(&tris, p, &mut Duration::default())))
        });
        g.bench_function(format!("{name}/{cores}_threads"), |b| {
            b.iter(|| build_bvh2_from_tris(&tris, p, &mut Duration::default()))
        });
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
