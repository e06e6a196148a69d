//! Closedness: physics needs a closed, consistently wound surface, so that a body is either
//! inside or outside it and the coarse bounds (which contain the surface) are never entered.

use super::Mesh;
use crate::error::{invalid, Result};
use glam::Vec3;
use std::collections::HashMap;

/// Directed edges (a, b) of the faces whose reverse (b, a) no face has: the boundary, each in the
/// direction its face runs it. A closed, consistently wound mesh has none.
fn open_edges(mesh: &Mesh) -> Result<Vec<(u32, u32)>> {
    let mut count: HashMap<(u32, u32), u32> = HashMap::new();
    for f in mesh.faces() {
        for k in 0..3 {
            *count.entry((f[k], f[(k + 1) % 3])).or_insert(0) += 1;
        }
    }
    if let Some((&(a, b), _)) = count.iter().find(|(_, &n)| n > 1) {
        return Err(invalid(format!(
            "the mesh is not a consistently wound surface: edge ({a}, {b}) is run in the same \
             direction by two faces (flipped or duplicated faces)"
        )));
    }
    let mut open: Vec<(u32, u32)> = count
        .keys()
        .filter(|&&(a, b)| !count.contains_key(&(b, a)))
        .copied()
        .collect();
    open.sort_unstable();
    Ok(open)
}

impl Mesh {
    /// Fails unless every edge is shared by exactly two faces that run it in opposite directions.
    pub fn check_closed(&self) -> Result<()> {
        let open = open_edges(self)?;
        if let Some(&(a, b)) = open.first() {
            return Err(invalid(format!(
                "the mesh is not closed: {} boundary edges (the first is ({a}, {b})); physics needs a \
                 closed surface (Mesh.capped() fills simple holes)",
                open.len()
            )));
        }
        Ok(())
    }

    /// The mesh with every hole filled by a fan of triangles around the centroid of its boundary
    /// loop, wound like the faces around it. The Stanford bunny has such holes in its base.
    /// Fails where the boundary is not a set of simple loops (a vertex with two open edges out).
    pub fn capped(&self) -> Result<Mesh> {
        let open = open_edges(self)?;
        let mut next: HashMap<u32, u32> = HashMap::new();
        for &(a, b) in &open {
            if next.insert(a, b).is_some() {
                return Err(invalid(format!(
                    "cannot cap the mesh: vertex {a} starts two boundary edges (not a simple hole)"
                )));
            }
        }
        let mut vertices: Vec<[f32; 3]> = self.vertices().iter().map(|v| v.to_array()).collect();
        let mut faces = self.faces().to_vec();
        let mut done: HashMap<u32, ()> = HashMap::new();
        for &(start, _) in &open {
            if done.contains_key(&start) {
                continue;
            }
            let mut ring = vec![start];
            let mut v = start;
            loop {
                done.insert(v, ());
                v = *next.get(&v).ok_or_else(|| {
                    invalid(format!(
                        "cannot cap the mesh: the boundary at vertex {v} is not a loop"
                    ))
                })?;
                if v == start {
                    break;
                }
                ring.push(v);
            }
            let c = ring
                .iter()
                .map(|&k| self.vertices()[k as usize])
                .sum::<Vec3>()
                / ring.len() as f32;
            let ci = vertices.len() as u32;
            vertices.push(c.to_array());
            // The cap runs each boundary edge (a, b) backwards, as a neighbour across it would.
            for (i, &a) in ring.iter().enumerate() {
                let b = ring[(i + 1) % ring.len()];
                faces.push([b, a, ci]);
            }
        }
        Mesh::new(vertices, faces)
    }

    /// Six times the signed volume enclosed (positive when the faces wind counter-clockwise seen
    /// from outside); meaningful for a closed mesh.
    pub fn signed_volume6(&self) -> f64 {
        let v = self.vertices();
        self.faces()
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|i| v[i as usize].as_dvec3());
                a.dot(b.cross(c))
            })
            .sum()
    }

    /// The closed mesh wound outward (its faces reversed if they wind inward): physics tells
    /// inside from outside by the faces' normals.
    pub fn wound_outward(&self) -> Result<Mesh> {
        let vertices: Vec<[f32; 3]> = self.vertices().iter().map(|p| p.to_array()).collect();
        let mut faces = self.faces().to_vec();
        if self.signed_volume6() < 0.0 {
            faces.iter_mut().for_each(|f| f.swap(1, 2));
        }
        Mesh::new(vertices, faces)
    }
}

#[cfg(test)]
mod tests {
    use crate::mesh::{icosphere, Mesh};

    #[test]
    fn an_icosphere_is_closed_and_a_holed_one_is_not_until_capped() {
        let s = icosphere(2);
        s.check_closed().unwrap();
        let v: Vec<[f32; 3]> = s.vertices().iter().map(|p| p.to_array()).collect();
        let mut f = s.faces().to_vec();
        f.remove(7);
        f.remove(3); // two holes (non-adjacent faces)
        let holed = Mesh::new(v, f).unwrap();
        let e = holed.check_closed().unwrap_err().to_string();
        assert!(
            e.contains("not closed") && e.contains("6 boundary edges"),
            "{e}"
        );
        let capped = holed.capped().unwrap();
        capped.check_closed().unwrap();
        assert_eq!(capped.triangle_count(), holed.triangle_count() + 6);
    }

    #[test]
    fn an_inward_wound_mesh_is_turned_outward() {
        let s = icosphere(2);
        assert!(s.signed_volume6() > 0.0, "the icosphere winds outward");
        let v: Vec<[f32; 3]> = s.vertices().iter().map(|p| p.to_array()).collect();
        let inward: Vec<[u32; 3]> = s.faces().iter().map(|f| [f[0], f[2], f[1]]).collect();
        let m = Mesh::new(v, inward).unwrap();
        assert!(m.signed_volume6() < 0.0);
        let out = m.wound_outward().unwrap();
        assert_eq!(out.faces(), s.faces(), "reversed back");
        assert_eq!(s.wound_outward().unwrap().faces(), s.faces(), "kept");
    }

    #[test]
    fn flipped_faces_are_reported() {
        let s = icosphere(1);
        let v: Vec<[f32; 3]> = s.vertices().iter().map(|p| p.to_array()).collect();
        let mut f = s.faces().to_vec();
        f[0].swap(0, 1);
        let e = Mesh::new(v, f).unwrap().check_closed().unwrap_err();
        assert!(e.to_string().contains("consistently wound"), "{e}");
    }
}
