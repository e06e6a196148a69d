//! The coarse stand-in for one BVH node: a convex solid that contains the node's triangles, and
//! the bound on how far its surface lies from the true mesh (`hausdorff`).
//!
//! `Kind::Hull` is the convex hull of the node's vertices (Rapier collides it as a convex
//! polyhedron): it hugs the triangles wherever the surface is convex. A node whose vertices span
//! no volume (a leaf of one triangle, a flat patch) gets the hull of its points moved
//! MIN_HALF_EXTENT_M off their plane to both sides; collinear ones get their box. `Kind::Box` is
//! the node's bounding box, kept for comparison (a box is loose wherever the surface curves),
//! thickened to MIN_HALF_EXTENT_M where flat.

use super::hausdorff::Truth;
use crate::error::{invalid, Result};
use glam::Vec3;
use rapier3d::parry::math::Pose;
use rapier3d::parry::shape::{ConvexPolyhedron, SharedShape};
use rapier3d::parry::transformation::try_convex_hull;

/// Smallest half thickness of a proxy (m): flat nodes still make a solid; growing a proxy keeps it
/// containing the mesh.
const MIN_HALF_EXTENT_M: f32 = 1e-4;
/// A hull leaving one of its points farther outside than this (m) is refused: far inside the
/// contact skin (3 mm), which keeps bodies off the proxy.
const OUTSIDE_M: f32 = 1e-5;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Hull,
    Box,
    /// Not a proxy per node: simplified levels of the whole mesh (`simplified`).
    Offset,
}

impl Kind {
    pub fn parse(s: &str) -> Result<Kind> {
        match s {
            "hull" => Ok(Kind::Hull),
            "box" => Ok(Kind::Box),
            "offset" => Ok(Kind::Offset),
            _ => Err(invalid(format!(
                "proxy must be 'hull', 'box' or 'offset', got '{s}'"
            ))),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Kind::Hull => "hull",
            Kind::Box => "box",
            Kind::Offset => "offset",
        }
    }
}

#[derive(Clone)]
pub struct Proxy {
    pub pose: Pose,
    pub shape: SharedShape,
    /// Upper bound on the distance from any point of its surface outside the true solid to the
    /// true surface (m): how far above it a body resting on the proxy can be.
    pub gap: f32,
    /// What a parent's hull is built from: a hull's vertices, or the node's own points where it
    /// is flat (handed to the parent during the build, empty after it).
    pub points: Vec<Vec3>,
    /// Whether it is a hull (false: a box).
    pub hull: bool,
    /// A hull's vertices and faces, as quickhull gave them and the polyhedron was made from
    /// (what the proxy cache stores).
    pub mesh: Option<(Vec<Vec3>, Vec<[u32; 3]>)>,
    /// Faces (triangles) of its surface.
    pub faces: usize,
    /// How far the farthest of the node's points lies outside it (m): 0 for a box; for a hull,
    /// quickhull's rounding (micrometres at most, inside the contact skin).
    pub outside_m: f32,
}

fn box_triangles(lo: Vec3, hi: Vec3) -> Vec<[Vec3; 3]> {
    let c = |i: usize| {
        Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        )
    };
    // Each face as two triangles, by its corners' indices.
    const FACES: [[usize; 4]; 6] = [
        [0, 2, 6, 4],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 3, 7, 6],
        [0, 1, 3, 2],
        [4, 5, 7, 6],
    ];
    FACES
        .iter()
        .flat_map(|f| [[c(f[0]), c(f[1]), c(f[2])], [c(f[0]), c(f[2]), c(f[3])]])
        .collect()
}

fn bounding_box(points: &[Vec3]) -> (Vec3, Vec3) {
    let lo = points.iter().copied().fold(Vec3::INFINITY, Vec3::min);
    let hi = points.iter().copied().fold(Vec3::NEG_INFINITY, Vec3::max);
    let c = (lo + hi) * 0.5;
    let h = ((hi - lo) * 0.5).max(Vec3::splat(MIN_HALF_EXTENT_M));
    (c - h, c + h)
}

fn make_box(points: Vec<Vec3>, truth: &Truth) -> Proxy {
    let (lo, hi) = bounding_box(&points);
    let h = (hi - lo) * 0.5;
    Proxy {
        pose: Pose::from_translation((lo + hi) * 0.5),
        shape: SharedShape::cuboid(h.x, h.y, h.z),
        gap: truth.gap_bound(&box_triangles(lo, hi)),
        points,
        hull: false,
        mesh: None,
        faces: 12,
        outside_m: 0.0,
    }
}

/// The normal of the plane through the points, if they span one (not collinear).
fn plane_normal(points: &[Vec3]) -> Option<Vec3> {
    let p0 = *points.first()?;
    let far = |from: &dyn Fn(Vec3) -> f32| {
        points
            .iter()
            .copied()
            .max_by(|&a, &b| from(a).total_cmp(&from(b)))
    };
    let p1 = far(&|p| p.distance_squared(p0))?;
    let axis = (p1 - p0).try_normalize()?;
    let p2 = far(&|p| (p - p0).cross(axis).length_squared())?;
    (p1 - p0).cross(p2 - p0).try_normalize()
}

/// A convex hull: its vertices, its faces, the polyhedron, how far the farthest point it was
/// built from lies outside it.
type Hull = (Vec<Vec3>, Vec<[u32; 3]>, ConvexPolyhedron, f32);

/// How far the farthest of `points` lies outside the hull `verts`/`faces` (m), by the face
/// planes, each oriented away from the hull's centroid (GJK's distance, off by 0.2 mm on thin
/// hulls, cannot measure this).
fn outside(points: &[Vec3], verts: &[Vec3], faces: &[[u32; 3]]) -> f32 {
    let c = verts.iter().sum::<Vec3>() / verts.len() as f32;
    faces
        .iter()
        .filter_map(|f| {
            let [a, b, d] = f.map(|i| verts[i as usize]);
            let n = (b - a).cross(d - a).try_normalize()?;
            let n = if n.dot(c - a) > 0.0 { -n } else { n };
            Some(points.iter().map(|&p| n.dot(p - a)).fold(0.0, f32::max))
        })
        .fold(0.0, f32::max)
}

/// The hull of `points`, if they span a volume and keep inside it.
fn hull(points: &[Vec3]) -> Option<Hull> {
    let (verts, faces) = try_convex_hull(points).ok().filter(|(_, f)| f.len() >= 4)?;
    let out = outside(points, &verts, &faces);
    let poly = ConvexPolyhedron::from_convex_mesh(verts.clone(), &faces)?;
    (out <= OUTSIDE_M).then_some((verts, faces, poly, out))
}

/// The proxy of a node whose vertices (or its children's proxies' `points`) are `points`.
pub fn build(kind: Kind, points: Vec<Vec3>, truth: &Truth) -> Proxy {
    if kind == Kind::Box {
        return make_box(points, truth);
    }
    if let Some(h) = hull(&points) {
        let up = h.0.clone();
        return from_hull(h, up, truth);
    }
    // Flat (or nearly): the hull of the points moved off their plane to both sides, which
    // contains each point (the midpoint of its two copies). A parent builds on the points
    // themselves, so that the offsets do not pile up into thin sets quickhull handles badly.
    let slab = plane_normal(&points).and_then(|n| {
        let n = n * MIN_HALF_EXTENT_M;
        hull(
            &points
                .iter()
                .flat_map(|&p| [p + n, p - n])
                .collect::<Vec<_>>(),
        )
    });
    match slab {
        Some(h) => from_hull(h, points, truth),
        None => make_box(points, truth),
    }
}

fn from_hull((verts, faces, poly, outside_m): Hull, points: Vec<Vec3>, truth: &Truth) -> Proxy {
    let tris: Vec<[Vec3; 3]> = faces.iter().map(|f| f.map(|i| verts[i as usize])).collect();
    Proxy {
        pose: Pose::IDENTITY,
        shape: SharedShape::new(poly),
        gap: truth.gap_bound(&tris),
        points,
        hull: true,
        faces: faces.len(),
        mesh: Some((verts, faces)),
        outside_m,
    }
}
