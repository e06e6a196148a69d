//! The coarse stand-in for a static mesh: rrm's own BVH (box bounds) cut at depth d. The cut at
//! d is every node at depth d and every leaf above it; its boxes contain the whole mesh, and a
//! deeper cut's boxes lie inside a shallower one's (children's boxes are inside their parent's).

use crate::bvh::{Bounds, BuildParams, Bvh, LEAF_COUNT_BITS, MAX_LEAF_SIZE};
use crate::error::Result;
use crate::mesh::Mesh;
use glam::Vec3;
use rapier3d::parry::query::PointQuery;
use rapier3d::parry::shape::Triangle;

/// The gap bound samples each box face on a grid whose cells have at most this radius (m):
/// the bound adds it once per level, so it stays a few millimetres at the depths that matter.
const GAP_CELL_M: f32 = 0.002;
/// Fewest and most samples per box edge.
const MIN_SAMPLES: usize = 2;
const MAX_SAMPLES: usize = 128;

/// A BVH reduced to what cutting it needs.
pub struct Tree {
    lo: Vec<Vec3>,
    hi: Vec<Vec3>,
    /// Inner nodes' (left, right) children; None for leaves.
    children: Vec<Option<(u32, u32)>>,
    level: Vec<u32>,
    /// An upper bound on the distance from any point of the node's box surface to the mesh:
    /// how far above the true surface a body resting on the box can be.
    gap: Vec<f32>,
    /// The deepest level (the root is level 0).
    pub depth: u32,
}

/// What a body sees of the cut at one depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    /// The largest gap of the cut's boxes within reach of the body; 0 if none is.
    pub gap: f32,
    /// Whether the body's ball overlaps one of the cut's boxes.
    pub overlaps: bool,
    /// Distance from the ball's centre to the nearest of those boxes (infinite if none).
    pub nearest: f32,
}

fn box_distance(lo: Vec3, hi: Vec3, p: Vec3) -> f32 {
    (lo - p).max(p - hi).max(Vec3::ZERO).length()
}

/// The sample points of a box's surface and the radius of the face cell around each: every point
/// of the surface is within that radius of a sample.
fn surface_samples(lo: Vec3, hi: Vec3, out: &mut Vec<Vec3>) -> f32 {
    out.clear();
    let ext = hi - lo;
    let k = ((ext.max_element() * std::f32::consts::SQRT_2 / (2.0 * GAP_CELL_M)).ceil() as usize)
        .clamp(MIN_SAMPLES, MAX_SAMPLES);
    let mut cell = 0.0f32;
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        cell = cell.max((ext[u] / k as f32).hypot(ext[v] / k as f32) * 0.5);
        for side in [lo[axis], hi[axis]] {
            for i in 0..k {
                for j in 0..k {
                    let mut p = Vec3::ZERO;
                    p[axis] = side;
                    p[u] = lo[u] + ext[u] * (i as f32 + 0.5) / k as f32;
                    p[v] = lo[v] + ext[v] * (j as f32 + 0.5) / k as f32;
                    out.push(p);
                }
            }
        }
    }
    cell
}

impl Tree {
    /// The tree over `mesh`; with `gaps`, the gap bound of every node too (exact mode needs
    /// none).
    pub fn build(mesh: &Mesh, params: BuildParams, gaps: bool) -> Result<Tree> {
        let bvh = Bvh::build(
            mesh,
            BuildParams {
                bounds: Bounds::Aabb,
                ..params
            },
        )?;
        let n = bvh.nodes.len();
        let mut t = Tree {
            lo: bvh.nodes.iter().map(|b| Vec3::from(b.lo)).collect(),
            hi: bvh.nodes.iter().map(|b| Vec3::from(b.hi)).collect(),
            children: vec![None; n],
            level: vec![0; n],
            gap: vec![0.0; n],
            depth: 0,
        };
        // Depth-first order: a node's children come after it.
        for (i, node) in bvh.nodes.iter().enumerate() {
            if node.packed & MAX_LEAF_SIZE == 0 {
                let (l, r) = (i as u32 + 1, node.packed >> LEAF_COUNT_BITS);
                t.children[i] = Some((l, r));
                t.level[l as usize] = t.level[i] + 1;
                t.level[r as usize] = t.level[i] + 1;
            }
        }
        t.depth = t.level.iter().copied().max().unwrap_or(0);
        // Gaps bottom-up (children after parents, so in reverse). Each is the sampled maximum of
        // a 1-Lipschitz upper bound of the distance to the mesh, plus the sampling cell radius:
        // a sound bound. Leaves: the distance to their own triangles. Inner nodes: through a
        // child, min over children of (distance to its box + its gap), since a surface point of
        // the parent inside a child box is on that box's surface.
        let mut samples = Vec::new();
        for i in (0..n).rev().filter(|_| gaps) {
            let cell = surface_samples(t.lo[i], t.hi[i], &mut samples);
            let worst = match t.children[i] {
                None => {
                    let node = &bvh.nodes[i];
                    let first = (node.packed >> LEAF_COUNT_BITS) as usize;
                    let count = (node.packed & MAX_LEAF_SIZE) as usize;
                    let tris: Vec<Triangle> = bvh.tris[first..first + count]
                        .iter()
                        .map(|tr| Triangle::new(tr.v0.into(), tr.v1.into(), tr.v2.into()))
                        .collect();
                    samples
                        .iter()
                        .map(|&p| {
                            tris.iter()
                                .map(|tr| tr.distance_to_local_point(p, true))
                                .fold(f32::INFINITY, f32::min)
                        })
                        .fold(0.0, f32::max)
                }
                Some((l, r)) => {
                    let through = |c: u32, p: Vec3| {
                        let c = c as usize;
                        box_distance(t.lo[c], t.hi[c], p) + t.gap[c]
                    };
                    samples
                        .iter()
                        .map(|&p| through(l, p).min(through(r, p)))
                        .fold(0.0, f32::max)
                }
            };
            t.gap[i] = worst + cell;
        }
        Ok(t)
    }

    /// The cut at depth `d`: every node at level d and every leaf above it.
    pub fn cut(&self, d: u32) -> Vec<u32> {
        (0..self.level.len() as u32)
            .filter(|&i| {
                let l = self.level[i as usize];
                l == d || (l < d && self.children[i as usize].is_none())
            })
            .collect()
    }

    /// The boxes of the cut at `d` as (centre, half extents).
    pub fn boxes(&self, d: u32) -> Vec<(Vec3, Vec3)> {
        self.cut(d)
            .into_iter()
            .map(|i| {
                let (lo, hi) = (self.lo[i as usize], self.hi[i as usize]);
                ((lo + hi) * 0.5, (hi - lo) * 0.5)
            })
            .collect()
    }

    /// The worst gap over the whole cut at `d`.
    pub fn cut_gap(&self, d: u32) -> f32 {
        self.cut(d)
            .into_iter()
            .map(|i| self.gap[i as usize])
            .fold(0.0, f32::max)
    }

    /// Walks the cuts from depth 0 down for a ball at `center` of `radius`, with boxes farther
    /// than `reach` from the centre ignored; `visit(d, probe)` returns whether to go deeper.
    /// `frontier` is scratch space.
    pub fn probe(
        &self,
        center: Vec3,
        radius: f32,
        reach: f32,
        frontier: &mut Vec<u32>,
        mut visit: impl FnMut(u32, Probe) -> bool,
    ) {
        frontier.clear();
        let near = |i: u32| box_distance(self.lo[i as usize], self.hi[i as usize], center);
        if near(0) <= reach {
            frontier.push(0);
        }
        let mut next = Vec::new();
        for d in 0..=self.depth {
            let mut p = Probe {
                gap: 0.0,
                overlaps: false,
                nearest: f32::INFINITY,
            };
            for &i in frontier.iter() {
                p.gap = p.gap.max(self.gap[i as usize]);
                p.nearest = p.nearest.min(near(i));
            }
            p.overlaps = p.nearest < radius;
            if !visit(d, p) {
                return;
            }
            next.clear();
            for &i in frontier.iter() {
                match self.children[i as usize] {
                    Some((l, r)) => next.extend([l, r].into_iter().filter(|&c| near(c) <= reach)),
                    None => next.push(i),
                }
            }
            std::mem::swap(frontier, &mut next);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::icosphere;

    #[test]
    fn every_cut_covers_every_triangle_and_gaps_bound_the_surface_distance() {
        let m = icosphere(3);
        let t = Tree::build(&m, BuildParams::default(), true).unwrap();
        assert!(t.depth >= 5);
        for d in 0..=t.depth {
            let boxes = t.boxes(d);
            for k in 0..m.triangle_count() {
                let tri = m.triangle(k);
                let inside = |c: Vec3, h: Vec3, p: Vec3| ((p - c).abs() - h).max_element() <= 1e-6;
                assert!(
                    boxes
                        .iter()
                        .any(|&(c, h)| tri.iter().all(|&p| inside(c, h, p))),
                    "depth {d}: triangle {k} is in no box of the cut"
                );
            }
            // The unit sphere: a box surface point's distance to the mesh is about | |p| - 1 |
            // (the mesh's chords sit up to 0.5% inside the sphere at 3 subdivisions).
            let g = t.cut_gap(d);
            let mut s = Vec::new();
            for &(c, h) in &boxes {
                surface_samples(c - h, c + h, &mut s);
                let worst = s
                    .iter()
                    .map(|p| (p.length() - 1.0).abs())
                    .fold(0.0, f32::max);
                assert!(
                    g >= worst - 0.01,
                    "depth {d}: gap {g} below a sampled {worst}"
                );
            }
        }
        assert!(
            t.cut_gap(t.depth) < t.cut_gap(0) / 5.0,
            "deeper cuts are tighter"
        );
    }

    #[test]
    fn probe_sees_the_boxes_under_a_ball() {
        let t = Tree::build(&icosphere(3), BuildParams::default(), true).unwrap();
        let mut f = Vec::new();
        let mut seen = Vec::new();
        // Just above the north pole: it overlaps the root box (which reaches y = 1) only if
        // it dips below y = 1.
        t.probe(Vec3::new(0.0, 1.05, 0.0), 0.1, 0.2, &mut f, |d, p| {
            seen.push((d, p));
            true
        });
        assert_eq!(seen.len() as u32, t.depth + 1);
        assert!(seen[0].1.overlaps && seen[0].1.gap > 0.3);
        let mut far = Vec::new();
        t.probe(Vec3::new(0.0, 3.0, 0.0), 0.1, 0.2, &mut f, |_, p| {
            far.push(p);
            true
        });
        assert!(
            far.iter().all(|p| p.gap == 0.0 && !p.overlaps),
            "nothing in reach"
        );
    }
}
