//! Meshes on the GPU: ray queries against the CPU oracle, watertightness from inside closed
//! meshes, self-intersection of spawned rays at every scale, and mesh frames against the
//! brute-force CPU reference.

use glam::Vec3;
use rrm_core::bvh::{Bounds, BuildParams, Bvh, Traversal, WideBvh};
use rrm_core::gpu::types::NO_PRIM;
use rrm_core::mesh::procedural::lumpy_torus;
use rrm_core::mesh::{icosphere, Mesh};
use rrm_core::query::{trace_cpu, Rays, Tracer};
use rrm_core::reference::offset_ray;
use rrm_core::rng::Rng;
use std::sync::OnceLock;

fn tracer() -> &'static Tracer {
    static T: OnceLock<Tracer> = OnceLock::new();
    T.get_or_init(|| Tracer::new("auto").expect("a Vulkan adapter (lavapipe) is needed"))
}

/// Whether the adapter traces through ray queries. CI (lavapipe from Mesa 25) sets
/// RRM_REQUIRE_RAY_QUERY=1: there an adapter without them fails instead of skipping that path.
fn hardware() -> bool {
    let has = tracer().gpu.ray_queries;
    if !has {
        assert!(
            std::env::var("RRM_REQUIRE_RAY_QUERY").as_deref() != Ok("1"),
            "RRM_REQUIRE_RAY_QUERY=1 but '{}' has no ray queries",
            tracer().gpu.info.name
        );
        eprintln!("SKIPPED: the hardware traversal (no ray queries on this adapter)");
    }
    has
}

/// Whether the adapter has subgroup operations (the subgroups' packet walk); lavapipe, which
/// CI runs, has them.
fn subgroups() -> bool {
    let has = tracer().gpu.subgroups;
    if !has {
        eprintln!("SKIPPED: the subgroup traversal (no subgroup operations on this adapter)");
    }
    has
}

/// Every traversal and bounds of the WGSL BVH (the wide BVH has quantised boxes only), the
/// packet walks (correct for any rays, so these incoherent ones test them too), then the
/// device's own acceleration structure where it has one (bounds do not apply to it).
fn combos() -> Vec<(Traversal, Bounds)> {
    let mut c = vec![
        (Traversal::Stack, Bounds::Aabb),
        (Traversal::Stackless, Bounds::Aabb),
        (Traversal::Wide, Bounds::Aabb),
        (Traversal::Stack, Bounds::Sphere),
        (Traversal::Stackless, Bounds::Sphere),
        (Traversal::Packet, Bounds::Aabb),
        (Traversal::Packet, Bounds::Sphere),
        (Traversal::Interval, Bounds::Aabb),
    ];
    if subgroups() {
        c.push((Traversal::Subgroup, Bounds::Aabb));
        c.push((Traversal::Subgroup, Bounds::Sphere));
    }
    if hardware() {
        c.push((Traversal::Hardware, Bounds::Aabb));
    }
    c
}

fn build(m: &Mesh, bounds: Bounds) -> Bvh {
    Bvh::build(
        m,
        BuildParams {
            bounds,
            ..Default::default()
        },
    )
    .unwrap()
}

/// `rays` against a fresh BVH of `m`, on the GPU.
fn gpu_trace(m: &Mesh, traversal: Traversal, bounds: Bounds, rays: &Rays) -> rrm_core::query::Hits {
    let bvh = build(m, bounds);
    let g = tracer().upload(&bvh, traversal).unwrap();
    tracer().trace(&bvh, &g, Some(traversal), rays).unwrap()
}

/// An icosphere with every vertex moved radially by up to 10%: closed, but with no symmetry
/// that could hide a crack.
fn perturbed_icosphere(levels: u32, seed: u64) -> Mesh {
    let ico = icosphere(levels);
    let mut rng = Rng::new(seed);
    let v = ico
        .vertices()
        .iter()
        .map(|&p| (p * (0.9 + 0.2 * rng.f32())).to_array())
        .collect();
    Mesh::new(v, ico.faces().to_vec()).unwrap()
}

#[test]
fn gpu_queries_match_the_cpu_oracle() {
    let m = perturbed_icosphere(4, 3);
    let mut rng = Rng::new(11);
    let n = 50_000;
    let origins: Vec<[f32; 3]> = (0..n).map(|_| (rng.unit() * 3.0).to_array()).collect();
    // Aim roughly at the sphere, directions deliberately not unit length.
    let dirs: Vec<[f32; 3]> = origins
        .iter()
        .map(|o| ((rng.unit() * 0.8 - Vec3::from(*o)) * (0.1 + 4.0 * rng.f32())).to_array())
        .collect();
    let rays = Rays {
        origins: &origins,
        directions: &dirs,
        tmax: None,
    };
    let oracle = trace_cpu(&m, None, &rays).unwrap();
    let hits = oracle.prim.iter().filter(|&&p| p != NO_PRIM).count();
    assert!(hits > n / 2, "most rays should hit: {hits}");
    for (traversal, bounds) in combos() {
        let bvh = build(&m, bounds);
        let cpu = trace_cpu(&m, Some(&bvh), &rays).unwrap();
        assert_eq!(cpu, oracle, "CPU BVH ({bounds:?}) differs from brute force");
        let g = tracer().upload(&bvh, traversal).unwrap();
        let gpu = tracer().trace(&bvh, &g, Some(traversal), &rays).unwrap();
        let mut differ = 0;
        for i in 0..n {
            if gpu.prim[i] != oracle.prim[i] {
                differ += 1;
                continue;
            }
            if oracle.prim[i] != NO_PRIM {
                // GPU division and sqrt may be a few ulps off (WGSL allows 2.5 ulp): 1e-5 relative.
                let rel = (gpu.t[i] - oracle.t[i]).abs() / oracle.t[i];
                assert!(rel < 1e-5, "ray {i}: t {} vs {}", gpu.t[i], oracle.t[i]);
                assert!((gpu.u[i] - oracle.u[i]).abs() < 1e-4);
                assert!((gpu.v[i] - oracle.v[i]).abs() < 1e-4);
            } else {
                assert!(gpu.t[i].is_infinite());
            }
        }
        // A ray through a shared edge may pick either face when the GPU's t rounds differently:
        // at most 1 in 10^4.
        assert!(
            differ * 10_000 <= n,
            "{traversal:?}/{bounds:?}: {differ} of {n} rays hit another face"
        );
    }
}

#[test]
fn no_ray_escapes_a_closed_mesh() {
    // Rays from inside, a third aimed exactly at vertices, a third at the midpoints of shared
    // edges, a third random: 1.2M rays per traversal and bounds.
    let m = perturbed_icosphere(3, 5);
    let mut rng = Rng::new(17);
    let verts = m.vertices();
    let faces = m.faces();
    let n = 1_200_000;
    let mut origins = Vec::with_capacity(n);
    let mut dirs = Vec::with_capacity(n);
    for i in 0..n {
        let o = rng.unit() * (0.85 * rng.f32());
        let target = match i % 3 {
            0 => verts[(rng.f32() * verts.len() as f32) as usize % verts.len()],
            1 => {
                let f = faces[(rng.f32() * faces.len() as f32) as usize % faces.len()];
                let k = (rng.f32() * 3.0) as usize % 3; // any of the face's three edges
                (verts[f[k] as usize] + verts[f[(k + 1) % 3] as usize]) * 0.5
            }
            _ => o + rng.unit(),
        };
        origins.push(o.to_array());
        dirs.push((target - o).to_array());
    }
    let rays = Rays {
        origins: &origins,
        directions: &dirs,
        tmax: None,
    };
    for (traversal, bounds) in combos() {
        let hits = gpu_trace(&m, traversal, bounds, &rays);
        let escaped = hits.prim.iter().filter(|&&p| p == NO_PRIM).count();
        assert_eq!(
            escaped, 0,
            "{traversal:?}/{bounds:?}: {escaped} of {n} rays escaped"
        );
    }
}

#[test]
fn axis_parallel_rays_in_box_faces_and_flat_triangles() {
    // A flat quad in the plane z = 0 (its BVH boxes have zero thickness), hit head on along z,
    // and rays along x lying exactly in y = 0, the plane of a box face of the tilted pair below.
    let v = vec![
        [-1.0, -1.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
        // A quad in y = 0 from x = 2 to 3: rays along x in that plane graze it (no hit), while
        // the box around it must not cull the wall behind it.
        [2.0, 0.0, -1.0],
        [3.0, 0.0, -1.0],
        [3.0, 0.0, 1.0],
        [2.0, 0.0, 1.0],
        // A wall at x = 5.
        [5.0, -1.0, -1.0],
        [5.0, 1.0, -1.0],
        [5.0, 1.0, 1.0],
        [5.0, -1.0, 1.0],
    ];
    let f = vec![
        [0, 1, 2],
        [0, 2, 3],
        [4, 5, 6],
        [4, 6, 7],
        [8, 9, 10],
        [8, 10, 11],
    ];
    let m = Mesh::new(v, f).unwrap();
    let mut origins = vec![];
    let mut dirs = vec![];
    for i in 0..101 {
        let a = -1.0 + i as f32 * 0.02;
        origins.push([a, a * 0.5, -3.0]);
        dirs.push([0.0, 0.0, 1.0]); // onto the flat quad, edges and diagonal included
        origins.push([1.5, 0.0, a * 0.9]);
        dirs.push([1.0, 0.0, 0.0]); // in the plane y = 0, to the wall
    }
    let rays = Rays {
        origins: &origins,
        directions: &dirs,
        tmax: None,
    };
    for (traversal, bounds) in combos() {
        let hits = gpu_trace(&m, traversal, bounds, &rays);
        for (i, o) in origins.iter().enumerate() {
            let want = if i % 2 == 0 { [0, 1] } else { [4, 5] };
            assert!(
                want.contains(&hits.prim[i]),
                "{traversal:?}/{bounds:?}: ray {i} from {o:?} hit {} (t {})",
                hits.prim[i],
                hits.t[i]
            );
            let t = if i % 2 == 0 { 3.0 } else { 3.5 };
            assert!((hits.t[i] - t).abs() < 1e-5, "ray {i}: t {}", hits.t[i]);
        }
    }
}

#[test]
fn spawned_rays_never_rehit_their_surface_at_any_scale() {
    // Hit points from the GPU, Wachter-Binder offsets, then rays into the hemisphere the
    // offset points to: none may hit the face it left, at scales 2^-8 .. 2^8.
    let base = perturbed_icosphere(3, 9);
    let mut rng = Rng::new(23);
    let mut traversals = vec![
        Traversal::Stack,
        Traversal::Wide,
        Traversal::Packet,
        Traversal::Interval,
    ];
    if subgroups() {
        traversals.push(Traversal::Subgroup);
    }
    if hardware() {
        traversals.push(Traversal::Hardware);
    }
    for (traversal, e) in traversals
        .iter()
        .flat_map(|&t| (-8..=8).step_by(2).map(move |e| (t, e)))
    {
        let s = (e as f32).exp2();
        let v = base
            .vertices()
            .iter()
            .map(|&p| (p * s + Vec3::new(3.0, -2.0, 1.0) * s).to_array())
            .collect();
        let m = Mesh::new(v, base.faces().to_vec()).unwrap();
        let bvh = build(&m, Bounds::Aabb);
        let g = tracer().upload(&bvh, traversal).unwrap();
        let center = Vec3::new(3.0, -2.0, 1.0) * s;
        let n = 20_000;
        let (mut o, mut d) = (vec![], vec![]);
        for _ in 0..n {
            let from = center + rng.unit() * 4.0 * s;
            o.push(from.to_array());
            d.push((center + rng.unit() * 0.5 * s - from).to_array());
        }
        let first = tracer()
            .trace(
                &bvh,
                &g,
                Some(traversal),
                &Rays {
                    origins: &o,
                    directions: &d,
                    tmax: None,
                },
            )
            .unwrap();
        let (mut o2, mut d2, mut src) = (vec![], vec![], vec![]);
        for i in 0..n {
            let prim = first.prim[i];
            if prim == NO_PRIM {
                continue;
            }
            let [a, b, c] = m.triangle(prim as usize);
            let p = a * (1.0 - first.u[i] - first.v[i]) + b * first.u[i] + c * first.v[i];
            let mut nrm = (b - a).cross(c - a).normalize();
            for outward in [true, false] {
                if !outward {
                    nrm = -nrm; // the refraction side
                }
                let mut dir = rng.unit();
                if dir.dot(nrm) < 0.0 {
                    dir = -dir;
                }
                o2.push(offset_ray(p, nrm).to_array());
                d2.push(dir.to_array());
                src.push(prim);
            }
        }
        assert!(src.len() > n, "enough hits at scale 2^{e}");
        let second = tracer()
            .trace(
                &bvh,
                &g,
                Some(traversal),
                &Rays {
                    origins: &o2,
                    directions: &d2,
                    tmax: None,
                },
            )
            .unwrap();
        let rehit = (0..src.len()).filter(|&i| second.prim[i] == src[i]).count();
        assert_eq!(
            rehit,
            0,
            "{traversal:?} scale 2^{e}: {rehit} of {} rays re-hit their face",
            src.len()
        );
    }
}

#[test]
fn packets_of_coherent_rays_hit_what_the_stack_hits() {
    // An image's camera rays in row order, the packet walks' case: packets straddle the
    // silhouette (some rays hit, some miss), rays graze edges, and a tmax per ray cuts some
    // short. The hits, faces and barycentrics must equal the stack walk's bit for bit: each
    // ray of a packet makes the single-ray walk's decisions, and ties go to the lower face.
    let m = lumpy_torus(96, 32);
    let (w, h) = (203, 97); // not a multiple of the packet: the last packet is partial
    let eye = Vec3::new(0.3, 0.9, 3.2);
    let (mut o, mut d, mut tmax) = (vec![], vec![], vec![]);
    for y in 0..h {
        for x in 0..w {
            let dir = Vec3::new(
                (x as f32 + 0.5) / w as f32 * 1.0 - 0.5,
                0.25 - (y as f32 + 0.5) / h as f32 * 0.5,
                -1.0,
            ) * (1.0 + (x % 3) as f32);
            o.push(eye.to_array());
            d.push(dir.to_array());
            // Every 7th ray stops 3.0 from the eye, inside the torus's depth (2.85 .. 3.55).
            let cut = 3.0 / dir.length();
            tmax.push(if (x + y) % 7 == 0 { cut } else { f32::INFINITY });
        }
    }
    let rays = Rays {
        origins: &o,
        directions: &d,
        tmax: Some(&tmax),
    };
    let mut walks = vec![Traversal::Packet, Traversal::Interval];
    if subgroups() {
        walks.push(Traversal::Subgroup);
    }
    for bounds in [Bounds::Aabb, Bounds::Sphere] {
        let stack = gpu_trace(&m, Traversal::Stack, bounds, &rays);
        let hit = stack.prim.iter().filter(|&&p| p != NO_PRIM).count();
        assert!(hit > o.len() / 5 && hit < o.len() * 4 / 5, "{hit} hits");
        for &t in &walks {
            assert_eq!(gpu_trace(&m, t, bounds, &rays), stack, "{t:?}/{bounds:?}");
        }
    }
}

#[test]
fn packets_through_box_corners_hit_what_the_stack_hits() {
    // The interval walk tests a node against the packet's interval, which may reject it for all
    // four rays at once: it must never reject a node that one ray's own slab test enters. And a
    // walk must not prune a node whose computed entry lies an ulp beyond a hit inside it (which
    // NODE_SLACK allows for: without it, 1 ray in 138k here lost its tie to the lower face in the
    // packet walk, 32 the closest hit or the tie in the interval walk). The closest calls of both
    // are rays through the corners of the nodes' boxes, so each packet aims at one corner of one
    // node, one ray exactly and three a hair (1e-7 .. 1e-3 of the box) outside it: from one eye
    // (primary rays), from four origins to the corner (shadow rays), and with a direction
    // component of 0 and +-1e-9 in one packet (a parallel axis and mixed signs, where the
    // interval must stand aside).
    let m = perturbed_icosphere(3, 11);
    let bvh = build(&m, Bounds::Aabb);
    let eye = Vec3::new(0.4, 0.7, 3.0);
    let (mut o, mut d) = (vec![], vec![]);
    for (k, n) in bvh.nodes.iter().enumerate() {
        let (lo, hi) = (Vec3::from(n.lo), Vec3::from(n.hi));
        let eps = (hi - lo).length() * [1e-7, 1e-5, 1e-3][k % 3];
        for c in 0..8 {
            let pick = |bit: usize, a: f32, b: f32| if c & bit != 0 { b } else { a };
            let corner = Vec3::new(
                pick(1, lo.x, hi.x),
                pick(2, lo.y, hi.y),
                pick(4, lo.z, hi.z),
            );
            let out = (corner - (lo + hi) * 0.5).normalize_or_zero() * eps;
            let to = corner - eye;
            for off in [Vec3::ZERO, out, out * Vec3::X, out * Vec3::Y] {
                o.push(eye.to_array());
                d.push((to + off).to_array());
            }
            for off in [Vec3::ZERO, out, out * Vec3::Z, -out] {
                let from = eye + off * 1e3;
                o.push(from.to_array());
                d.push((corner - from).to_array());
            }
            let side = Vec3::new(corner.x, eye.y, eye.z);
            let to = corner - side;
            for x in [0.0, 1e-9, -1e-9, eps] {
                o.push(side.to_array());
                d.push([x, to.y, to.z]);
            }
        }
    }
    let rays = Rays {
        origins: &o,
        directions: &d,
        tmax: None,
    };
    let stack = gpu_trace(&m, Traversal::Stack, Bounds::Aabb, &rays);
    // Rays past the silhouette miss: both answers are there to get wrong.
    let miss = stack.prim.iter().filter(|&&p| p == NO_PRIM).count();
    assert!(
        miss > o.len() / 10 && miss < o.len() * 9 / 10,
        "{miss} misses of {}",
        o.len()
    );
    let mut walks = vec![
        Traversal::Stackless,
        Traversal::Wide,
        Traversal::Packet,
        Traversal::Interval,
    ];
    if subgroups() {
        walks.push(Traversal::Subgroup);
    }
    for walk in walks {
        let got = gpu_trace(&m, walk, Bounds::Aabb, &rays);
        let bits = |h: &rrm_core::query::Hits, i: usize| {
            (
                h.t[i].to_bits(),
                h.prim[i],
                h.u[i].to_bits(),
                h.v[i].to_bits(),
            )
        };
        let wrong: Vec<_> = (0..o.len())
            .filter(|&i| bits(&got, i) != bits(&stack, i))
            .map(|i| (i, got.prim[i], stack.prim[i], got.t[i], stack.t[i]))
            .collect();
        assert!(
            wrong.is_empty(),
            "{walk:?}: {} of {} rays differ (ray, prims, ts): {:?}",
            wrong.len(),
            o.len(),
            &wrong[..wrong.len().min(4)]
        );
    }
}

#[test]
fn bad_rays_are_rejected() {
    let m = icosphere(1);
    let bvh = build(&m, Bounds::Aabb);
    let g = tracer().upload(&bvh, Traversal::Stack).unwrap();
    let o = [[0.0f32; 3]];
    for (d, tmax) in [
        ([0.0f32, 0.0, 0.0], None),
        ([f32::NAN, 1.0, 0.0], None),
        ([1.0, 0.0, 0.0], Some([0.0f32].as_slice())),
        ([1.0, 0.0, 0.0], Some([f32::NAN].as_slice())),
    ] {
        let r = Rays {
            origins: &o,
            directions: &[d],
            tmax,
        };
        assert!(
            tracer().trace(&bvh, &g, None, &r).is_err(),
            "{d:?} {tmax:?}"
        );
    }
    let bad_o = [[f32::INFINITY, 0.0, 0.0]];
    let r = Rays {
        origins: &bad_o,
        directions: &[[1.0, 0.0, 0.0]],
        tmax: None,
    };
    assert!(tracer().trace(&bvh, &g, None, &r).is_err());
}

/// Rays from a sphere of radius 3 around the origin aimed near it, not unit length.
fn rays_around(n: usize, seed: u64) -> (Vec<[f32; 3]>, Vec<[f32; 3]>) {
    let mut rng = Rng::new(seed);
    let origins: Vec<[f32; 3]> = (0..n).map(|_| (rng.unit() * 3.0).to_array()).collect();
    let dirs = origins
        .iter()
        .map(|o| ((rng.unit() * 1.2 - Vec3::from(*o)) * (0.5 + rng.f32())).to_array())
        .collect();
    (origins, dirs)
}

#[test]
fn a_mesh_split_over_bindings_traces_exactly_as_one() {
    // 20,000 triangles with 384 KiB bindings: 8,192 triangles and 8,192 32-byte node slots per
    // binding (a wide node takes two), so the triangles span three bindings and the nodes two
    // or more, the layout a mesh past the device's limit gets. The BVH and the traversal are
    // the same, so the hits must be identical.
    let m = lumpy_torus(200, 50);
    let (o, d) = rays_around(40_000, 5);
    let rays = Rays {
        origins: &o,
        directions: &d,
        tmax: None,
    };
    for (traversal, bounds) in combos() {
        let bvh = build(&m, bounds);
        let whole = tracer().upload(&bvh, traversal).unwrap();
        let split = tracer()
            .upload_split(&bvh, Some(384 << 10), traversal)
            .unwrap();
        assert!(!whole.chunks.split && split.chunks.split);
        let slots = match traversal {
            Traversal::Wide => WideBvh::collapse(&bvh).unwrap().slots().len(),
            _ => bvh.nodes.len(),
        };
        assert_eq!(split.buffer_count(), 3 + slots.div_ceil(1 << 13));
        assert!(slots > 1 << 13, "the nodes must span two bindings");
        let a = tracer()
            .trace(&bvh, &whole, Some(traversal), &rays)
            .unwrap();
        let b = tracer()
            .trace(&bvh, &split, Some(traversal), &rays)
            .unwrap();
        assert!(a.prim.iter().filter(|&&p| p != NO_PRIM).count() > 10_000);
        assert_eq!(a, b, "{traversal:?}/{bounds:?}");
    }
}

#[test]
fn a_traversal_refuses_an_upload_made_for_another() {
    // The wide walk reads wide nodes, the others the BVH2's: the same bindings, so a mismatch
    // must be an error rather than a walk through the wrong layout.
    let bvh = build(&icosphere(2), Bounds::Aabb);
    let rays = Rays {
        origins: &[[0.0, 0.0, 3.0]],
        directions: &[[0.0, 0.0, -1.0]],
        tmax: None,
    };
    let stack = tracer().upload(&bvh, Traversal::Stack).unwrap();
    let wide = tracer().upload(&bvh, Traversal::Wide).unwrap();
    for (g, t) in [(&stack, Traversal::Wide), (&wide, Traversal::Stack)] {
        let e = tracer()
            .trace(&bvh, g, Some(t), &rays)
            .expect_err("refused");
        assert!(e.to_string().contains(t.name()), "{e}");
    }
    let hit = tracer()
        .trace(&bvh, &wide, Some(Traversal::Wide), &rays)
        .unwrap();
    assert!((hit.t[0] - 2.0).abs() < 0.1, "t {}", hit.t[0]);
}

#[test]
fn a_split_too_large_for_the_bindings_is_an_error() {
    let m = lumpy_torus(200, 50);
    let bvh = build(&m, Bounds::Aabb);
    // 64 KiB bindings hold 1,024 triangles each: 20,000 would need 20 of them.
    let e = tracer()
        .upload_split(&bvh, Some(64 << 10), Traversal::Stack)
        .err()
        .expect("too large");
    let msg = e.to_string();
    assert!(
        msg.contains("bindings") && msg.contains("20000 triangles"),
        "{msg}"
    );
}

#[test]
fn a_mesh_past_the_binding_limit_traces_like_the_cpu_traversal() {
    // 3.5M triangles: 168 MB of triangles, more than one 128 MiB binding on lavapipe (on
    // devices with larger bindings the same mesh is split only where it must be).
    let m = lumpy_torus(2000, 875);
    assert_eq!(m.triangle_count(), 3_500_000);
    let bvh = build(&m, Bounds::Aabb);
    let limit = tracer().gpu.limits.max_storage_buffer_binding_size;
    let (o, d) = rays_around(20_000, 9);
    let rays = Rays {
        origins: &o,
        directions: &d,
        tmax: None,
    };
    let cpu = trace_cpu(&m, Some(&bvh), &rays).unwrap();
    let hits = cpu.prim.iter().filter(|&&p| p != NO_PRIM).count();
    assert!(hits > 5_000, "{hits} hits");
    let tri_bytes =
        (m.triangle_count() * std::mem::size_of::<rrm_core::gpu::types::TriGpu>()) as u64;
    for traversal in [Traversal::Stack, Traversal::Wide] {
        let g = tracer().upload(&bvh, traversal).unwrap();
        assert_eq!(g.chunks.split, tri_bytes > limit);
        let gpu = tracer().trace(&bvh, &g, Some(traversal), &rays).unwrap();
        compare_past_the_limit(&bvh, &g, &gpu, &cpu, traversal);
    }
}

/// `gpu` against the CPU traversal's `cpu` hits on the mesh past the binding limit.
fn compare_past_the_limit(
    bvh: &Bvh,
    g: &rrm_core::gpu::mesh::GpuBvh,
    gpu: &rrm_core::query::Hits,
    cpu: &rrm_core::query::Hits,
    traversal: Traversal,
) {
    // Faces stored past the first binding must be hit too, or the split was never exercised.
    let mut slot = vec![0usize; bvh.tris.len()];
    for (i, t) in bvh.tris.iter().enumerate() {
        slot[t.prim as usize] = i;
    }
    if g.chunks.split {
        let first = 1usize << g.chunks.tri_shift;
        assert!(gpu
            .prim
            .iter()
            .any(|&p| p != NO_PRIM && slot[p as usize] >= first));
    }
    let n = cpu.prim.len();
    let mut differ = 0;
    for i in 0..n {
        if gpu.prim[i] != cpu.prim[i] {
            differ += 1;
        } else if cpu.prim[i] != NO_PRIM {
            // The tolerance of gpu_queries_match_the_cpu_oracle: WGSL's 2.5 ulp division.
            let rel = (gpu.t[i] - cpu.t[i]).abs() / cpu.t[i];
            assert!(
                rel < 1e-5,
                "{traversal:?} ray {i}: t {} vs {}",
                gpu.t[i],
                cpu.t[i]
            );
        }
    }
    // Shared edges may go either way when t rounds differently: at most 1 in 10^4 (2 here).
    assert!(
        differ * 10_000 <= n,
        "{traversal:?}: {differ} rays hit another face"
    );
}
