//! A scene as bytes: what `pickle` carries to another process (`rrm.view(scene)` opens the
//! viewer in a child) and what `rrm view --scene FILE.rrmscene` reads. Little-endian, versioned;
//! decoding checks every length and validates the scene, so a corrupt file is an error, never a
//! panic or a half-built scene.

use super::{Camera, Light, Material, MeshObject, Plane, Scene, Sphere};
use crate::bvh::{Bounds, BuildParams, Traversal};
use crate::error::{invalid, Result};
use crate::mesh::Mesh;
use glam::Vec3;
use std::sync::Arc;

const MAGIC: &[u8; 8] = b"RRMSCENE";
/// Bumped whenever the layout changes; older files then fail with a clear message.
const VERSION: u32 = 1;
/// The file name extension the viewer recognises.
pub const EXTENSION: &str = "rrmscene";

struct Writer(Vec<u8>);

impl Writer {
    fn u32(&mut self, x: u32) {
        self.0.extend(x.to_le_bytes());
    }
    fn u64(&mut self, x: u64) {
        self.0.extend(x.to_le_bytes());
    }
    fn len(&mut self, n: usize) {
        self.u64(n as u64);
    }
    fn f32(&mut self, x: f32) {
        self.0.extend(x.to_le_bytes());
    }
    fn vec3(&mut self, v: Vec3) {
        v.to_array().into_iter().for_each(|c| self.f32(c));
    }
    fn str(&mut self, s: &str) {
        self.len(s.len());
        self.0.extend(s.as_bytes());
    }
    fn bool(&mut self, b: bool) {
        self.0.push(u8::from(b));
    }
}

struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8]> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.data.len());
        let Some(end) = end else {
            return Err(invalid(format!(
                "not a complete rrm scene: it ends after {} bytes",
                self.data.len()
            )));
        };
        let b = &self.data[self.at..end];
        self.at = end;
        Ok(b)
    }
    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    /// A count of items of `item` bytes each, checked against what is left so that a corrupt
    /// count cannot ask for a huge allocation.
    fn len(&mut self, item: usize) -> Result<usize> {
        let n = self.u64()?;
        let left = (self.data.len() - self.at) as u64;
        if n.saturating_mul(item.max(1) as u64) > left {
            return Err(invalid(format!(
                "not a complete rrm scene: a count of {n} at byte {} runs past its end",
                self.at - 8
            )));
        }
        Ok(n as usize)
    }
    fn f32(&mut self) -> Result<f32> {
        Ok(f32::from_le_bytes(self.take(4)?.try_into().unwrap()))
    }
    fn vec3(&mut self) -> Result<Vec3> {
        Ok(Vec3::new(self.f32()?, self.f32()?, self.f32()?))
    }
    fn str(&mut self) -> Result<String> {
        let n = self.len(1)?;
        String::from_utf8(self.take(n)?.to_vec())
            .map_err(|_| invalid("rrm scene: a name is not UTF-8"))
    }
    fn bool(&mut self) -> Result<bool> {
        match self.take(1)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(invalid(format!("rrm scene: {b} is not a boolean"))),
        }
    }
    fn index(&mut self) -> Result<usize> {
        Ok(self.u32()? as usize)
    }
}

impl Scene {
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer(MAGIC.to_vec());
        w.u32(VERSION);
        let c = &self.camera;
        [c.eye, c.target, c.up].into_iter().for_each(|v| w.vec3(v));
        w.f32(c.fov_deg);
        w.len(self.materials.len());
        for m in &self.materials {
            w.vec3(m.albedo);
            w.bool(m.checker.is_some());
            let (c2, size) = m.checker.unwrap_or((Vec3::ZERO, 0.0));
            w.vec3(c2);
            w.f32(size);
            for x in [
                m.ambient,
                m.diffuse,
                m.specular,
                m.shininess,
                m.reflectivity,
                m.transparency,
                m.ior,
            ] {
                w.f32(x);
            }
        }
        w.len(self.spheres.len());
        for s in &self.spheres {
            w.str(&s.name);
            w.vec3(s.center);
            w.f32(s.radius);
            w.u32(s.material as u32);
        }
        w.len(self.planes.len());
        for p in &self.planes {
            w.str(&p.name);
            [p.origin, p.u, p.v].into_iter().for_each(|v| w.vec3(v));
            w.f32(p.half_extent.0);
            w.f32(p.half_extent.1);
            w.u32(p.material as u32);
        }
        w.len(self.meshes.len());
        for m in &self.meshes {
            w.str(&m.name);
            w.u32(m.material as u32);
            w.u64(m.mesh.dropped() as u64);
            w.len(m.mesh.vertices().len());
            m.mesh.vertices().iter().for_each(|&v| w.vec3(v));
            w.len(m.mesh.faces().len());
            m.mesh.faces().iter().flatten().for_each(|&k| w.u32(k));
        }
        w.vec3(self.light.position);
        w.vec3(self.light.color);
        w.vec3(self.sky_top);
        w.vec3(self.sky_horizon);
        w.u32(self.max_depth);
        w.bool(self.shadows);
        w.u32(self.bvh.leaf_size);
        w.str(self.bvh.bounds.name());
        w.u32(self.bvh.bins);
        w.str(self.traversal.map_or("auto", Traversal::name));
        w.0
    }

    /// The scene `to_bytes` wrote; fails on anything else with a message that says what.
    pub fn from_bytes(data: &[u8]) -> Result<Scene> {
        let mut r = Reader { data, at: 0 };
        if data.len() < MAGIC.len() || r.take(MAGIC.len())? != MAGIC {
            return Err(invalid(
                "not an rrm scene (it does not start with RRMSCENE)",
            ));
        }
        let version = r.u32()?;
        if version != VERSION {
            return Err(invalid(format!(
                "rrm scene format {version}; this rrm reads format {VERSION}"
            )));
        }
        let camera = Camera {
            eye: r.vec3()?,
            target: r.vec3()?,
            up: r.vec3()?,
            fov_deg: r.f32()?,
        };
        let materials = (0..r.len(4)?)
            .map(|_| {
                let albedo = r.vec3()?;
                let checked = r.bool()?;
                let checker = (r.vec3()?, r.f32()?);
                Ok(Material {
                    albedo,
                    checker: checked.then_some(checker),
                    ambient: r.f32()?,
                    diffuse: r.f32()?,
                    specular: r.f32()?,
                    shininess: r.f32()?,
                    reflectivity: r.f32()?,
                    transparency: r.f32()?,
                    ior: r.f32()?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let spheres = (0..r.len(4)?)
            .map(|_| {
                Ok(Sphere {
                    name: r.str()?,
                    center: r.vec3()?,
                    radius: r.f32()?,
                    material: r.index()?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let planes = (0..r.len(4)?)
            .map(|_| {
                Ok(Plane {
                    name: r.str()?,
                    origin: r.vec3()?,
                    u: r.vec3()?,
                    v: r.vec3()?,
                    half_extent: (r.f32()?, r.f32()?),
                    material: r.index()?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let meshes = (0..r.len(4)?)
            .map(|_| {
                let name = r.str()?;
                let material = r.index()?;
                // A count of faces, not of items that follow: no length check.
                let dropped = usize::try_from(r.u64()?)
                    .map_err(|_| invalid("rrm scene: a dropped-face count past usize"))?;
                let vertices = (0..r.len(12)?)
                    .map(|_| Ok(r.vec3()?.to_array()))
                    .collect::<Result<Vec<_>>>()?;
                let faces = (0..r.len(12)?)
                    .map(|_| Ok([r.u32()?, r.u32()?, r.u32()?]))
                    .collect::<Result<Vec<_>>>()?;
                let mesh = Mesh::new(vertices, faces)?;
                // Faces dropped on reading plus the file's count: past usize is corrupt.
                if mesh.dropped().checked_add(dropped).is_none() {
                    return Err(invalid("rrm scene: a dropped-face count past usize"));
                }
                let mesh = mesh.with_dropped(dropped);
                Ok(MeshObject {
                    name,
                    mesh: Arc::new(mesh),
                    material,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let scene = Scene {
            camera,
            spheres,
            planes,
            meshes,
            materials,
            light: Light {
                position: r.vec3()?,
                color: r.vec3()?,
            },
            sky_top: r.vec3()?,
            sky_horizon: r.vec3()?,
            max_depth: r.u32()?,
            shadows: r.bool()?,
            bvh: BuildParams {
                leaf_size: r.u32()?,
                bounds: Bounds::parse(&r.str()?)?,
                bins: r.u32()?,
            },
            traversal: Traversal::parse_choice(&r.str()?)?,
        };
        if r.at != data.len() {
            return Err(invalid(format!(
                "rrm scene: {} bytes past its end",
                data.len() - r.at
            )));
        }
        scene.validate()?;
        Ok(scene)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::icosphere;
    use crate::scene::{mesh_mirror, whitted};

    #[test]
    fn scenes_round_trip_exactly() {
        let mut mirror = mesh_mirror(&icosphere(2), 2);
        mirror.traversal = Some(Traversal::Stackless);
        mirror.bvh.leaf_size = 2;
        // A mesh that dropped more degenerate faces than the file has bytes after the count.
        let degenerate = Mesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            std::iter::once([0, 1, 2])
                .chain(std::iter::repeat_n([0, 0, 1], 5000))
                .collect(),
        )
        .unwrap();
        assert_eq!(degenerate.dropped(), 5000);
        let mut dropped = mesh_mirror(&icosphere(1), 1);
        dropped.meshes[0].mesh = Arc::new(degenerate);
        for s in [whitted(3), mirror, dropped] {
            let back = Scene::from_bytes(&s.to_bytes()).unwrap();
            assert_eq!(back, s);
        }
    }

    /// Replaces the one occurrence of `from` in `bytes` by `to`.
    fn patch(bytes: &mut [u8], from: &[u8], to: &[u8]) {
        let at: Vec<usize> = (0..=bytes.len() - from.len())
            .filter(|&i| bytes[i..].starts_with(from))
            .collect();
        assert_eq!(at.len(), 1, "{from:?} occurs {} times", at.len());
        bytes[at[0]..at[0] + to.len()].copy_from_slice(to);
    }

    /// Found reading the parser for tests/suite/cpu/fuzz_parsers.rs (its mutations seldom make both at
    /// once): a dropped-face count near u64::MAX plus the faces the reader drops itself
    /// overflowed the sum (a panic in debug builds, a wrapped count in release ones).
    #[test]
    fn a_dropped_count_that_overflows_is_an_error() {
        let v = vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mesh = Mesh::new(v, vec![[0, 1, 2], [0, 1, 3]]).unwrap();
        let mut s = mesh_mirror(&icosphere(0), 1);
        s.meshes[0].mesh = Arc::new(mesh.with_dropped(0x0123_4567_89AB_CDEF));
        let mut bytes = s.to_bytes();
        let marker = 0x0123_4567_89AB_CDEFu64.to_le_bytes();
        patch(&mut bytes, &marker, &u64::MAX.to_le_bytes());
        // The face [0, 1, 3] becomes [0, 1, 1]: degenerate, dropped on reading.
        let face = |k: u32| [0u32, 1, k].map(u32::to_le_bytes).concat();
        patch(&mut bytes, &face(3), &face(1));
        let e = Scene::from_bytes(&bytes).unwrap_err();
        assert!(e.to_string().contains("dropped-face count"), "{e}");
    }

    #[test]
    fn every_truncation_and_corruption_is_an_error() {
        let bytes = mesh_mirror(&icosphere(1), 1).to_bytes();
        for n in 0..bytes.len() {
            assert!(Scene::from_bytes(&bytes[..n]).is_err(), "cut at {n}");
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(Scene::from_bytes(&longer)
            .unwrap_err()
            .to_string()
            .contains("past its end"));
        let mut version = bytes.clone();
        version[8] = 9;
        assert!(Scene::from_bytes(&version)
            .unwrap_err()
            .to_string()
            .contains("format 9"));
        // A huge count must fail on the length check, not try to allocate.
        let mut count = bytes.clone();
        let materials_at = 8 + 4 + 40;
        count[materials_at..materials_at + 8].copy_from_slice(&u64::MAX.to_le_bytes());
        assert!(Scene::from_bytes(&count)
            .unwrap_err()
            .to_string()
            .contains("runs past"));
    }
}
