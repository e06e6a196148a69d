//! Procedural closed meshes of any size: what the tests and benchmarks use where the shared
//! models are absent, and for sizes no model file has.

use super::Mesh;
use std::f32::consts::TAU;

/// A closed torus standing upright in the xy plane (major radius 1, tube radius about 0.35)
/// whose tube is dented by bumps: non-convex, with a hole, self-shadowing, 2 * `nu` * `nv`
/// triangles (`nu` around the ring, `nv` around the tube). `nv` several times `nu` gives long
/// sliver triangles.
pub fn lumpy_torus(nu: u32, nv: u32) -> Mesh {
    let (nu, nv) = (nu.max(3), nv.max(3));
    let mut v = Vec::with_capacity((nu * nv) as usize);
    for i in 0..nu {
        let a = TAU * i as f32 / nu as f32;
        for j in 0..nv {
            let b = TAU * j as f32 / nv as f32;
            // Bumps of +-25% of the tube radius: dents that face each other across the tube.
            let r = 0.35 * (1.0 + 0.25 * (5.0 * a).sin() * (3.0 * b).sin());
            let ring = 1.0 + r * b.cos();
            v.push([ring * a.cos(), ring * a.sin(), r * b.sin()]);
        }
    }
    let at = |i: u32, j: u32| (i % nu) * nv + (j % nv);
    let mut f = Vec::with_capacity(2 * (nu * nv) as usize);
    for i in 0..nu {
        for j in 0..nv {
            let (p, q, r, s) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            f.push([p, r, q]);
            f.push([p, s, r]);
        }
    }
    Mesh::new(v, f).expect("a torus of finite vertices is valid")
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    #[test]
    fn lumpy_torus_is_closed_and_sized() {
        let m = lumpy_torus(40, 12);
        assert_eq!((m.triangle_count(), m.dropped()), (960, 0));
        // Closed: every edge is shared by exactly two faces, once in each direction.
        let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
        for &[a, b, c] in m.faces() {
            for (x, y) in [(a, b), (b, c), (c, a)] {
                *edges.entry((x.min(y), x.max(y))).or_default() += if x < y { 1 } else { -1 };
            }
        }
        assert!(
            edges.values().all(|&n| n == 0),
            "an edge is open or wound twice"
        );
        assert_eq!(edges.len(), 3 * 960 / 2);
    }
}
