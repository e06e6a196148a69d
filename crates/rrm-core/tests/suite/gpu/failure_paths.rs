//! The failure paths the renderer handles: a full secondary-ray queue, a mesh split over
//! bindings inside a frame, a lost device.

use rrm_core::render::DebugOptions;
use rrm_core::{scene, Renderer, ScheduleConfig};

const W: u32 = 160;
const H: u32 = 96;

fn renderer(s: scene::Scene, debug: DebugOptions) -> Renderer {
    Renderer::with_debug(s, W, H, "auto", debug).expect("renderer")
}

#[test]
fn a_full_queue_drops_rays_counts_them_and_corrupts_nothing() {
    // Depth 1: every secondary ray is queued by the primary pass, so the rays that did not fit
    // are exactly the level-1 rays of a normal frame minus the capacity.
    let s = scene::whitted(1);
    let mut normal = renderer(s.clone(), DebugOptions::default());
    let truth = normal.render_full().unwrap();
    let wanted = normal.stats().unwrap().secondary_rays[0];
    assert!(
        wanted > 1000,
        "the scene must have secondary rays: {wanted}"
    );
    // A quarter of a full frame's rays: a full refresh overflows, an RRM frame (a twelfth of
    // the periphery and a small fovea) fits with room to spare.
    let cap = (wanted / 4) as u32;
    let mut tiny = renderer(
        s,
        DebugOptions {
            queue_capacity: Some(cap),
            ..Default::default()
        },
    );
    let img = tiny.render_full().unwrap();
    let st = tiny.stats().unwrap();
    assert_eq!(st.secondary_rays, vec![u64::from(cap)]);
    assert_eq!(st.dropped_rays, wanted - u64::from(cap));
    // A dropped ray only removes light from its own pixel: every pixel is the normal frame's
    // or darker in every channel (colours add as non-negative fixed-point integers, and the
    // sRGB encoding is monotonic), and at most one pixel changes per dropped ray.
    let mut changed = 0u64;
    for (a, b) in img.chunks(4).zip(truth.chunks(4)) {
        assert!(
            a.iter().zip(b).all(|(x, y)| x <= y),
            "{a:?} brighter than {b:?}"
        );
        changed += u64::from(a != b);
    }
    assert!(
        changed > 0 && changed <= st.dropped_rays,
        "{changed} pixels changed"
    );

    // RRM frames that fit the queue (fovea plus 1/12 of the periphery) converge to the truth:
    // an overflow leaves nothing behind.
    tiny.configure(ScheduleConfig {
        group: (3, 4),
        fovea_deg: 1.0,
        ..ScheduleConfig::default()
    })
    .unwrap();
    let mut last = Vec::new();
    for _ in 0..12 {
        last = tiny.step(true).unwrap().unwrap();
        assert_eq!(
            tiny.stats().unwrap().dropped_rays,
            0,
            "an RRM frame overflowed"
        );
    }
    assert_eq!(last, truth);
}

#[test]
fn a_frame_with_the_mesh_split_over_bindings_is_identical() {
    let m = rrm_core::mesh::procedural::lumpy_torus(200, 50);
    for s in [scene::mesh_floor(&m), scene::mesh_mirror(&m, 2)] {
        let whole = renderer(s.clone(), DebugOptions::default())
            .render_full()
            .unwrap();
        let mut r = renderer(
            s,
            DebugOptions {
                max_binding_bytes: Some(512 << 10),
                ..Default::default()
            },
        );
        assert!(r.bvh_info().unwrap().bindings > 2, "the mesh must be split");
        assert_eq!(r.render_full().unwrap(), whole);
    }
}

#[test]
fn a_lost_device_fails_every_later_call_and_a_new_renderer_works() {
    let mut r = renderer(scene::whitted(2), DebugOptions::default());
    let before = r.render_full().unwrap();
    r.lose_device();
    for res in [
        r.step(true).map(|_| ()),
        r.render_full().map(|_| ()),
        r.last_refresh().map(|_| ()),
        r.stats().map(|_| ()),
    ] {
        match res {
            Err(rrm_core::Error::Device(m)) => assert!(m.contains("lost"), "{m}"),
            other => panic!("expected a device error, got {other:?}"),
        }
    }
    let mut fresh = renderer(scene::whitted(2), DebugOptions::default());
    assert_eq!(fresh.render_full().unwrap(), before);
}

#[test]
fn debug_options_of_zero_are_rejected() {
    for d in [
        DebugOptions {
            queue_capacity: Some(0),
            ..Default::default()
        },
        DebugOptions {
            max_binding_bytes: Some(0),
            ..Default::default()
        },
    ] {
        assert!(Renderer::with_debug(scene::whitted(1), W, H, "auto", d).is_err());
    }
}
