//! A sound upper bound on the one-sided Hausdorff distance from a proxy's surface to the true
//! mesh: how far above the true surface any point of the proxy can be, so how far above it a
//! body resting on the proxy can float.
//!
//! Only proxy points outside the true solid count: a body outside the solid (where every body
//! starts, and the proxies, which contain the whole surface, keep it) cannot touch a point inside
//! it. A hull's faces that cut through the solid, behind its surface patch, are no gap.
//!
//! Branch and bound over the proxy's triangles, on f(p) = max(0, signed distance to the mesh).
//! On a cell (a sub-triangle), the distance to one fixed mesh triangle is convex, so it peaks at a
//! corner: f is at most the smallest, over a few candidate triangles (those nearest the cell's
//! corners), of the largest corner distance to that triangle. The signed distance is 1-Lipschitz,
//! so f is also at most max(0, min over corners of (signed distance + the farthest the cell
//! reaches from that corner)): 0 for a cell well inside the solid. f is at least its value at any
//! corner. Those bounds shrink only with the cell where a face runs into the surface (the rim of a
//! hull's face behind a convex patch, where f is 0 but the bounds are the cell's size), so a cell
//! is also certified inside: if a copy of it shrunk towards its centroid meets no mesh triangle
//! and that centroid is inside, the copy is inside the solid (f = 0 on it), and f on the cell is at
//! most the distance to the copy (f is 1-Lipschitz). The cell with the largest upper bound is
//! certified or split in four at its edge midpoints until that bound is within tolerance of the
//! largest value found; the bound returned is that upper bound, never the estimate. A proxy face
//! lying on a mesh triangle is settled by one cell.

use glam::Vec3;
use rapier3d::parry::math::Pose;
use rapier3d::parry::query::{intersection_test, PointQuery, PointQueryWithLocation};
use rapier3d::parry::shape::{TriMesh, Triangle};
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap, HashSet};

/// Stop refining once the bound is within this of the largest distance found (m) ...
pub(super) const ABS_TOL_M: f32 = 1.5e-3;
/// ... or within this fraction of it: a gap is compared with an acuity limit of several
/// millimetres to centimetres at the scene's distances (0.18 degrees at the fovea's edge is 8 mm
/// at 2.6 m), so half a millimetre or 5% is below what matters.
const REL_TOL: f32 = 0.1;
/// A certified cell's bound: the shrunk copy lies this close to every point of the cell (m).
const CERTIFIED_M: f32 = 0.5 * ABS_TOL_M;
/// Most cells split per proxy, or per triangle of a large one (a simplified mesh, or the true
/// mesh against one); past it the bound is still sound, only looser.
const MAX_SPLITS: usize = 20_000;
const SPLITS_PER_TRIANGLE: usize = 8;

struct Cell {
    corners: [Vec3; 3],
    /// Signed distances of the corners to the mesh (negative inside).
    sd: [f32; 3],
    /// The candidate mesh triangle giving the bound (carried over to the cell's children).
    best: u32,
    upper: f32,
    /// Certification was tried (it is tried once).
    tried: bool,
}

impl PartialEq for Cell {
    fn eq(&self, o: &Self) -> bool {
        self.upper == o.upper
    }
}
impl Eq for Cell {}
impl PartialOrd for Cell {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Cell {
    fn cmp(&self, o: &Self) -> Ordering {
        self.upper.total_cmp(&o.upper)
    }
}

/// The true mesh, answering distances: a closed mesh's trimesh with pseudo-normals
/// (`TriMeshFlags::ORIENTED`), so that a point knows whether it is inside. A hull's corners are
/// mesh vertices and most of a small hull's faces are mesh faces: those are looked up, not
/// projected.
pub struct Truth<'a> {
    mesh: &'a TriMesh,
    /// Mesh vertices by their positions' bits.
    vertex: HashMap<[u32; 3], u32>,
    /// A triangle through each vertex.
    incident: Vec<u32>,
    /// The mesh's faces, as sorted vertex triples.
    faces: HashSet<[u32; 3]>,
}

fn key(p: Vec3) -> [u32; 3] {
    p.to_array().map(f32::to_bits)
}

impl<'a> Truth<'a> {
    pub fn new(mesh: &'a TriMesh) -> Truth<'a> {
        let vertex = mesh
            .vertices()
            .iter()
            .enumerate()
            .map(|(i, &v)| (key(v), i as u32))
            .collect();
        let mut incident = vec![0; mesh.vertices().len()];
        let mut faces = HashSet::with_capacity(mesh.indices().len());
        for (t, f) in mesh.indices().iter().enumerate() {
            for &v in f {
                incident[v as usize] = t as u32;
            }
            let mut f = *f;
            f.sort_unstable();
            faces.insert(f);
        }
        Truth {
            mesh,
            vertex,
            incident,
            faces,
        }
    }

    /// Whether the triangle is one of the mesh's faces.
    fn is_face(&self, tri: &[Vec3; 3]) -> bool {
        let mut f = [0u32; 3];
        for (k, &p) in tri.iter().enumerate() {
            match self.vertex.get(&key(p)) {
                Some(&v) => f[k] = v,
                None => return false,
            }
        }
        f.sort_unstable();
        self.faces.contains(&f)
    }

    /// Signed distance to the mesh's surface (m), negative inside.
    #[cfg(test)]
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        self.nearest(p).0
    }

    /// (signed distance to the mesh's surface, negative inside; the nearest triangle).
    fn nearest(&self, p: Vec3) -> (f32, u32) {
        if let Some(&v) = self.vertex.get(&key(p)) {
            return (0.0, self.incident[v as usize]);
        }
        let (proj, (id, _)) = self.mesh.project_local_point_and_get_location(p, false);
        let d = (p - proj.point).length();
        (if proj.is_inside { -d } else { d }, id)
    }

    /// The largest distance from the cell's corners to triangle `t`.
    fn corner_max(&self, corners: &[Vec3; 3], t: u32) -> f32 {
        let tri = self.mesh.triangle(t);
        corners
            .iter()
            .map(|&c| tri.distance_to_local_point(c, true))
            .fold(0.0, f32::max)
    }

    fn cell(&self, corners: [Vec3; 3], sd: [f32; 3], cands: [u32; 4], cap: f32) -> Cell {
        let [a, b, c] = corners;
        let reach = [
            a.distance(b).max(a.distance(c)),
            b.distance(a).max(b.distance(c)),
            c.distance(a).max(c.distance(b)),
        ];
        let lipschitz = (0..3)
            .map(|k| sd[k] + reach[k])
            .fold(f32::INFINITY, f32::min);
        let (best, near) = cands
            .iter()
            .map(|&t| (t, self.corner_max(&corners, t)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("four candidates");
        Cell {
            corners,
            sd,
            best,
            upper: near.min(cap).min(lipschitz.max(0.0)),
            tried: false,
        }
    }

    /// If the cell is certified inside (see the module's note), its bound: CERTIFIED_M.
    fn certify(&self, corners: &[Vec3; 3]) -> Option<f32> {
        let centroid = (corners[0] + corners[1] + corners[2]) / 3.0;
        if self.nearest(centroid).0 >= 0.0 {
            return None;
        }
        let far = corners
            .iter()
            .map(|c| c.distance(centroid))
            .fold(0.0, f32::max);
        let keep = 1.0 - (CERTIFIED_M / far).min(1.0);
        let [a, b, c] = corners.map(|p| centroid + (p - centroid) * keep);
        let shrunk = Triangle::new(a, b, c);
        let meets = intersection_test(&Pose::IDENTITY, &shrunk, &Pose::IDENTITY, self.mesh)
            .map_or(true, |i| i.intersecting);
        (!meets).then_some(CERTIFIED_M)
    }

    /// An upper bound on f over `tris` (m): how far above the true surface a point of them
    /// outside the solid can be. Sound up to f32 rounding of the distances (far below a
    /// millimetre at the scene's sizes).
    pub fn gap_bound(&self, tris: &[[Vec3; 3]]) -> f32 {
        let mut lower = 0.0f32;
        let mut heap = BinaryHeap::with_capacity(tris.len() * 4);
        for tri in tris.iter().filter(|t| !self.is_face(t)) {
            let centroid = (tri[0] + tri[1] + tri[2]) / 3.0;
            let mut cands = [0u32; 4];
            let mut sd = [0.0f32; 4];
            for (k, &p) in tri.iter().chain([&centroid]).enumerate() {
                (sd[k], cands[k]) = self.nearest(p);
                lower = lower.max(sd[k]);
            }
            heap.push(self.cell(*tri, [sd[0], sd[1], sd[2]], cands, f32::INFINITY));
        }
        let mut splits = 0;
        let most = MAX_SPLITS.max(SPLITS_PER_TRIANGLE * tris.len());
        while let Some(top) = heap.peek() {
            if top.upper <= lower + ABS_TOL_M.max(REL_TOL * lower) || splits >= most {
                break;
            }
            let mut c = heap.pop().expect("peeked");
            if !c.tried {
                c.tried = true;
                if let Some(u) = self.certify(&c.corners) {
                    c.upper = c.upper.min(u);
                    heap.push(c);
                    continue;
                }
            }
            splits += 1;
            let [a, b, d] = c.corners;
            let [sa, sb, sd] = c.sd;
            let (ab, bd, da) = ((a + b) * 0.5, (b + d) * 0.5, (d + a) * 0.5);
            let mids = [ab, bd, da].map(|p| {
                let n = self.nearest(p);
                lower = lower.max(n.0);
                n
            });
            let ([sab, sbd, sda], [tab, tbd, tda]) = (mids.map(|m| m.0), mids.map(|m| m.1));
            // The best of the parent's candidates carries over to every child.
            let keep = c.best;
            for (corners, sds, near) in [
                ([a, ab, da], [sa, sab, sda], [tab, tda]),
                ([ab, b, bd], [sab, sb, sbd], [tab, tbd]),
                ([da, bd, d], [sda, sbd, sd], [tda, tbd]),
                ([ab, bd, da], [sab, sbd, sda], [tab, tbd]),
            ] {
                let cands = [keep, near[0], near[1], tda];
                heap.push(self.cell(corners, sds, cands, c.upper));
            }
        }
        heap.peek().map_or(lower, |c| c.upper.max(lower))
    }
}

/// A closed mesh's trimesh with pseudo-normals, as `Truth` needs (for the tests here and of the
/// stand-ins built on it).
#[cfg(test)]
pub(super) fn truth_of(m: &crate::mesh::Mesh) -> TriMesh {
    use rapier3d::parry::shape::TriMeshFlags;
    TriMesh::with_flags(
        m.vertices().to_vec(),
        m.faces().to_vec(),
        TriMeshFlags::ORIENTED,
    )
    .expect("a closed mesh")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::icosphere;

    #[test]
    fn a_face_of_the_mesh_has_no_gap_and_a_lifted_one_its_height() {
        let m = icosphere(2);
        let tm = truth_of(&m);
        let t = Truth::new(&tm);
        let tri = m.triangle(7);
        // A mesh face lies on the mesh (its distances there are f32 rounding, ~1e-7).
        assert!(t.gap_bound(&[tri]) < 1e-6);
        // A small triangle 0.3 above the sphere's top: every point of it is ~0.3 away (the
        // sphere's chords sit a little inside it, so a bit more).
        let up = Vec3::Y * 1.3;
        let small = [
            up + Vec3::X * 0.01,
            up - Vec3::X * 0.01,
            up + Vec3::Z * 0.01,
        ];
        let g = t.gap_bound(&[small]);
        let sampled = t.nearest(up).0;
        assert!(g >= sampled && g <= sampled + 0.01, "{g} vs {sampled}");
    }

    #[test]
    fn the_bound_is_above_every_sampled_distance_and_near_the_largest() {
        // A big triangle cutting through the sphere: outside it, distances grow from 0 (where it
        // crosses the surface) to about 1.1 at its far corner; inside, they count as 0. The
        // grid's spacing (2 cm) and the distance being 1-Lipschitz put the sampled maximum within
        // 2 cm of the true one.
        let m = icosphere(3);
        let tm = truth_of(&m);
        let t = Truth::new(&tm);
        let tri = [
            Vec3::new(-1.5, 0.1, -1.0),
            Vec3::new(1.5, 0.1, -1.0),
            Vec3::new(0.0, 0.1, 2.0),
        ];
        let g = t.gap_bound(&[tri]);
        let mut worst = 0.0f32;
        let n = 150;
        for i in 0..=n {
            for j in 0..=(n - i) {
                let (u, v) = (i as f32 / n as f32, j as f32 / n as f32);
                let p = tri[0] + (tri[1] - tri[0]) * u + (tri[2] - tri[0]) * v;
                worst = worst.max(t.nearest(p).0);
            }
        }
        assert!(worst > 0.9, "the far corner is outside");
        // Inside the solid, however deep, is no gap.
        let inner = [
            Vec3::new(-0.3, 0.0, -0.3),
            Vec3::new(0.3, 0.0, -0.3),
            Vec3::new(0.0, 0.0, 0.4),
        ];
        assert!(t.gap_bound(&[inner]) <= CERTIFIED_M);
        assert!(g >= worst, "bound {g} below a sampled distance {worst}");
        assert!(
            g <= worst + ABS_TOL_M.max(REL_TOL * worst) + 0.02,
            "bound {g} loose against {worst}"
        );
    }
}
