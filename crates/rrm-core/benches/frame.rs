//! `cargo bench -p rrm-core --bench frame`: the frame loop, full refresh against RRM (N = 12,
//! 5 degree fovea) side by side, at depth 0 and 3. RRM_BENCH_SIZE=WxH changes the image size
//! (default 960x540 to keep a run short on lavapipe; `rrm bench` does the 1080p figures).

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use rrm_core::scene::registry::WHITTED;
use rrm_core::schedule::Preset;
use rrm_core::{Renderer, ScheduleConfig};
use std::time::{Duration, Instant};

/// Gaze positions on a 4 x 3 grid, the paper's averaging over foveal positions.
fn gazes(w: u32, h: u32) -> Vec<(f32, f32)> {
    (0..12)
        .map(|i| ((i % 4) as f32 + 0.5) * w as f32 / 4.0)
        .zip((0..12).map(|i| ((i / 4) as f32 + 0.5) * h as f32 / 3.0))
        .collect()
}

fn frames(c: &mut Criterion) {
    let (w, h) = common::size((960, 540));
    for &depth in WHITTED.bench_depths {
        let scene = WHITTED.build(Some(depth), None).expect("the Whitted scene");
        let mut r = Renderer::new(scene, w, h, "auto").expect("renderer");
        let rrm = ScheduleConfig::default();
        let full = Preset::Full.apply(rrm.clone());
        let g = gazes(w, h);
        let mut group = c.benchmark_group(format!("whitted_d{depth}_{w}x{h}"));
        group
            .sample_size(10)
            .measurement_time(Duration::from_secs(4));
        let mut mean = [0.0f64; 2];
        for (k, (name, cfg)) in [("full", &full), ("rrm_n12", &rrm)].into_iter().enumerate() {
            r.configure(cfg.clone()).expect("configure");
            r.step(false).expect("warm-up");
            let mut i = 0;
            group.bench_function(name, |b| {
                b.iter_custom(|iters| {
                    let t = Instant::now();
                    for _ in 0..iters {
                        let (x, y) = g[i % g.len()];
                        i += 1;
                        r.set_gaze(x, y).expect("gaze");
                        r.step(false).expect("step");
                    }
                    let e = t.elapsed();
                    mean[k] = e.as_secs_f64() / iters as f64;
                    e
                })
            });
        }
        group.finish();
        println!(
            "whitted depth {depth} {w}x{h} on '{}': full {:.2} ms, RRM {:.2} ms, speedup {:.2}x",
            r.adapter().name,
            mean[0] * 1e3,
            mean[1] * 1e3,
            mean[0] / mean[1]
        );
    }
}

criterion_group!(benches, frames);
criterion_main!(benches);
