//! The GPU renderer against the CPU reference (src/reference), on lavapipe or any adapter.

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
