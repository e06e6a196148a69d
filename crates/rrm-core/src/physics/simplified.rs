//! The offset simplified meshes: the second kind of coarse stand-in for the static mesh (issue
//! 24). The mesh is decimated (meshoptimizer's quadric edge collapse, which keeps a subset of the
//! true vertices, the winding, and refuses collapses that flip a face) to a few levels of fewer
//! triangles, each collided with as a trimesh thickened by a sound bound on how far the true
//! surface lies outside it.
//!
//! Per level two one-sided bounds, both from `hausdorff` (a branch and bound, sound, not sampled):
//! - `reach_m`: every point of the true surface outside the level's solid lies within it of the
//!   level's surface. The level's collider gets a contact skin of the world's skin plus `reach_m`,
//!   so a ball kept a skin off it is kept a skin off every true point too (a true point outside
//!   is within `reach_m` of the level; one inside lies behind the level's surface, farther).
//! - a gap per triangle: every point of the triangle outside the true solid lies within it of the
//!   true surface (`gap_m` is the largest).
//!
//! A ball resting on the thickened level is then at most skin + `reach_m` + the largest gap of
//! the triangles near it above the true surface (`rest_gap_near`): the point of the level nearest
//! it is either outside the true solid (within its triangle's gap of it) or inside it (the true
//! surface is nearer still). Unlike a cut of hulls,
//! a level has a few large triangles where the true mesh has many small ones: the narrow phase's
//! cost, which grows with the mesh, is what it removes.

use super::coarse::{Origin, ProxyStats};
use super::hausdorff::Truth;
use super::proxy::Kind;
use super::{level_cache, proxy_cache};
use crate::mesh::Mesh;
use glam::Vec3;
use rapier3d::parry::bounding_volume::Aabb;
use rapier3d::parry::query::{PointQuery, Ray};
use rapier3d::parry::shape::{CompositeShapeRef, TriMesh, TriMeshFlags};
use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// The finest level keeps this share of the mesh's triangles, each coarser one 1/LEVEL_RATIO of
/// the one before it, down to MIN_TRIANGLES: the measured range (issue 24's experiment: 25% to
/// 0.3%), where the 69k bunny's coarsest level is 1/300 of it.
const FINEST_SHARE: f64 = 0.25;
const LEVEL_RATIO: f64 = 3.0;
const MIN_TRIANGLES: usize = 100;
/// meshoptimizer stops at a relative error; this large, the triangle count alone decides.
const NO_ERROR_LIMIT: f32 = 1.0;

/// What a level is, for reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LevelStats {
    pub triangles: usize,
    pub reach_m: f32,
    pub gap_m: f32,
}

/// One simplified level.
pub struct Level {
    pub triangles: usize,
    /// Every true point outside the level's solid lies within this of its surface (m).
    pub reach_m: f32,
    /// Every point of its surface outside the true solid lies within this of the true surface (m):
    /// the largest of `tri_gap`.
    pub gap_m: f32,
    /// The same bound for each of its triangles alone: a ball sees only those near it.
    tri_gap: Vec<f32>,
    pub vertices: Vec<Vec3>,
    pub faces: Vec<[u32; 3]>,
    /// For distance queries (whether a ball touches or overlaps the thickened level).
    shape: TriMesh,
}

impl Level {
    /// A level from its mesh and bounds; None where Rapier refuses the mesh (not a closed,
    /// consistently wound surface, which decimate checked; a cache file's could be anything).
    pub fn new(
        vertices: Vec<Vec3>,
        faces: Vec<[u32; 3]>,
        reach_m: f32,
        tri_gap: Vec<f32>,
    ) -> Option<Level> {
        if tri_gap.len() != faces.len() {
            return None;
        }
        let shape =
            TriMesh::with_flags(vertices.clone(), faces.clone(), TriMeshFlags::ORIENTED).ok()?;
        Some(Level {
            triangles: faces.len(),
            reach_m,
            gap_m: tri_gap.iter().copied().fold(0.0, f32::max),
            tri_gap,
            vertices,
            faces,
            shape,
        })
    }

    /// Each triangle's gap bound (m).
    pub fn tri_gap(&self) -> &[f32] {
        &self.tri_gap
    }

    pub fn stats(&self) -> LevelStats {
        LevelStats {
            triangles: self.triangles,
            reach_m: self.reach_m,
            gap_m: self.gap_m,
        }
    }

    /// How far above the true surface, beyond the world's skin, a ball within `dist` of the
    /// thickened level at `p` can rest (m): its reach plus the largest gap of its triangles
    /// within that distance; 0 if none is (nothing to rest on).
    pub fn rest_gap_near(&self, p: Vec3, dist: f32) -> f32 {
        let r = Vec3::splat(dist + self.reach_m);
        let aabb = Aabb::new(p - r, p + r);
        let g = self
            .shape
            .bvh()
            .intersect_aabb(&aabb)
            .map(|t| self.tri_gap[t as usize])
            .fold(f32::NEG_INFINITY, f32::max);
        if g == f32::NEG_INFINITY {
            0.0
        } else {
            self.reach_m + g
        }
    }

    /// Whether `p` lies within `dist` of the level thickened by `reach_m` (or inside it). The
    /// projection stops at that distance (an unbounded one from afar visits much of a fine
    /// level); beyond it, `p` overlaps only if it is inside.
    pub fn within(&self, p: Vec3, dist: f32) -> bool {
        self.shape
            .project_local_point_with_max_dist(p, false, dist + self.reach_m)
            .is_some()
            || self.inside(p)
    }

    /// Whether `p` is inside the level's solid: the first face a ray from it meets faces away
    /// from it (the level is closed and wound outward; the direction is skewed so that it does
    /// not run along the axis-aligned edges generated meshes have).
    fn inside(&self, p: Vec3) -> bool {
        let dir = Vec3::new(0.5377, 0.8122, 0.2261).normalize();
        CompositeShapeRef(&self.shape)
            .cast_local_ray_and_get_normal(&Ray::new(p, dir), f32::MAX, false)
            .is_some_and(|(t, _)| {
                let [a, b, c] = self.faces[t as usize].map(|i| self.vertices[i as usize]);
                (b - a).cross(c - a).dot(dir) > 0.0
            })
    }

    /// Distance from `p` to the level's solid (0 inside; the pseudo-normals tell).
    fn distance(&self, p: Vec3) -> f32 {
        let proj = self.shape.project_local_point(p, false);
        if proj.is_inside {
            0.0
        } else {
            p.distance(proj.point)
        }
    }
}

/// The levels of one mesh, coarsest first.
pub struct Levels {
    pub levels: Vec<Level>,
    /// Decimations refused (not a closed, consistently wound surface, or Rapier refused them).
    pub refused: usize,
    pub build_ms: f64,
}

impl Levels {
    /// A lower bound on the distance from `p` to every triangle of levels `used` thickened by
    /// their reach, from one distance query to the coarsest level (a few hundred triangles; the
    /// true mesh's best-first search visits thousands from afar): the true surface lies within
    /// the coarsest level's reach of it, and each level's surface inside the true solid or
    /// within its gap of the true surface. Negative: no bound.
    pub fn clear_of(&self, used: &[usize], p: Vec3) -> f32 {
        let Some(coarsest) = self.levels.first() else {
            return f32::NEG_INFINITY;
        };
        let far = used
            .iter()
            .map(|&l| self.levels[l].gap_m + self.levels[l].reach_m)
            .fold(0.0, f32::max);
        coarsest.distance(p) - coarsest.reach_m - far
    }

    /// As the cuts' stats: a level counts as a proxy, its triangles as faces.
    pub fn stats(&self) -> ProxyStats {
        ProxyStats {
            kind: Some(Kind::Offset),
            proxies: self.levels.len(),
            hulls: 0,
            faces: self.levels.iter().map(|l| l.triangles).sum(),
            outside_m: 0.0,
            refused: self.refused,
            build_ms: self.build_ms,
        }
    }
}

/// Level sets `shared` keeps (each a fraction of its mesh's size).
const SHARED_LEVELS: usize = 4;
static SHARED: Mutex<Vec<(u64, Arc<Levels>)>> = Mutex::new(Vec::new());

/// `build`, kept in memory for the last few meshes, so that worlds made again on a mesh (a
/// benchmark's, a viewer's restart) do not build again, and on disk (`level_cache`), so that
/// the next process does not either.
pub fn shared(mesh: &Mesh, truth: &TriMesh) -> (Arc<Levels>, Origin) {
    let key = mesh.content_hash();
    let mut kept = SHARED.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, l)) = kept.iter().find(|(k, _)| *k == key) {
        return (Arc::clone(l), Origin::Memory);
    }
    let path = level_cache::path(mesh);
    let mut origin = Origin::Built;
    let loaded = path.as_ref().and_then(|p| {
        let bytes = std::fs::read(p).ok()?;
        level_cache::decode(&bytes, mesh)
            .map_err(|why| origin = Origin::Rebuilt(why))
            .ok()
    });
    let l = match loaded {
        Some(l) => {
            origin = Origin::Disk;
            l
        }
        None => {
            let l = build(mesh, truth);
            if let Some(p) = &path {
                proxy_cache::store(p, &level_cache::encode(mesh, &l));
            }
            l
        }
    };
    let l = Arc::new(l);
    if kept.len() == SHARED_LEVELS {
        kept.remove(0);
    }
    kept.push((key, Arc::clone(&l)));
    (l, origin)
}

/// The triangle counts aimed at for a mesh of `n`, coarsest first.
fn targets(n: usize) -> Vec<usize> {
    let mut t = Vec::new();
    let mut c = n as f64 * FINEST_SHARE;
    while c >= MIN_TRIANGLES as f64 {
        t.push(c.round() as usize);
        c /= LEVEL_RATIO;
    }
    t.reverse();
    t
}

/// The faces less every pair on the same three vertices (a fin of zero volume, left where the
/// collapses pinched a thin part: its edges are run twice in one direction).
fn without_fins(faces: Vec<[u32; 3]>) -> Vec<[u32; 3]> {
    let mut count: HashMap<[u32; 3], u32> = HashMap::new();
    let sorted = |mut f: [u32; 3]| {
        f.sort_unstable();
        f
    };
    for &f in &faces {
        *count.entry(sorted(f)).or_insert(0) += 1;
    }
    faces
        .into_iter()
        .filter(|&f| count[&sorted(f)] == 1)
        .collect()
}

/// A decimation of `mesh` to about `target` triangles, with only the vertices it uses; None
/// where it is not a closed, consistently wound surface Rapier accepts.
fn decimate(mesh: &Mesh, target: usize) -> Option<(Vec<Vec3>, Vec<[u32; 3]>, TriMesh)> {
    let flat: Vec<u32> = mesh.faces().iter().flatten().copied().collect();
    let positions: Vec<[f32; 3]> = mesh.vertices().iter().map(|v| v.to_array()).collect();
    let idx = meshopt::simplify_decoder(
        &flat,
        &positions,
        target * 3,
        NO_ERROR_LIMIT,
        meshopt::SimplifyOptions::empty(),
        None,
    );
    // Keep only the vertices used, in first-use order (deterministic).
    let mut remap = vec![u32::MAX; positions.len()];
    let mut vertices = Vec::new();
    let faces: Vec<[u32; 3]> = idx
        .chunks_exact(3)
        .map(|f| {
            [f[0], f[1], f[2]].map(|v| {
                let r = &mut remap[v as usize];
                if *r == u32::MAX {
                    *r = vertices.len() as u32;
                    vertices.push(positions[v as usize]);
                }
                *r
            })
        })
        .collect();
    let faces = without_fins(faces);
    let m = Mesh::new(vertices, faces).ok()?;
    if m.dropped() > 0 || m.check_closed().is_err() || m.signed_volume6() <= 0.0 {
        return None;
    }
    let (v, f) = (m.vertices().to_vec(), m.faces().to_vec());
    let shape = TriMesh::with_flags(v.clone(), f.clone(), TriMeshFlags::ORIENTED).ok()?;
    Some((v, f, shape))
}

/// `f` of every item, in order, over the machine's threads (interleaved, so that each gets
/// hard and easy items alike).
fn par_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let f = &f;
    let parts: Vec<Vec<R>> = std::thread::scope(|sc| {
        let jobs: Vec<_> = (0..threads)
            .map(|k| sc.spawn(move || items.iter().skip(k).step_by(threads).map(f).collect()))
            .collect();
        jobs.into_iter()
            .map(|j| j.join().expect("a level bound thread panicked"))
            .collect()
    });
    let mut its: Vec<_> = parts.into_iter().map(Vec::into_iter).collect();
    (0..items.len())
        .map(|i| its[i % threads].next().expect("one result per item"))
        .collect()
}

/// The levels of `mesh` (closed and wound outward), bounded against `truth` (its oriented
/// trimesh).
pub fn build(mesh: &Mesh, truth: &TriMesh) -> Levels {
    let t0 = Instant::now();
    let true_side = Truth::new(truth);
    let all: Vec<[Vec3; 3]> = (0..mesh.triangle_count())
        .map(|i| mesh.triangle(i))
        .collect();
    let mut made: Vec<(Vec<Vec3>, Vec<[u32; 3]>, TriMesh)> = Vec::new();
    let mut refused = 0;
    for target in targets(mesh.triangle_count()) {
        match decimate(mesh, target) {
            None => refused += 1,
            // A level no coarser than the one before adds nothing.
            Some(d) if made.last().is_some_and(|m| m.1.len() >= d.1.len()) => {}
            Some(d) => made.push(d),
        }
    }
    // Both bounds of every level: per triangle of the level against the truth, and the whole
    // truth against each level (one job each, beside the triangles' many small ones).
    enum Job<'a> {
        Tri([Vec3; 3]),
        Reach(&'a TriMesh),
    }
    let mut jobs: Vec<Job> = made.iter().map(|m| Job::Reach(&m.2)).collect();
    for (v, f, _) in &made {
        jobs.extend(f.iter().map(|f| Job::Tri(f.map(|i| v[i as usize]))));
    }
    let all = &all;
    let bounds = par_map(&jobs, |j| match j {
        Job::Tri(t) => true_side.gap_bound(std::slice::from_ref(t)),
        Job::Reach(shape) => Truth::new(shape).gap_bound(all),
    });
    let (reach, mut tri_gaps) = bounds.split_at(made.len());
    let levels = made
        .into_iter()
        .zip(reach)
        .map(|((vertices, faces, _), &reach_m)| {
            let tri_gap;
            (tri_gap, tri_gaps) = tri_gaps.split_at(faces.len());
            Level::new(vertices, faces, reach_m, tri_gap.to_vec()).expect("decimate checked it")
        })
        .collect();
    Levels {
        levels,
        refused,
        build_ms: t0.elapsed().as_secs_f64() * 1e3,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::icosphere;
    use crate::physics::hausdorff::truth_of;

    #[test]
    fn the_targets_run_from_coarse_to_a_quarter() {
        assert_eq!(targets(5032), vec![140, 419, 1258]);
        assert!(targets(300).is_empty(), "too small to simplify");
    }

    #[test]
    fn levels_are_closed_coarser_first_and_their_bounds_hold_at_samples() {
        // A sphere of 5,120 triangles: every level is a closed polyhedron inscribed in it (its
        // vertices are the sphere's), so the sphere lies outside each level by about the
        // sagitta of its faces (reach), and the level lies inside the sphere (gap ~0).
        let m = icosphere(4);
        let tm = truth_of(&m);
        let ls = build(&m, &tm);
        assert!(ls.levels.len() >= 2, "{} levels", ls.levels.len());
        assert_eq!(ls.refused, 0);
        for w in ls.levels.windows(2) {
            assert!(w[0].triangles < w[1].triangles);
            assert!(w[0].reach_m >= w[1].reach_m, "coarser is farther");
        }
        for l in &ls.levels {
            // Every true vertex and face centre is within reach of the level (sampled, below the
            // sound bound) and the bound is no looser than a tolerance above the sampled worst.
            let worst = m
                .vertices()
                .iter()
                .copied()
                .chain((0..m.triangle_count()).map(|i| {
                    let t = m.triangle(i);
                    (t[0] + t[1] + t[2]) / 3.0
                }))
                .map(|p| l.distance(p))
                .fold(0.0f32, f32::max);
            assert!(worst <= l.reach_m, "{worst} beyond the bound {}", l.reach_m);
            assert!(
                l.reach_m <= worst * 1.2 + 2e-3,
                "{} loose ({worst})",
                l.reach_m
            );
            // Inscribed: the level's surface is inside the sphere, no gap above it.
            assert!(l.gap_m <= 2e-3, "gap {}", l.gap_m);
            assert!(l.within(Vec3::ZERO, 0.0), "the centre is inside the level");
            assert!(!l.within(Vec3::Y * 1.5, 0.4), "0.5 out is out");
            // Near it, a ball sees its reach plus its nearby triangles' gaps; far off, nothing.
            let near = l.rest_gap_near(Vec3::Y * 1.05, 0.1);
            assert!(near >= l.reach_m && near <= l.reach_m + l.gap_m, "{near}");
            assert_eq!(l.rest_gap_near(Vec3::Y * 3.0, 0.1), 0.0);
        }
    }

    /// The lumpy torus's levels: real gaps (its bumps stand above their chords), and a hole.
    fn torus_levels() -> Levels {
        let m = crate::mesh::procedural::lumpy_torus(40, 60)
            .wound_outward()
            .expect("closed");
        let ls = build(&m, &truth_of(&m));
        assert!(!ls.levels.is_empty(), "refused {}", ls.refused);
        ls
    }

    /// Points around the torus, inside and out.
    fn points_around(n: usize) -> Vec<Vec3> {
        let mut rng = crate::rng::Rng::new(7);
        (0..n)
            .map(|_| {
                (Vec3::new(rng.f32(), rng.f32(), rng.f32()) * 2.0 - 1.0) * Vec3::new(2.5, 2.5, 1.5)
            })
            .collect()
    }

    #[test]
    fn within_is_the_distance_to_the_thickened_solid() {
        let ls = torus_levels();
        let mut seen = [0; 3];
        for p in points_around(3000) {
            for l in &ls.levels {
                for dist in [0.0, 0.05, 0.3] {
                    let d = l.distance(p);
                    // Skip the f32 rounding band at the threshold itself.
                    if (d - dist - l.reach_m).abs() < 1e-5 {
                        continue;
                    }
                    let want = d <= dist + l.reach_m;
                    assert_eq!(l.within(p, dist), want, "at {p}, {dist}: distance {d}");
                    seen[usize::from(want) + usize::from(d == 0.0)] += 1;
                }
            }
        }
        assert!(
            seen.iter().all(|&n| n > 100),
            "out / near / inside: {seen:?}"
        );
    }

    #[test]
    fn clear_of_bounds_the_distance_to_every_thickened_level() {
        let ls = torus_levels();
        let used: Vec<usize> = (0..ls.levels.len()).collect();
        let (mut bounded, mut tight) = (0, 0.0f32);
        for p in points_around(2000) {
            let clear = ls.clear_of(&used, p);
            if clear <= 0.0 {
                continue;
            }
            bounded += 1;
            for l in &ls.levels {
                // Its solid's distance less its reach: what a ball's reach must cross to touch.
                let d = l.distance(p) - l.reach_m;
                // f32 rounding of two distance queries at metre scale.
                assert!(clear <= d + 1e-5, "{clear} above {d} at {p}");
                tight = tight.max(clear / d);
            }
        }
        assert!(bounded > 500, "only {bounded} points bounded");
        // Its deficit is a constant (the reaches and gaps), so far out it nears the distance.
        assert!(tight > 0.8, "the bound is loose everywhere ({tight})");
    }
}
