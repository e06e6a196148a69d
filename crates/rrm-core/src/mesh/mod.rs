//! Triangle meshes: validated geometry. Degenerate triangles are dropped and counted here, so the
//! BVH and the traversal never see a zero-area triangle.

pub mod obj;
pub mod procedural;
mod topology;

use crate::error::{invalid, Result};
use glam::Vec3;

/// A validated triangle mesh: finite vertices, in-range indices, no degenerate triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    vertices: Vec<Vec3>,
    faces: Vec<[u32; 3]>,
    /// Faces dropped as degenerate; prim ids number the kept faces.
    dropped: usize,
}

/// Largest mesh accepted: the GPU packs triangle offsets into 28 bits.
pub const MAX_TRIANGLES: usize = 1 << 28;

impl Mesh {
    /// Validates `vertices` and `faces`; faces with a repeated index or zero area are dropped and
    /// counted in `dropped()`. Fails on non-finite coordinates, out-of-range indices, or nothing left.
    pub fn new(vertices: Vec<[f32; 3]>, faces: Vec<[u32; 3]>) -> Result<Mesh> {
        if vertices.is_empty() {
            return Err(invalid("the mesh has no vertices"));
        }
        if faces.is_empty() {
            return Err(invalid("the mesh has no faces"));
        }
        if faces.len() > MAX_TRIANGLES {
            return Err(invalid(format!(
                "the mesh has {} faces; at most {MAX_TRIANGLES} are supported",
                faces.len()
            )));
        }
        if let Some(i) = vertices
            .iter()
            .position(|v| !v.iter().all(|c| c.is_finite()))
        {
            return Err(invalid(format!(
                "vertex {i} is not finite: {:?}; every coordinate must be a finite number",
                vertices[i]
            )));
        }
        let n = vertices.len() as u64;
        if let Some(i) = faces
            .iter()
            .position(|f| f.iter().any(|&k| u64::from(k) >= n))
        {
            return Err(invalid(format!(
                "face {i} {:?} indexes past the last vertex ({} vertices)",
                faces[i],
                vertices.len()
            )));
        }
        let vertices: Vec<Vec3> = vertices.into_iter().map(Vec3::from).collect();
        let total = faces.len();
        let faces: Vec<[u32; 3]> = faces
            .into_iter()
            .filter(|f| !degenerate(&vertices, f))
            .collect();
        if faces.is_empty() {
            return Err(invalid(format!(
                "all {total} faces are degenerate (repeated vertices or zero area)"
            )));
        }
        Ok(Mesh {
            dropped: total - faces.len(),
            vertices,
            faces,
        })
    }

    /// The same mesh with the count of faces its source dropped (a mesh read back from a
    /// scene file was validated when first built).
    pub(crate) fn with_dropped(mut self, dropped: usize) -> Mesh {
        self.dropped += dropped;
        self
    }

    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices
    }
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }
    pub fn triangle_count(&self) -> usize {
        self.faces.len()
    }
    /// Faces dropped as degenerate when the mesh was made.
    pub fn dropped(&self) -> usize {
        self.dropped
    }
    pub fn triangle(&self, i: usize) -> [Vec3; 3] {
        self.faces[i].map(|k| self.vertices[k as usize])
    }

    /// Axis-aligned bounds of the vertices the faces use.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for f in &self.faces {
            for &k in f {
                lo = lo.min(self.vertices[k as usize]);
                hi = hi.max(self.vertices[k as usize]);
            }
        }
        (lo, hi)
    }

    /// Concatenates meshes into one (faces renumbered), and returns each part's first face.
    pub fn concat(parts: &[&Mesh]) -> (Mesh, Vec<u32>) {
        let mut vertices = Vec::new();
        let mut faces = Vec::new();
        let mut firsts = Vec::new();
        for m in parts {
            let base = vertices.len() as u32;
            firsts.push(faces.len() as u32);
            vertices.extend_from_slice(&m.vertices);
            faces.extend(m.faces.iter().map(|f| f.map(|k| k + base)));
        }
        let dropped = parts.iter().map(|m| m.dropped).sum();
        (
            Mesh {
                vertices,
                faces,
                dropped,
            },
            firsts,
        )
    }

    /// A stable 64-bit hash of the geometry (the BVH cache key).
    pub fn content_hash(&self) -> u64 {
        let mut h = Hasher::new();
        h.u64(self.vertices.len() as u64);
        for v in &self.vertices {
            h.u64(u64::from(v.x.to_bits()) | (u64::from(v.y.to_bits()) << 32));
            h.u64(u64::from(v.z.to_bits()));
        }
        h.u64(self.faces.len() as u64);
        for f in &self.faces {
            h.u64(u64::from(f[0]) | (u64::from(f[1]) << 32));
            h.u64(u64::from(f[2]));
        }
        h.finish()
    }
}

/// A repeated index or a cross product that is exactly zero in f32: such a triangle has no
/// interior, and its watertight edge functions would all be zero.
fn degenerate(v: &[Vec3], f: &[u32; 3]) -> bool {
    if f[0] == f[1] || f[1] == f[2] || f[0] == f[2] {
        return true;
    }
    let [a, b, c] = f.map(|k| v[k as usize]);
    let n = (b - a).cross(c - a);
    n == Vec3::ZERO || !n.is_finite()
}

/// A small, stable, word-at-a-time hash (a multiply-xorshift mix); not cryptographic. It only has
/// to tell different meshes and parameters apart, and be the same in every build of rrm.
pub(crate) struct Hasher(u64);

impl Hasher {
    pub fn new() -> Self {
        Hasher(0x9E37_79B9_7F4A_7C15)
    }
    pub fn u64(&mut self, x: u64) {
        let mut k = x.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
        k ^= k >> 33;
        self.0 = (self.0 ^ k)
            .rotate_left(27)
            .wrapping_mul(0xC4CE_B9FE_1A85_EC53);
    }
    pub fn bytes(&mut self, b: &[u8]) {
        let mut chunks = b.chunks_exact(8);
        for c in &mut chunks {
            self.u64(u64::from_le_bytes(c.try_into().expect("8 bytes")));
        }
        let mut tail = [0u8; 8];
        tail[..chunks.remainder().len()].copy_from_slice(chunks.remainder());
        self.u64(u64::from_le_bytes(tail) ^ (b.len() as u64) << 56);
    }
    pub fn finish(&self) -> u64 {
        let mut x = self.0;
        x ^= x >> 31;
        x = x.wrapping_mul(0x94D0_49BB_1331_11EB);
        x ^ (x >> 29)
    }
}

/// A closed, watertight icosphere subdivided `levels` times (20 * 4^levels triangles): the hard
/// case for watertightness tests and a small built-in mesh.
pub fn icosphere(levels: u32) -> Mesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut v: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, v: &mut Vec<Vec3>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push(((v[a as usize] + v[b as usize]) * 0.5).normalize());
                (v.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(f.len() * 4);
        for [a, b, c] in f {
            let ab = midpoint(a, b, &mut v);
            let bc = midpoint(b, c, &mut v);
            let ca = midpoint(c, a, &mut v);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = next;
    }
    Mesh::new(v.into_iter().map(|p| p.to_array()).collect(), f).expect("an icosphere is valid")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_input_with_a_reason() {
        let tri = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(Mesh::new(vec![], vec![[0, 1, 2]]).is_err());
        assert!(Mesh::new(tri.clone(), vec![]).is_err());
        let e = Mesh::new(tri.clone(), vec![[0, 1, 3]]).unwrap_err();
        assert!(e.to_string().contains("face 0"), "{e}");
        let mut nan = tri.clone();
        nan[1][2] = f32::NAN;
        assert!(Mesh::new(nan, vec![[0, 1, 2]])
            .unwrap_err()
            .to_string()
            .contains("vertex 1"));
        let mut inf = tri.clone();
        inf[0][0] = f32::INFINITY;
        assert!(Mesh::new(inf, vec![[0, 1, 2]]).is_err());
    }

    #[test]
    fn drops_and_counts_degenerate_faces() {
        let v = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [2.0, 0.0, 0.0], // collinear with 0 and 1
        ];
        let m = Mesh::new(v.clone(), vec![[0, 1, 2], [0, 0, 1], [0, 1, 3]]).unwrap();
        assert_eq!((m.triangle_count(), m.dropped()), (1, 2));
        assert!(Mesh::new(v, vec![[0, 1, 3]]).is_err(), "nothing left");
    }

    #[test]
    fn icosphere_is_closed() {
        let m = icosphere(2);
        assert_eq!(m.triangle_count(), 320);
        let mut edges = std::collections::HashMap::new();
        for f in m.faces() {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        assert!(
            edges.values().all(|&n| n == 2),
            "every edge shared by two faces"
        );
    }

    #[test]
    fn hash_tells_meshes_apart() {
        let a = icosphere(1);
        let mut v: Vec<[f32; 3]> = a.vertices().iter().map(|p| p.to_array()).collect();
        v[3][0] = f32::from_bits(v[3][0].to_bits() + 1);
        let b = Mesh::new(v, a.faces().to_vec()).unwrap();
        assert_eq!(a.content_hash(), icosphere(1).content_hash());
        assert_ne!(a.content_hash(), b.content_hash());
    }
}
