//! Perceptual collision detection on a procedural closed mesh (an icosphere standing on the
//! floor, scaled 1 unit tall like the bunny): real Rapier steps, no mocks. The same properties
//! are checked on the Stanford bunny from Python (tests/test_physics.py).

use glam::Vec3;
use rrm_core::mesh::{icosphere, Mesh};
use rrm_core::physics::{
    BallSpec, Config, Depth, Mode, ProxyKind, World, DEFAULT_SKIN_M as SKIN_M,
};
use rrm_core::scene::{mesh_floor, Scene, Sphere};

const RADIUS: f32 = 0.04;

/// A bumpy closed surface: an icosphere with its radius modulated, so that faces, edges and
/// vertices point every way (a plain sphere has no concave edges).
fn bumpy() -> Mesh {
    let s = icosphere(3);
    let v = s
        .vertices()
        .iter()
        .map(|p| (*p * (1.0 + 0.12 * (5.0 * p.x).sin() * (4.0 * p.z).cos())).to_array())
        .collect();
    Mesh::new(v, s.faces().to_vec()).unwrap()
}

fn scene_with(balls: &[Vec3]) -> Scene {
    let mut s = mesh_floor(&bumpy());
    for (i, &c) in balls.iter().enumerate() {
        s.spheres.push(Sphere {
            name: format!("ball{i}"),
            center: c,
            radius: RADIUS,
            material: 1,
        });
    }
    s
}

fn config(mode: Mode, depth: Depth) -> Config {
    Config {
        mode,
        depth,
        ..Config::default()
    }
}

/// The gaze far off the image: every body is peripheral.
const AWAY: (f32, f32) = (-5000.0, -5000.0);

/// Points of the stood mesh to drop balls on: the upward-facing vertices, edge midpoints and
/// face centroids, a few of each.
fn targets(s: &Scene) -> Vec<Vec3> {
    let m = &s.meshes[0].mesh;
    // Upward faces on the upper half: open to the sky (a ball dropped over a point under an
    // overhang would start inside the mesh).
    let up = |n: Vec3| n.normalize().y > 0.5;
    let normal = |f: &[u32; 3]| {
        let [a, b, c] = f.map(|k| m.vertices()[k as usize]);
        (b - a).cross(c - a)
    };
    let mut out = Vec::new();
    for (k, f) in m.faces().iter().enumerate().step_by(97) {
        if !up(normal(f)) || m.triangle(k)[0].y < 0.5 {
            continue;
        }
        let [a, b, _] = f.map(|k| m.vertices()[k as usize]);
        let c = m.triangle(k).iter().sum::<Vec3>() / 3.0;
        out.extend([a, (a + b) * 0.5, c]);
    }
    assert!(out.len() >= 12, "enough targets");
    out
}

/// The largest penetration into the true surface over `steps` steps (m): of any body, and of
/// bodies colliding with a coarse cut at the time.
fn max_penetration(w: &mut World, steps: u32, gaze: (f32, f32)) -> (f32, f32) {
    let (mut worst, mut coarse) = (0.0f32, 0.0f32);
    for _ in 0..steps {
        w.step(gaze).unwrap();
        for s in w.states(gaze).unwrap() {
            worst = worst.max(-s.surface_m);
            if s.depth.is_some() {
                coarse = coarse.max(-s.surface_m);
            }
        }
    }
    (worst, coarse)
}

#[test]
fn no_body_penetrates_the_true_surface_dropped_on_vertices_edges_and_faces() {
    let base = scene_with(&[]);
    let drops: Vec<Vec3> = targets(&base)
        .into_iter()
        .map(|p| p + Vec3::Y * 0.3)
        .collect();
    // One ball per target, each in its own world, so that no ball lands on another.
    for (mode, depth, proxy) in [
        (Mode::Exact, Depth::Auto, ProxyKind::Offset),
        (Mode::Perceptual, Depth::Fixed(0), ProxyKind::Offset),
        (Mode::Perceptual, Depth::Auto, ProxyKind::Offset),
        (Mode::Perceptual, Depth::Fixed(0), ProxyKind::Hull),
        (Mode::Perceptual, Depth::Auto, ProxyKind::Hull),
    ] {
        let (mut worst, mut worst_coarse) = (0.0f32, 0.0f32);
        let c = Config {
            proxy,
            ..config(mode, depth)
        };
        for &d in &drops {
            let mut w = World::from_scene(&scene_with(&[d]), c).unwrap();
            let (all, coarse) = max_penetration(&mut w, 90, AWAY);
            (worst, worst_coarse) = (worst.max(all), worst_coarse.max(coarse));
        }
        // Coarse bounds contain the mesh (1e-4 m: f32 noise of the distance query at 1 m).
        assert!(
            worst_coarse <= 1e-4,
            "{mode:?} {depth:?} {proxy:?}: coarse ball sank {worst_coarse} m"
        );
        // Exact contacts are soft and linearised once per step: an impact can press a ball
        // about a millimetre in, and the world puts it back on the surface after the step
        // (World::keep_out); 1e-4 m as above.
        assert!(
            worst <= 1e-4,
            "{mode:?} {depth:?} {proxy:?}: a ball sank {worst} m into the surface"
        );
    }
}

#[test]
fn coarse_bodies_stay_above_the_surface_within_the_cut_gap() {
    let base = scene_with(&[]);
    let drops: Vec<Vec3> = targets(&base)[..9]
        .iter()
        .map(|&p| p + Vec3::Y * 0.3)
        .collect();
    // Every ball touching a coarse proxy, at rest or rolling. Boxes at depth 2 have flat tops
    // that hold balls; hulls are convex, so balls roll off them as off the surface.
    // (Measured: about 850 body-steps on the boxes, 145 on the hulls; the floors are a sixth.)
    for (proxy, d, fewest) in [
        (ProxyKind::Box, 2, 150),
        (ProxyKind::Hull, 3, 25),
        (ProxyKind::Hull, 7, 25),
    ] {
        let c = Config {
            proxy,
            ..config(Mode::Perceptual, Depth::Fixed(d))
        };
        coarse_rest_within_gap(&drops, c, d, fewest);
    }
}

fn coarse_rest_within_gap(drops: &[Vec3], c: Config, d: u32, fewest: usize) {
    let mut w = World::from_scene(&scene_with(drops), c).unwrap();
    let gap = w.cut_gap(d).unwrap();
    let mut touching = 0;
    for _ in 0..120 {
        w.step(AWAY).unwrap();
        for s in w.states(AWAY).unwrap().into_iter().filter(|s| s.on_mesh) {
            touching += 1;
            assert_eq!(s.depth, Some(d));
            // Above the surface, and no farther than the cut's worst gap (plus the skin).
            assert!(
                s.surface_m >= 0.0 && s.surface_m <= gap + 2.0 * SKIN_M,
                "{:?}: {s:?}, gap {gap}",
                c.proxy
            );
        }
    }
    assert!(
        touching >= fewest,
        "{:?}: {touching} body-steps on the coarse proxies",
        c.proxy
    );
}

#[test]
fn exact_mode_is_bitwise_deterministic() {
    let balls: Vec<Vec3> = (0..12)
        .map(|i| {
            let a = i as f32 * 0.9;
            Vec3::new(0.3 * a.cos(), 1.3 + 0.1 * i as f32, 0.3 * a.sin())
        })
        .collect();
    let run = || {
        let mut w =
            World::from_scene(&scene_with(&balls), config(Mode::Exact, Depth::Auto)).unwrap();
        for _ in 0..150 {
            w.step((960.0, 540.0)).unwrap();
        }
        w.positions()
    };
    let (a, b) = (run(), run());
    let bits = |v: &[Vec3]| {
        v.iter()
            .flat_map(|p| p.to_array().map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&a), bits(&b));
    assert!(
        a.iter().zip(&balls).any(|(p, q)| (*p - *q).length() > 0.1),
        "the balls moved"
    );
}

#[test]
fn a_body_on_the_fovea_boundary_does_not_flicker() {
    // A ball resting on the floor, away from the mesh; the gaze jitters across the boundary.
    let c = Vec3::new(-0.8, RADIUS, 0.5);
    let count = |hysteresis_deg: f32| {
        let mut w = World::from_scene(
            &scene_with(&[c]),
            Config {
                hysteresis_deg,
                ..config(Mode::Perceptual, Depth::Fixed(0))
            },
        )
        .unwrap();
        // Where the ball is on screen, and the gaze at exactly the boundary eccentricity to its
        // right (found by bisection along the image row).
        let px = {
            let s = scene_with(&[]);
            s.camera.project(c, 1920, 1080).unwrap()
        };
        let cfg = *w.config();
        let boundary = cfg.fovea_deg + cfg.margin_deg;
        let ecc = |gx: f32| cfg.display.angle_deg(1920, 1080, (gx, px.1), px);
        let (mut lo, mut hi) = (px.0, px.0 + 1500.0);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if ecc(mid) < boundary {
                lo = mid
            } else {
                hi = mid
            }
        }
        // +-0.3 degrees of jitter: about 10 pixels at 1080p on the default display.
        let jitter = 0.3 * 1920.0 / (2.0 * (0.5 * cfg.display.width_m / 0.6).atan().to_degrees());
        let mut switches = 0;
        let mut last = None;
        for k in 0..60 {
            let g = (lo + if k % 2 == 0 { -jitter } else { jitter }, px.1);
            w.step(g).unwrap();
            let d = w.states(g).unwrap()[0].depth;
            if last.is_some() && last != Some(d) {
                switches += 1;
            }
            last = Some(d);
        }
        switches
    };
    assert!(count(1.0) <= 1, "with a 1 degree band: at most one switch");
    assert!(
        count(0.0) >= 50,
        "without one it switches (nearly) every step"
    );
}

#[test]
fn a_body_that_enters_the_fovea_settles_without_gaining_energy() {
    let base = scene_with(&[]);
    // A ball at rest on the top face of the root's box (depth 0, the paper's "top"), over a
    // point of the surface well below it: the stood mesh is 1 tall, its box's top at y = 1.
    let m = &base.meshes[0].mesh;
    let low = (0..m.triangle_count())
        .map(|k| m.triangle(k))
        .find(|[a, b, c]| {
            let centre = (*a + *b + *c) / 3.0;
            (*b - *a).cross(*c - *a).normalize().y > 0.5 && (0.5..0.75).contains(&centre.y)
        })
        .map(|t| t.iter().sum::<Vec3>() / 3.0)
        .expect("an upward-facing point half way up");
    // Boxes: a hull's top is the mesh's own, so only a box holds a ball this far above it.
    let c = Config {
        proxy: ProxyKind::Box,
        ..config(Mode::Perceptual, Depth::Fixed(0))
    };
    let mut w = World::from_scene(&scene_with(&[Vec3::new(low.x, 1.2, low.z)]), c).unwrap();
    for _ in 0..120 {
        w.step(AWAY).unwrap();
    }
    let s0 = w.states(AWAY).unwrap()[0];
    assert!(
        s0.on_mesh && s0.depth == Some(0),
        "resting on the coarse box: {s0:?}"
    );
    assert!(s0.velocity.length() < 0.05 && s0.surface_m > 0.1, "{s0:?}");
    // The gaze moves onto it: exact from the next step.
    let on = s0.center;
    let px = base.camera.project(on, 1920, 1080).unwrap();
    let mut max_e = f32::MIN;
    let mut last = s0;
    let mut prev_v = s0.velocity;
    // No kick at the switch: while it falls through the gap, each step changes its velocity by
    // gravity alone (g dt; 1e-3 m/s for the solver).
    let fall_steps = ((2.0 * s0.surface_m / 9.81).sqrt() * 60.0) as usize;
    let mut lowest = f32::MAX;
    for k in 0..180 {
        w.step(px).unwrap();
        last = w.states(px).unwrap()[0];
        if k == 0 {
            assert_eq!(last.depth, None, "exact from the step the gaze lands on it");
        }
        lowest = lowest.min(last.surface_m);
        max_e = max_e.max(last.energy);
        if k < fall_steps {
            let jump = (last.velocity - prev_v).length();
            assert!(
                jump <= 9.81 / 60.0 + 1e-3,
                "step {k}: velocity jumped by {jump}"
            );
        }
        prev_v = last.velocity;
    }

    // Energy never above what it had at rest on the box: 1e-3 of the 0.3 J scale of
    // m g h for this ball (a 4 cm ball of density 1 at ~1 m is 2.6 J/kg * 0.27 kg);
    // a push out of a box would add far more.
    let m = 4.0 / 3.0 * std::f32::consts::PI * RADIUS.powi(3);
    assert!(
        max_e <= s0.energy + 1e-3 * m * 9.81,
        "energy rose from {} to {max_e}",
        s0.energy
    );
    assert!(
        lowest < 0.1 * s0.surface_m,
        "it came down onto the true surface: {last:?}"
    );
}

#[test]
fn bad_input_is_rejected_and_changes_nothing() {
    let good = [Vec3::new(0.0, 1.5, 0.0)];
    let cfg = config(Mode::Perceptual, Depth::Auto);
    let err = |s: &Scene, c: Config| World::from_scene(s, c).err().expect("rejected").to_string();
    let mut nan = scene_with(&good);
    nan.spheres[0].center.x = f32::NAN;
    assert!(err(&nan, cfg).contains("finite"));
    let mut inf = scene_with(&good);
    inf.spheres[0].center.y = f32::INFINITY;
    assert!(err(&inf, cfg).contains("finite"));
    let mut zero = scene_with(&good);
    zero.spheres[0].radius = 0.0;
    assert!(err(&zero, cfg).contains("radius"));
    assert!(err(&scene_with(&[]), cfg).contains("no bodies"));
    let too_deep = config(Mode::Perceptual, Depth::Fixed(99));
    assert!(err(&scene_with(&good), too_deep).contains("does not exist"));
    let hulls = Config {
        proxy: ProxyKind::Hull,
        ..too_deep
    };
    assert!(err(&scene_with(&good), hulls).contains("deeper"));
    let m = bumpy();
    let v: Vec<[f32; 3]> = m.vertices().iter().map(|p| p.to_array()).collect();
    let mut open = scene_with(&good);
    open.meshes[0].mesh = std::sync::Arc::new(Mesh::new(v, m.faces()[1..].to_vec()).unwrap());
    assert!(err(&open, cfg).contains("not closed"));

    let mut w = World::from_scene(&scene_with(&good), cfg).unwrap();
    w.step((960.0, 540.0)).unwrap();
    let before = (w.positions(), w.steps(), w.len());
    let bad = BallSpec {
        name: "x".into(),
        center: Vec3::new(f32::NAN, 0.0, 0.0),
        radius: 0.1,
    };
    assert!(w.add_ball(&bad).is_err());
    assert!(w
        .add_ball(&BallSpec {
            radius: -1.0,
            center: Vec3::ZERO,
            ..bad.clone()
        })
        .is_err());
    assert!(w.step((f32::NAN, 0.0)).is_err());
    assert!(w
        .place("ball0", Vec3::splat(f32::INFINITY), Vec3::ZERO)
        .is_err());
    assert_eq!((w.positions(), w.steps(), w.len()), before);
}

#[test]
fn sync_moves_the_renderers_spheres_to_the_bodies_or_nothing() {
    let balls = [Vec3::new(0.0, 1.5, 0.0), Vec3::new(0.3, 1.8, 0.1)];
    let scene = scene_with(&balls);
    let mut w = World::from_scene(&scene, config(Mode::Exact, Depth::Auto)).unwrap();
    for _ in 0..5 {
        w.step(AWAY).unwrap();
    }
    let mut r = rrm_core::Renderer::new(scene.clone(), 16, 16, "auto").unwrap();
    rrm_core::physics::sync(&w, &mut r).unwrap();
    let centres: Vec<Vec3> = r.scene().spheres.iter().map(|s| s.center).collect();
    assert_eq!(centres, w.positions());
    assert_ne!(
        centres[0], balls[0],
        "the bodies fell, and the spheres with them"
    );

    // A renderer of another scene (no sphere 'ball1'): an error, and nothing moved.
    let mut other = rrm_core::Renderer::new(scene_with(&balls[..1]), 16, 16, "auto").unwrap();
    let e = rrm_core::physics::sync(&w, &mut other)
        .unwrap_err()
        .to_string();
    assert!(e.contains("ball1"), "{e}");
    assert_eq!(other.scene().spheres[0].center, balls[0]);
}
