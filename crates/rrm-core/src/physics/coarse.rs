//! The coarse stand-ins for a static mesh: rrm's own BVH cut at depth d, one proxy per node of
//! the cut (`proxy`: a convex hull or a box). The cut at d is every node at depth d and every
//! leaf above it; its proxies contain the whole mesh, and a deeper cut's proxies lie inside a
//! shallower one's (a parent's hull is the hull of its children's, a parent's box contains its
//! children's).

use super::hausdorff::Truth;
use super::proxy::{self, Kind, Proxy};
use super::proxy_cache;
use crate::bvh::{Bounds, BuildParams, Bvh, LEAF_COUNT_BITS, MAX_LEAF_SIZE};
use crate::error::{invalid, Result};
use crate::mesh::Mesh;
use glam::Vec3;
use rapier3d::parry::math::Pose;
use rapier3d::parry::shape::{SharedShape, TriMesh};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Trees `Tree::shared` keeps: a few meshes' worth (each the size of its mesh, or so).
const SHARED_TREES: usize = 4;
type SharedKey = (u64, BuildParams, Kind, Option<u32>);
static SHARED: Mutex<Vec<(SharedKey, Arc<Tree>)>> = Mutex::new(Vec::new());

/// See `Tree::useful_depth`.
const TRIANGLES_PER_PROXY: usize = 16;

/// A BVH reduced to what cutting it needs.
pub struct Tree {
    lo: Vec<Vec3>,
    hi: Vec<Vec3>,
    /// Inner nodes' (left, right) children; None for leaves.
    children: Vec<Option<(u32, u32)>>,
    level: Vec<u32>,
    /// The proxy of every node down to `proxy_depth` (None below it, and in exact mode).
    proxies: Vec<Option<Proxy>>,
    /// The deepest level (the root is level 0).
    pub depth: u32,
    /// The deepest level with proxies.
    pub proxy_depth: u32,
    pub stats: ProxyStats,
}

/// What building the proxies took and gave.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ProxyStats {
    pub kind: Option<Kind>,
    /// Proxies built (every node down to the deepest cut used).
    pub proxies: usize,
    /// Of those, hulls (the rest fell back to boxes: flat nodes).
    pub hulls: usize,
    /// Their faces (triangles), summed.
    pub faces: usize,
    /// The largest distance of a node's vertex outside its proxy (m).
    pub outside_m: f32,
    /// Simplified levels refused (proxy "offset": not a closed, consistently wound surface).
    pub refused: usize,
    pub build_ms: f64,
}

/// Where a world's proxies came from (`build_ms` is always their build's).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Origin {
    /// Built now (no cache directory, or no file yet).
    #[default]
    Built,
    /// Built now: the cache file was unusable, for the reason given.
    Rebuilt(String),
    /// Kept in memory from an earlier world on the mesh.
    Memory,
    /// Loaded from the cache file.
    Disk,
}

impl Origin {
    pub fn describe(&self) -> String {
        match self {
            Origin::Built => "built".into(),
            Origin::Rebuilt(why) => format!("rebuilt ({why})"),
            Origin::Memory => "memory".into(),
            Origin::Disk => "disk".into(),
        }
    }
}

/// What a body sees of the cut at one depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    /// The largest gap of the cut's proxies within reach of the body; 0 if none is.
    pub gap: f32,
    /// Distance from the ball's centre to the nearest of those nodes' boxes (infinite if none):
    /// a lower bound on the distance to their proxies.
    pub nearest: f32,
}

fn box_distance(lo: Vec3, hi: Vec3, p: Vec3) -> f32 {
    (lo - p).max(p - hi).max(Vec3::ZERO).length()
}

impl Tree {
    /// The tree over `mesh`; with `proxies` (the true surface, the kind, the deepest cut to be
    /// used, None for `useful_depth`), the proxies of every node down to that cut too (exact mode
    /// needs none).
    pub fn build(
        mesh: &Mesh,
        params: BuildParams,
        proxies: Option<(&TriMesh, Kind, Option<u32>)>,
    ) -> Result<Tree> {
        let (mut t, bvh) = Tree::skeleton(mesh, params)?;
        if let Some((truth, kind, deepest)) = proxies {
            let deepest = t.deepest(mesh, deepest)?;
            t.build_proxies(&bvh, truth, kind, deepest);
        }
        Ok(t)
    }

    /// The tree without proxies, and the BVH it was made from.
    fn skeleton(mesh: &Mesh, params: BuildParams) -> Result<(Tree, Bvh)> {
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
            proxies: (0..n).map(|_| None).collect(),
            depth: 0,
            proxy_depth: 0,
            stats: ProxyStats::default(),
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
        Ok((t, bvh))
    }

    /// The deepest cut to build proxies for: `deepest`, checked (before minutes of building,
    /// not after), or the useful depth.
    fn deepest(&self, mesh: &Mesh, deepest: Option<u32>) -> Result<u32> {
        if let Some(k) = deepest.filter(|&k| k > self.depth) {
            return Err(invalid(format!(
                "depth {k} is deeper than the mesh's BVH (its cuts go from 0 to {})",
                self.depth
            )));
        }
        Ok(deepest.unwrap_or_else(|| self.useful_depth(mesh.triangle_count())))
    }

    /// The proxies of every node down to level `deepest`.
    fn build_proxies(&mut self, bvh: &Bvh, truth: &TriMesh, kind: Kind, deepest: u32) {
        let t = self;
        let n = t.lo.len();
        t.proxy_depth = deepest.min(t.depth);
        let t0 = Instant::now();
        let truth = Truth::new(truth);
        // Bottom-up. A node's points: a leaf's vertices; an inner node's, its children's
        // proxies' points (the hull of those is the hull of all its vertices), or below the
        // deepest cut their points unreduced. The nodes of one level are built in parallel.
        let mut points: Vec<Vec<Vec3>> = vec![Vec::new(); n];
        let gather = |i: usize, points: &mut Vec<Vec<Vec3>>| match t.children[i] {
            None => {
                let node = &bvh.nodes[i];
                let first = (node.packed >> LEAF_COUNT_BITS) as usize;
                let count = (node.packed & MAX_LEAF_SIZE) as usize;
                bvh.tris[first..first + count]
                    .iter()
                    .flat_map(|tr| [tr.v0, tr.v1, tr.v2].map(Vec3::from))
                    .collect()
            }
            Some((l, r)) => {
                let mut p = std::mem::take(&mut points[l as usize]);
                p.append(&mut points[r as usize]);
                p
            }
        };
        let mut by_level: Vec<Vec<usize>> = vec![Vec::new(); deepest as usize + 1];
        // Children come after their parents: in reverse, children first.
        for i in (0..n).rev() {
            match by_level.get_mut(t.level[i] as usize) {
                Some(v) => v.push(i),
                None => points[i] = gather(i, &mut points),
            }
        }
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        let mut built: Vec<(usize, Proxy)> = Vec::new();
        for nodes in by_level.iter().rev() {
            let inputs: Vec<(usize, Vec<Vec3>)> =
                nodes.iter().map(|&i| (i, gather(i, &mut points))).collect();
            let truth = &truth;
            std::thread::scope(|sc| {
                // Interleaved, so that each thread gets big and small nodes alike.
                let jobs: Vec<_> = (0..threads)
                    .map(|k| {
                        let mine: Vec<(usize, Vec<Vec3>)> =
                            inputs.iter().skip(k).step_by(threads).cloned().collect();
                        sc.spawn(move || {
                            mine.into_iter()
                                .map(|(i, pts)| (i, proxy::build(kind, pts, truth)))
                                .collect::<Vec<_>>()
                        })
                    })
                    .collect();
                built = jobs
                    .into_iter()
                    .flat_map(|j| j.join().expect("a proxy build thread panicked"))
                    .collect();
            });
            for (i, mut p) in built.drain(..) {
                points[i] = std::mem::take(&mut p.points);
                let s = &mut t.stats;
                s.proxies += 1;
                s.hulls += usize::from(p.hull);
                s.faces += p.faces;
                s.outside_m = s.outside_m.max(p.outside_m);
                t.proxies[i] = Some(p);
            }
        }
        t.stats.kind = Some(kind);
        t.stats.build_ms = t0.elapsed().as_secs_f64() * 1e3;
    }

    /// `build` with proxies, shared: the last few meshes' trees are kept in memory, so that
    /// worlds made again on a mesh (a benchmark's, a viewer's restart) do not build again, and
    /// their proxies on disk (`proxy_cache`), so that the next process does not either.
    pub fn shared(
        mesh: &Mesh,
        params: BuildParams,
        truth: &TriMesh,
        kind: Kind,
        deepest: Option<u32>,
    ) -> Result<(Arc<Tree>, Origin)> {
        let key = (mesh.content_hash(), params, kind, deepest);
        let mut kept = SHARED.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, t)) = kept.iter().find(|(k, _)| *k == key) {
            return Ok((Arc::clone(t), Origin::Memory));
        }
        let (mut t, bvh) = Tree::skeleton(mesh, params)?;
        let d = t.deepest(mesh, deepest)?;
        let path = proxy_cache::path(mesh, &params, kind, deepest);
        let mut origin = Origin::Built;
        let n = t.lo.len();
        let loaded = path.as_ref().and_then(|p| {
            let bytes = std::fs::read(p).ok()?;
            match proxy_cache::decode(&bytes, mesh, &params, kind, deepest, n) {
                Ok(c) => Some(c),
                Err(why) => {
                    origin = Origin::Rebuilt(why);
                    None
                }
            }
        });
        match loaded {
            Some(c) => {
                (t.proxies, t.stats, t.proxy_depth) = (c.proxies, c.stats, c.proxy_depth);
                origin = Origin::Disk;
            }
            None => {
                t.build_proxies(&bvh, truth, kind, d);
                if let Some(p) = &path {
                    let c = proxy_cache::Cached {
                        proxies: std::mem::take(&mut t.proxies),
                        stats: t.stats,
                        proxy_depth: t.proxy_depth,
                    };
                    proxy_cache::store(p, &proxy_cache::encode(mesh, &params, kind, deepest, &c));
                    t.proxies = c.proxies;
                }
            }
        }
        let t = Arc::new(t);
        if kept.len() == SHARED_TREES {
            kept.remove(0);
        }
        kept.push((key, Arc::clone(&t)));
        Ok((t, origin))
    }

    /// The deepest cut worth proxies for `triangles` triangles: the deepest whose proxies cover
    /// TRIANGLES_PER_PROXY triangles on average. Deeper, a cut costs about what the exact mesh
    /// does, and its proxies are half of all the tree's nodes or more (most of the build).
    pub fn useful_depth(&self, triangles: usize) -> u32 {
        let most = (triangles / TRIANGLES_PER_PROXY).max(1);
        (0..=self.depth)
            .take_while(|&d| self.cut(d).len() <= most)
            .last()
            .unwrap_or(0)
    }

    fn gap(&self, i: u32) -> f32 {
        self.proxies[i as usize]
            .as_ref()
            .map_or(f32::INFINITY, |p| p.gap)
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

    /// The proxies of the cut at `d`, as the parts of one compound collider.
    pub fn parts(&self, d: u32) -> Vec<(Pose, SharedShape)> {
        self.cut(d)
            .into_iter()
            .filter_map(|i| self.proxies[i as usize].as_ref())
            .map(|p| (p.pose, p.shape.clone()))
            .collect()
    }

    /// The worst gap over the whole cut at `d`.
    pub fn cut_gap(&self, d: u32) -> f32 {
        self.cut(d)
            .into_iter()
            .map(|i| self.gap(i))
            .fold(0.0, f32::max)
    }

    /// Whether a proxy of the cut at `d` comes within `dist` of `center`.
    pub fn within(&self, d: u32, center: Vec3, dist: f32) -> bool {
        let near = |i: usize| box_distance(self.lo[i], self.hi[i], center) < dist;
        let mut stack = vec![0u32];
        while let Some(i) = stack.pop() {
            let i = i as usize;
            if !near(i) {
                continue;
            }
            match self.children[i] {
                Some((l, r)) if self.level[i] < d => stack.extend([l, r]),
                _ => {
                    let Some(p) = &self.proxies[i] else {
                        return true;
                    };
                    if p.shape.distance_to_point(&p.pose, center, true) < dist {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// Walks the cuts from depth 0 down for a ball at `center`, with nodes whose boxes are
    /// farther than `reach` from the centre ignored; `visit(d, probe)` returns whether to go
    /// deeper. `frontier` is scratch space.
    pub fn probe(
        &self,
        center: Vec3,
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
                nearest: f32::INFINITY,
            };
            for &i in frontier.iter() {
                p.gap = p.gap.max(self.gap(i));
                p.nearest = p.nearest.min(near(i));
            }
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
    use crate::physics::hausdorff::truth_of;

    /// Points on a proxy's surface, `n` per face edge, in world space.
    fn surface_points(p: &Proxy, n: usize) -> Vec<Vec3> {
        let (verts, faces) = match (p.shape.as_convex_polyhedron(), p.shape.as_cuboid()) {
            (Some(h), _) => h.to_trimesh(),
            (_, Some(c)) => c.to_trimesh(),
            _ => unreachable!("proxies are hulls or boxes"),
        };
        let mut out = Vec::new();
        for f in faces {
            let [a, b, c] = f.map(|i| p.pose.transform_point(verts[i as usize]));
            for i in 0..=n {
                for j in 0..=(n - i) {
                    let (u, v) = (i as f32 / n as f32, j as f32 / n as f32);
                    out.push(a + (b - a) * u + (c - a) * v);
                }
            }
        }
        out
    }

    /// The tree with proxies at every level.
    fn tree_of(m: &Mesh, kind: Kind) -> Tree {
        let tm = truth_of(m);
        let (mut t, bvh) = Tree::skeleton(m, BuildParams::default()).unwrap();
        let all = t.depth;
        t.build_proxies(&bvh, &tm, kind, all);
        t
    }

    fn sphere_tree(kind: Kind) -> (Mesh, Tree) {
        let m = icosphere(3);
        let t = tree_of(&m, kind);
        (m, t)
    }

    #[test]
    fn every_cut_contains_every_triangle_and_gaps_bound_the_surface_distance() {
        let meshes = [
            icosphere(3),
            crate::mesh::procedural::lumpy_torus(24, 12)
                .wound_outward()
                .unwrap(),
        ];
        for (mi, m) in meshes.iter().enumerate() {
            let tm = truth_of(m);
            let truth = Truth::new(&tm);
            for kind in [Kind::Hull, Kind::Box] {
                let t = tree_of(m, kind);
                assert!(t.depth >= 5);
                assert_eq!(t.stats.proxies, t.lo.len(), "every node has a proxy");
                assert!(t.stats.outside_m < 1e-5, "{kind:?}: {}", t.stats.outside_m);
                for d in 0..=t.depth {
                    // Each triangle lies in some proxy of the cut (its three corners in one
                    // convex proxy), as Rapier's GJK sees it: 3e-4, GJK's own error on the 0.2 mm
                    // thick hulls of flat leaves (measured 2e-4 at their vertices).
                    let parts = t.parts(d);
                    for k in 0..m.triangle_count() {
                        let tri = m.triangle(k);
                        let inside = parts.iter().any(|(pose, s)| {
                            tri.iter()
                                .all(|&p| s.distance_to_point(pose, p, true) <= 3e-4)
                        });
                        assert!(inside, "{kind:?} depth {d}: triangle {k} is in no proxy");
                    }
                    // Every sampled point of every proxy's surface outside the solid lies
                    // within the cut's gap of the true surface.
                    let g = t.cut_gap(d);
                    for i in t.cut(d) {
                        for p in surface_points(t.proxies[i as usize].as_ref().unwrap(), 6) {
                            // 1e-6: the f32 rounding of a distance at the mesh's unit scale.
                            let f = truth.signed_distance(p).max(0.0);
                            assert!(g + 1e-6 >= f, "mesh {mi} {kind:?} depth {d}: gap {g} < {f}");
                        }
                    }
                }
                let (top, deep) = (t.cut_gap(0), t.cut_gap(t.depth));
                if mi == 0 && kind == Kind::Hull {
                    // A convex mesh: every hull's outer faces are mesh faces, the rest is inside
                    // (what the bound gives for that is within its tolerance).
                    let tol = super::super::hausdorff::ABS_TOL_M;
                    assert!(top <= tol && deep <= tol, "{top} {deep}");
                } else {
                    // (The coarse torus's leaves of up to four triangles span half its tube.)
                    assert!(
                        deep < top / 3.0,
                        "mesh {mi} {kind:?}: deeper cuts are tighter ({top} {deep})"
                    );
                }
            }
        }
    }

    #[test]
    fn hulls_hug_the_surface_far_closer_than_boxes() {
        let m = crate::mesh::procedural::lumpy_torus(48, 24)
            .wound_outward()
            .unwrap();
        let (hulls, boxes) = (tree_of(&m, Kind::Hull), tree_of(&m, Kind::Box));
        // From depth 2 (quarters of the ring) a hull follows the tube where a box spans it.
        for d in 2..=hulls.depth {
            let (h, b) = (hulls.cut_gap(d), boxes.cut_gap(d));
            assert!(h < b / 2.0, "depth {d}: hull {h} vs box {b}");
        }
        let d = hulls.depth;
        assert!(hulls.cut_gap(d) < boxes.cut_gap(d) / 5.0);
    }

    #[test]
    fn the_proxy_cache_gives_back_what_was_built_and_refuses_damage() {
        let m = crate::mesh::procedural::lumpy_torus(24, 12)
            .wound_outward()
            .unwrap();
        let tm = truth_of(&m);
        let p = BuildParams::default();
        for kind in [Kind::Hull, Kind::Box] {
            let t = Tree::build(&m, p, Some((&tm, kind, None))).unwrap();
            let c = proxy_cache::Cached {
                proxies: t.proxies.clone(),
                stats: t.stats,
                proxy_depth: t.proxy_depth,
            };
            let bytes = proxy_cache::encode(&m, &p, kind, None, &c);
            let n = t.lo.len();
            let back = proxy_cache::decode(&bytes, &m, &p, kind, None, n).unwrap();
            assert_eq!((back.stats, back.proxy_depth), (t.stats, t.proxy_depth));
            for (a, b) in t.proxies.iter().zip(&back.proxies) {
                let (Some(a), Some(b)) = (a, b) else {
                    assert!(a.is_none() && b.is_none());
                    continue;
                };
                assert_eq!(
                    (a.gap, a.hull, a.faces, a.pose),
                    (b.gap, b.hull, b.faces, b.pose)
                );
                // The same solid: the same distances from a few points around it.
                for q in [
                    Vec3::ZERO,
                    Vec3::new(2.0, 0.3, 0.1),
                    Vec3::new(-0.5, 1.4, 0.4),
                ] {
                    let (da, db) = (
                        a.shape.distance_to_point(&a.pose, q, true),
                        b.shape.distance_to_point(&b.pose, q, true),
                    );
                    assert!((da - db).abs() < 1e-5, "{kind:?}: {da} vs {db}");
                }
            }
            let mut flipped = bytes.clone();
            let at = bytes.len() - 9;
            flipped[at] ^= 0x10;
            let other = if kind == Kind::Hull {
                Kind::Box
            } else {
                Kind::Hull
            };
            for (want, got) in [
                (
                    "corrupt",
                    proxy_cache::decode(&flipped, &m, &p, kind, None, n),
                ),
                // (A cut-off file fails the payload hash.)
                (
                    "corrupt",
                    proxy_cache::decode(&bytes[..bytes.len() - 5], &m, &p, kind, None, n),
                ),
                ("stale", proxy_cache::decode(&bytes, &m, &p, other, None, n)),
                (
                    "stale",
                    proxy_cache::decode(&bytes, &m, &p, kind, Some(3), n),
                ),
                (
                    "not an rrm",
                    proxy_cache::decode(b"hello", &m, &p, kind, None, n),
                ),
            ] {
                let why = got.err().unwrap_or_default();
                assert!(why.contains(want), "{kind:?} {want}: {why}");
            }
        }
    }

    #[test]
    fn probe_and_within_see_the_proxies_near_a_ball() {
        let (_, t) = sphere_tree(Kind::Hull);
        let mut f = Vec::new();
        let mut seen = Vec::new();
        // Just above the north pole.
        let c = Vec3::new(0.0, 1.05, 0.0);
        t.probe(c, 0.2, &mut f, |d, p| {
            seen.push((d, p));
            true
        });
        assert_eq!(seen.len() as u32, t.depth + 1);
        // The root's box reaches y = 1; its hull is the (convex) icosphere itself: no gap.
        assert!((seen[0].1.nearest - 0.05).abs() < 1e-5 && seen[0].1.gap < 1e-3);
        // The root's hull is the whole icosphere's, whose top vertex is at y = 1.
        assert!(t.within(0, c, 0.051) && !t.within(0, c, 0.049));
        assert!(t.within(t.depth, c, 0.051) && !t.within(t.depth, c, 0.049));
        let mut far = Vec::new();
        t.probe(Vec3::new(0.0, 3.0, 0.0), 0.2, &mut f, |_, p| {
            far.push(p);
            true
        });
        assert!(
            far.iter().all(|p| p.gap == 0.0 && p.nearest.is_infinite()),
            "nothing in reach"
        );
    }
}
