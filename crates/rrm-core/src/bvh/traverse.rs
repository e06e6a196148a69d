//! CPU traversal with the GPU's semantics (shaders/common/mesh.wgsl), step by step in f32: the
//! oracle for the GPU's ray queries and mesh rendering, never the product path.

use super::{Bounds, Bvh, LEAF_COUNT_BITS, MAX_LEAF_SIZE};
use crate::mesh::Mesh;
use glam::Vec3;

/// gamma(3) of Pharr et al. with u = 2^-24: the robust slab test of Ize (2013) scales the far
/// distance by 1 + 2 gamma(3) to absorb the rounding of the box distances.
pub const SLAB_SCALE: f32 = 1.0 + 3.0 * f32::EPSILON; // the f32 just above 1 + 2 gamma(3)
/// Direction components smaller than this are replaced by it (with their sign) before the
/// reciprocal, so no infinity and no 0 * inf ever reaches the slab test. Such an axis is
/// "parallel": its slab holds the whole ray when the origin lies in it, box faces included.
pub const MIN_DIR: f32 = 1e-20;
/// Stands for an unbounded distance in the slab test of a parallel axis.
pub const BIG: f32 = 1e30;
/// Edge functions smaller than this fraction of their products may have the wrong sign after
/// f32 rounding (or a compiler's fused multiply-add); they are recomputed exactly.
pub const EDGE_REL: f32 = 1.0 / 4_194_304.0; // 2^-22
/// The triangle test's early distance cut-off is this much past the limit.
pub const TMAX_SLACK: f32 = 1.000_001;
/// A node is entered up to this much past the limit (the closest hit so far). Its computed
/// entry distance can exceed the computed distance of a triangle inside it by a few ulps (a ray
/// through a box's corner, found by mesh_gpu's box-corner test): pruned on that, a walk would
/// miss a closest hit or a tie's lower face depending on the order it visits nodes in.
pub const NODE_SLACK: f32 = 1.000_001;
/// A bounding sphere's radius is widened by this fraction of the closest-approach distance (and
/// the radius), the rounding of Haines et al.'s form.
pub const SPHERE_WIDEN: f32 = 4e-7;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriHit {
    pub t: f32,
    pub u: f32,
    pub v: f32,
}

/// A mesh hit: distance along the (unit) ray, the face index in its mesh, barycentrics of v1 and v2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshHit {
    pub t: f32,
    pub prim: u32,
    pub u: f32,
    pub v: f32,
    /// Index of the triangle in BVH order (brute force: the face index).
    pub tri: u32,
}

/// a*b - c*d with one rounding error at most 1.5 ulp and the exact sign (Kahan's algorithm with
/// fused multiply-adds): the watertight test's exact fallback, as WGSL has no guaranteed f64.
pub fn diff_of_products(a: f32, b: f32, c: f32, d: f32) -> f32 {
    let cd = c * d;
    let err = (-c).mul_add(d, cd);
    let dop = a.mul_add(b, -cd);
    dop + err
}

/// The per-ray constants of the watertight test (Woop, Benthin and Wald 2013) and the slab test.
#[derive(Debug, Clone, Copy)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
    pub inv: Vec3,
    /// Axes the ray is parallel to (|d| < MIN_DIR).
    par: [bool; 3],
    any_par: bool,
    k: [usize; 3],
    s: Vec3,
}

pub fn safe_rcp(x: f32) -> f32 {
    let y = if x.abs() < MIN_DIR {
        if x < 0.0 {
            -MIN_DIR
        } else {
            MIN_DIR
        }
    } else {
        x
    };
    1.0 / y
}

impl Ray {
    pub fn new(o: Vec3, d: Vec3) -> Ray {
        let a = d.abs();
        let kz = if a.x > a.y {
            if a.x > a.z {
                0
            } else {
                2
            }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        // No swap of kx and ky when d[kz] < 0 (Woop et al. swap to keep the winding): without
        // culling it only flips the signs of U, V, W and det together. As in mesh.wgsl.
        let kx = (kz + 1) % 3;
        let ky = (kx + 1) % 3;
        let sz = 1.0 / d[kz];
        let par = [a.x < MIN_DIR, a.y < MIN_DIR, a.z < MIN_DIR];
        Ray {
            o,
            d,
            par,
            any_par: par.contains(&true),
            inv: Vec3::new(safe_rcp(d.x), safe_rcp(d.y), safe_rcp(d.z)),
            k: [kx, ky, kz],
            s: Vec3::new(d[kx] * sz, d[ky] * sz, sz),
        }
    }

    fn edge(ax: f32, ay: f32, bx: f32, by: f32) -> f32 {
        let e = ax * by - ay * bx;
        if e.abs() <= EDGE_REL * ((ax * by).abs() + (ay * bx).abs()) {
            diff_of_products(ax, by, ay, bx)
        } else {
            e
        }
    }

    /// Watertight ray/triangle test, both sides. The distance check against `tmax` is loose by
    /// a part in 10^6, so callers compare the returned `t` exactly (ties must be seen).
    pub fn triangle(&self, v0: Vec3, v1: Vec3, v2: Vec3, tmax: f32) -> Option<TriHit> {
        let [kx, ky, kz] = self.k;
        let (a, b, c) = (v0 - self.o, v1 - self.o, v2 - self.o);
        let ax = a[kx] - self.s.x * a[kz];
        let ay = a[ky] - self.s.y * a[kz];
        let bx = b[kx] - self.s.x * b[kz];
        let by = b[ky] - self.s.y * b[kz];
        let cx = c[kx] - self.s.x * c[kz];
        let cy = c[ky] - self.s.y * c[kz];
        let u = Self::edge(cx, cy, bx, by);
        let v = Self::edge(ax, ay, cx, cy);
        let w = Self::edge(bx, by, ax, ay);
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let t_scaled = self.s.z * (u * a[kz] + v * b[kz] + w * c[kz]);
        let far = tmax * TMAX_SLACK * det.abs();
        if t_scaled * det.signum() <= 0.0 || t_scaled.abs() > far {
            return None;
        }
        let inv = 1.0 / det;
        Some(TriHit {
            t: t_scaled * inv,
            u: v * inv,
            v: w * inv,
        })
    }

    /// Entry distance into a node's bounds within [0, tmax], or None.
    pub fn node(&self, bounds: Bounds, lo: Vec3, hi: Vec3, tmax: f32) -> Option<f32> {
        match bounds {
            Bounds::Aabb => {
                let t0 = (lo - self.o) * self.inv;
                let t1 = (hi - self.o) * self.inv;
                let (mut near, mut far) = (t0.min(t1), t0.max(t1));
                if self.any_par {
                    for k in 0..3 {
                        if self.par[k] && self.o[k] >= lo[k] && self.o[k] <= hi[k] {
                            near[k] = -BIG;
                            far[k] = BIG;
                        }
                    }
                }
                let tn = near.max_element().max(0.0);
                let tf = (far.min_element() * SLAB_SCALE).min(tmax);
                (tn <= tf).then_some(tn)
            }
            Bounds::Sphere => {
                // Haines et al.'s closest-approach form; the radius is widened by the rounding
                // of that form, relative to the distance along the ray.
                let r = hi.x;
                let f = self.o - lo;
                let b = -f.dot(self.d);
                let l = f + b * self.d;
                let re = r + SPHERE_WIDEN * (b.abs() + r);
                let disc = re * re - l.dot(l);
                if disc < 0.0 {
                    return None;
                }
                let s = disc.sqrt();
                let (tn, tf) = (b - s, b + s);
                (tf >= 0.0 && tn <= tmax).then_some(tn.max(0.0))
            }
        }
    }
}

/// Whether a hit at `t` on face `prim` beats `best` (and lies in (0, tmax)). Ties at equal
/// distance go to the lower face index, so the answer never depends on the order a traversal
/// meets the triangles in.
fn better(t: f32, prim: u32, tmax: f32, best: &Option<MeshHit>) -> bool {
    t > 0.0 && t < tmax && best.is_none_or(|b| t < b.t || (t == b.t && prim < b.prim))
}

impl Bvh {
    /// Closest hit with 0 < t < tmax along a unit direction (ordered stack traversal).
    pub fn intersect(&self, o: Vec3, d: Vec3, tmax: f32) -> Option<MeshHit> {
        let ray = Ray::new(o, d);
        let bounds = self.params.bounds;
        let mut best: Option<MeshHit> = None;
        let limit = |b: &Option<MeshHit>| b.map_or(tmax, |h| h.t);
        // Nodes are entered up to NODE_SLACK past the limit, as on the GPU (node_limit).
        let node_limit = |b: &Option<MeshHit>| limit(b) * NODE_SLACK;
        let node_t = |i: usize, b: &Option<MeshHit>| {
            let n = &self.nodes[i];
            ray.node(bounds, n.lo.into(), n.hi.into(), node_limit(b))
        };
        node_t(0, &best)?;
        let mut stack: Vec<(usize, f32)> = Vec::with_capacity(64);
        let mut i = 0usize;
        loop {
            let n = &self.nodes[i];
            let count = n.packed & MAX_LEAF_SIZE;
            let first = (n.packed >> LEAF_COUNT_BITS) as usize;
            let mut next = None;
            if count > 0 {
                for k in first..first + count as usize {
                    let tr = &self.tris[k];
                    let (v0, v1, v2) = (tr.v0.into(), tr.v1.into(), tr.v2.into());
                    if let Some(h) = ray.triangle(v0, v1, v2, limit(&best)) {
                        if better(h.t, tr.prim, tmax, &best) {
                            best = Some(MeshHit {
                                t: h.t,
                                prim: tr.prim,
                                u: h.u,
                                v: h.v,
                                tri: k as u32,
                            });
                        }
                    }
                }
            } else {
                let (l, r) = (i + 1, first);
                match (node_t(l, &best), node_t(r, &best)) {
                    (Some(tl), Some(tr)) => {
                        let (near, far, tfar) = if tr < tl { (r, l, tl) } else { (l, r, tr) };
                        stack.push((far, tfar));
                        next = Some(near);
                    }
                    (Some(_), None) => next = Some(l),
                    (None, Some(_)) => next = Some(r),
                    (None, None) => {}
                }
            }
            match next {
                Some(k) => i = k,
                None => loop {
                    let Some((k, tk)) = stack.pop() else {
                        return best;
                    };
                    // Ties can hit at the same distance: only strictly farther nodes are skipped.
                    if tk <= node_limit(&best) {
                        i = k;
                        break;
                    }
                },
            }
        }
    }
}

/// Closest hit by testing every triangle: the oracle for the BVH.
pub fn brute_force(mesh: &Mesh, o: Vec3, d: Vec3, tmax: f32) -> Option<MeshHit> {
    let ray = Ray::new(o, d);
    let mut best: Option<MeshHit> = None;
    for k in 0..mesh.triangle_count() {
        let [v0, v1, v2] = mesh.triangle(k);
        if let Some(h) = ray.triangle(v0, v1, v2, best.map_or(tmax, |h| h.t)) {
            if better(h.t, k as u32, tmax, &best) {
                best = Some(MeshHit {
                    t: h.t,
                    prim: k as u32,
                    u: h.u,
                    v: h.v,
                    tri: k as u32,
                });
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::BuildParams;
    use crate::mesh::icosphere;
    use crate::rng::Rng;

    #[test]
    fn bvh_agrees_with_brute_force() {
        let m = icosphere(3);
        let mut rng = Rng::new(7);
        for bounds in [Bounds::Aabb, Bounds::Sphere] {
            let b = Bvh::build(
                &m,
                BuildParams {
                    bounds,
                    ..Default::default()
                },
            )
            .unwrap();
            let mut hits = 0;
            for _ in 0..20_000 {
                let o = rng.unit() * 3.0 * rng.f32();
                let d = rng.unit();
                let a = b.intersect(o, d, 1e30);
                let e = brute_force(&m, o, d, 1e30);
                assert_eq!(
                    a.map(|h| (h.t, h.prim)),
                    e.map(|h| (h.t, h.prim)),
                    "o {o} d {d}"
                );
                hits += usize::from(a.is_some());
            }
            assert!(hits > 5_000, "most rays hit: {hits}");
        }
    }

    #[test]
    fn diff_of_products_has_the_exact_sign() {
        // 1.0000001^2 - 1.0000002 is 1.4e-14 exactly; the plain f32 form rounds it to zero.
        let a = 1.0 + f32::EPSILON;
        let c = 1.0 + 2.0 * f32::EPSILON;
        assert_eq!(a * a - c * 1.0, 0.0);
        let e = diff_of_products(a, a, c, 1.0);
        assert_eq!(e, f32::EPSILON * f32::EPSILON);
        assert_eq!(diff_of_products(3.0, 5.0, 5.0, 3.0), 0.0);
    }

    #[test]
    fn box_face_and_flat_boxes() {
        let r = Ray::new(Vec3::new(0.0, 1.0, -5.0), Vec3::Z);
        // The ray lies in the box's top face y = 1: it counts as a hit.
        assert!(r
            .node(Bounds::Aabb, Vec3::new(-1.0, 0.0, -1.0), Vec3::ONE, 1e30)
            .is_some());
        // A zero-thickness box in the plane z = 0, crossed head on.
        let lo = Vec3::new(-1.0, 0.0, 0.0);
        assert_eq!(
            r.node(Bounds::Aabb, lo, Vec3::new(1.0, 2.0, 0.0), 1e30),
            Some(5.0)
        );
        // Zero thickness along the ray's own axis of zero direction, origin in the plane.
        let r = Ray::new(Vec3::new(-5.0, 0.5, 0.0), Vec3::X);
        assert!(r
            .node(Bounds::Aabb, lo, Vec3::new(1.0, 2.0, 0.0), 1e30)
            .is_some());
        let r = Ray::new(Vec3::new(-5.0, 0.5, 1e-7), Vec3::X);
        assert!(r
            .node(Bounds::Aabb, lo, Vec3::new(1.0, 2.0, 0.0), 1e30)
            .is_none());
    }
}
