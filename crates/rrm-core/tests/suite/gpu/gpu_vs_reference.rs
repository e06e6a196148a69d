//! The GPU renderer against the CPU reference (src/reference), on lavapipe or any adapter.

use crate::common;

use rrm_core::mesh::procedural::lumpy_torus;
use rrm_core::{reference, scene, Renderer};

/// Compares two RGBA8 images; returns (pixels differing by more than 1 LSB in any channel, max diff).
fn diff(a: &[u8], b: &[u8]) -> (usize, u8) {
    let mut bad = 0;
    let mut max = 0;
    for (pa, pb) in a.chunks(4).zip(b.chunks(4)) {
        let d = pa
            .iter()
            .zip(pb)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap();
        max = max.max(d);
        if d > 1 {
            bad += 1;
        }
    }
    (bad, max)
}

fn check(depth: u32) {
    let (w, h) = (192, 108);
    let s = scene::whitted(depth);
    let mut r = Renderer::new(s.clone(), w, h, "auto").expect("renderer");
    let gpu = r.render_full().expect("render");
    let stats = r.stats().expect("stats");
    let cpu = reference::render(&s, w, h);
    let (bad, max) = diff(&gpu, &cpu.rgba);
    // Tolerance: the GPU's sqrt/pow/normalize differ from Rust's by a few ulps and LLVM may fuse
    // multiply-adds, so a colour can round to the neighbouring 8-bit value (1 LSB). A pixel can
    // differ by more only where such an ulp flips a discrete decision: a ray grazing a
    // silhouette, a shadow edge or a checker border. Those are rare: at most 0.2% of pixels.
    let limit = (w * h) as usize / 500;
    assert!(
        bad <= limit,
        "depth {depth}: {bad} pixels differ by > 1 (limit {limit}), max {max}"
    );
    assert_eq!(stats.dropped_rays, 0);
    assert_eq!(stats.secondary_rays.len(), depth as usize);
    for (level, (g, c)) in stats.secondary_rays.iter().zip(&cpu.rays).enumerate() {
        assert_eq!(
            g,
            c,
            "depth {depth}: secondary level {} rays: GPU {g}, CPU {c}",
            level + 1
        );
    }
    if depth > 0 {
        assert!(cpu.rays[0] > 0, "the scene must produce secondary rays");
    }
}

#[test]
fn full_render_matches_reference_depth0() {
    check(0);
}

#[test]
fn full_render_matches_reference_depth3() {
    check(3);
}

/// The 5,000-triangle bunny the paper used, from the shared data beside the repository; None
/// (the test skips) without it.
fn bunny_5k() -> Option<rrm_core::mesh::Mesh> {
    let path = common::shared_file("models/stanford-bunny-5k.obj")?;
    Some(rrm_core::mesh::obj::load(&path).expect("the shared bunny loads"))
}

/// The same properties on data made here: a closed, non-convex, self-shadowing mesh with
/// sliver triangles (6,144 of them, 20:1 long).
fn lumpy() -> rrm_core::mesh::Mesh {
    lumpy_torus(24, 128)
}

/// Mesh frames: the GPU's BVH traversal (every traversal and bounds) against the reference's
/// brute force over every triangle, on every pixel.
fn check_mesh(s: scene::Scene, what: &str) {
    let (w, h) = (192, 108);
    let cpu = reference::render(&s, w, h);
    use rrm_core::bvh::{Bounds, Traversal};
    // The packet walks trace the primary pass (and the stack the secondary rays); lavapipe,
    // which CI runs, has the subgroups the subgroup walk needs.
    let gpu = rrm_core::gpu::Gpu::open("auto").expect("adapter");
    let mut walks = vec![
        Traversal::Stack,
        Traversal::Stackless,
        Traversal::Packet,
        Traversal::Interval,
    ];
    if gpu.subgroups {
        walks.push(Traversal::Subgroup);
    } else {
        eprintln!("SKIPPED: the subgroup traversal (no subgroup operations on this adapter)");
    }
    // The device's own acceleration structure too, where it has ray queries (bounds do not
    // apply to it; its ties between faces may go either way, within the same tolerance).
    let hw = gpu.ray_queries;
    let mut combos: Vec<(Traversal, Bounds)> = walks
        .into_iter()
        .flat_map(|t| [(t, Bounds::Aabb), (t, Bounds::Sphere)])
        .collect();
    // The wide BVH quantises boxes: it has no sphere bounds.
    combos.push((Traversal::Wide, Bounds::Aabb));
    if hw {
        combos.push((Traversal::Hardware, Bounds::Aabb));
    } else {
        eprintln!("SKIPPED: the hardware traversal (no ray queries on this adapter)");
    }
    for (traversal, bounds) in combos {
        {
            let mut s = s.clone();
            s.traversal = Some(traversal);
            s.bvh.bounds = bounds;
            let mut r = Renderer::new(s, w, h, "auto").expect("renderer");
            let gpu = r.render_full().expect("render");
            let (bad, max) = diff(&gpu, &cpu.rgba);
            // The tolerance of `check`, for the same reasons (an ulp can flip a silhouette or a
            // shadow edge); ties between faces cannot add to it, since both sides break them
            // towards the lower face index.
            let limit = (w * h) as usize / 500;
            assert!(
                bad <= limit,
                "{what} {traversal:?}/{bounds:?}: {bad} pixels differ by > 1 (limit {limit}), max {max}"
            );
            let stats = r.stats().expect("stats");
            for (g, c) in stats.secondary_rays.iter().zip(&cpu.rays) {
                // Secondary rays start on grazing hits too, so an ulp may add or remove one.
                assert!(
                    g.abs_diff(*c) * 1000 <= *c,
                    "{what}: {g} vs {c} secondary rays"
                );
            }
        }
    }
}

#[test]
fn bunny_frame_matches_brute_force_reference() {
    if let Some(m) = bunny_5k() {
        check_mesh(scene::mesh_floor(&m), "bunny");
    }
}

#[test]
fn mesh_in_a_mirror_matches_brute_force_reference() {
    if let Some(m) = bunny_5k() {
        check_mesh(scene::mesh_mirror(&m, 2), "mirror");
    }
}

#[test]
fn procedural_mesh_frame_matches_brute_force_reference() {
    check_mesh(scene::mesh_floor(&lumpy()), "lumpy torus");
}

#[test]
fn procedural_mesh_in_a_mirror_matches_brute_force_reference() {
    check_mesh(scene::mesh_mirror(&lumpy(), 2), "lumpy torus in a mirror");
}
