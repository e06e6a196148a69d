//! The on-disk cache of a mesh's coarse proxies, beside the BVH cache (`bvh::cache`, the same
//! directory and the same rules): a file keyed by a hash of the mesh, the BVH parameters, the
//! proxy kind and depth, carrying a hash of its own payload. A corrupt, truncated or stale file
//! is detected and rebuilt, never trusted. Building the 69k bunny's hulls takes seconds; loading
//! them, a fraction of that.

use super::coarse::ProxyStats;
use super::proxy::{Kind, Proxy};
use crate::bvh::cache::{default_dir, write_atomic};
use crate::bvh::BuildParams;
use crate::mesh::{Hasher, Mesh};
use glam::Vec3;
use rapier3d::parry::math::Pose;
use rapier3d::parry::shape::{ConvexPolyhedron, SharedShape};
use std::path::PathBuf;

const MAGIC: &[u8; 8] = b"RRMPROXY";
/// Bumped whenever the layout or what the builder emits (hulls, gap bounds) changes.
const FORMAT: u32 = 1;
const TAG_NONE: u8 = 0;
const TAG_HULL: u8 = 1;
const TAG_BOX: u8 = 2;

/// What a cache file holds: every node's proxy (None below the deepest cut) and the stats of
/// the build that made them.
pub struct Cached {
    pub proxies: Vec<Option<Proxy>>,
    pub stats: ProxyStats,
    pub proxy_depth: u32,
}

fn key(mesh: &Mesh, params: &BuildParams, kind: Kind, deepest: Option<u32>) -> u64 {
    let mut h = Hasher::new();
    h.u64(u64::from(FORMAT));
    h.u64(mesh.content_hash());
    h.u64(u64::from(params.leaf_size));
    h.u64(params.bounds as u64);
    h.u64(u64::from(params.bins));
    h.u64(kind as u64);
    h.u64(deepest.map_or(u64::MAX, u64::from));
    h.finish()
}

/// The cache file for these proxies, if there is a cache directory.
pub fn path(
    mesh: &Mesh,
    params: &BuildParams,
    kind: Kind,
    deepest: Option<u32>,
) -> Option<PathBuf> {
    let k = key(mesh, params, kind, deepest);
    default_dir().map(|d| d.join(format!("proxies-{k:016x}-{}.bin", kind.name())))
}

pub(super) fn put_f32s(out: &mut Vec<u8>, v: &[f32]) {
    for x in v {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

pub fn encode(
    mesh: &Mesh,
    params: &BuildParams,
    kind: Kind,
    deepest: Option<u32>,
    c: &Cached,
) -> Vec<u8> {
    let mut body = Vec::new();
    let s = &c.stats;
    for x in [s.proxies as u64, s.hulls as u64, s.faces as u64] {
        body.extend_from_slice(&x.to_le_bytes());
    }
    body.extend_from_slice(&s.outside_m.to_le_bytes());
    body.extend_from_slice(&c.proxy_depth.to_le_bytes());
    body.extend_from_slice(&s.build_ms.to_le_bytes());
    for p in &c.proxies {
        let Some(p) = p else {
            body.push(TAG_NONE);
            continue;
        };
        if let Some((verts, faces)) = &p.mesh {
            body.push(TAG_HULL);
            put_f32s(&mut body, &[p.gap, p.outside_m]);
            body.extend_from_slice(&(p.faces as u32).to_le_bytes());
            body.extend_from_slice(&(verts.len() as u32).to_le_bytes());
            body.extend_from_slice(&(faces.len() as u32).to_le_bytes());
            for v in verts {
                put_f32s(&mut body, &v.to_array());
            }
            for f in faces {
                for &i in f {
                    body.extend_from_slice(&i.to_le_bytes());
                }
            }
        } else {
            let h = p
                .shape
                .as_cuboid()
                .expect("a proxy is a hull or a box")
                .half_extents;
            body.push(TAG_BOX);
            put_f32s(&mut body, &[p.gap, p.outside_m]);
            put_f32s(&mut body, &p.pose.translation.to_array());
            put_f32s(&mut body, &h.to_array());
        }
    }
    let mut h = Hasher::new();
    h.bytes(&body);
    let mut out = Vec::with_capacity(40 + body.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    out.extend_from_slice(&(c.proxies.len() as u32).to_le_bytes());
    out.extend_from_slice(&key(mesh, params, kind, deepest).to_le_bytes());
    out.extend_from_slice(&h.finish().to_le_bytes());
    out.extend_from_slice(&body);
    out
}

/// Reads little-endian fields, failing on a short read.
pub(super) struct Reader<'a>(pub(super) &'a [u8]);

impl Reader<'_> {
    /// The file's magic and format, or why they are not this rrm's.
    pub(super) fn header(
        &mut self,
        magic: &[u8; 8],
        format: u32,
        what: &str,
    ) -> Result<(), String> {
        if self.take(8).ok() != Some(magic.as_slice()) {
            return Err(format!("not an rrm {what} file"));
        }
        let f = self.u32()?;
        if f != format {
            return Err(format!("format {f} (this rrm writes {format})"));
        }
        Ok(())
    }

    /// The payload hash, checked against the rest of the file.
    pub(super) fn payload_hash(&mut self) -> Result<(), String> {
        let want = self.u64()?;
        let mut h = Hasher::new();
        h.bytes(self.0);
        if h.finish() != want {
            return Err("corrupt: the payload hash does not match".into());
        }
        Ok(())
    }

    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        if self.0.len() < n {
            return Err("truncated".into());
        }
        let (a, b) = self.0.split_at(n);
        self.0 = b;
        Ok(a)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    pub(super) fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    pub(super) fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    pub(super) fn f32(&mut self) -> Result<f32, String> {
        Ok(f32::from_bits(self.u32()?))
    }
    pub(super) fn vec3(&mut self) -> Result<Vec3, String> {
        Ok(Vec3::new(self.f32()?, self.f32()?, self.f32()?))
    }

    /// A triangle mesh as both files store one: vertex and face counts, the vertices, the
    /// faces; refused where a face names a missing vertex.
    pub(super) fn mesh(&mut self) -> Result<(Vec<Vec3>, Vec<[u32; 3]>), String> {
        let (nv, nf) = (self.u32()? as usize, self.u32()? as usize);
        let verts = (0..nv)
            .map(|_| self.vec3())
            .collect::<Result<Vec<_>, _>>()?;
        let faces = (0..nf)
            .map(|_| Ok([self.u32()?, self.u32()?, self.u32()?]))
            .collect::<Result<Vec<_>, String>>()?;
        if faces.iter().flatten().any(|&i| i as usize >= nv) {
            return Err("corrupt: a face names a missing vertex".into());
        }
        Ok((verts, faces))
    }
}

/// Parses a cache file for a tree of `nodes` nodes; Err says why it cannot be used.
pub fn decode(
    b: &[u8],
    mesh: &Mesh,
    params: &BuildParams,
    kind: Kind,
    deepest: Option<u32>,
    nodes: usize,
) -> Result<Cached, String> {
    let mut r = Reader(b);
    r.header(MAGIC, FORMAT, "proxy")?;
    if r.u32()? as usize != nodes || r.u64()? != key(mesh, params, kind, deepest) {
        return Err("stale: made for another mesh or other parameters".into());
    }
    r.payload_hash()?;
    let mut stats = ProxyStats {
        kind: Some(kind),
        proxies: r.u64()? as usize,
        hulls: r.u64()? as usize,
        faces: r.u64()? as usize,
        outside_m: r.f32()?,
        ..ProxyStats::default()
    };
    let proxy_depth = r.u32()?;
    stats.build_ms = f64::from_bits(r.u64()?);
    let mut proxies = Vec::with_capacity(nodes);
    for _ in 0..nodes {
        let tag = r.u8()?;
        if tag == TAG_NONE {
            proxies.push(None);
            continue;
        }
        let (gap, outside_m) = (r.f32()?, r.f32()?);
        let p = match tag {
            TAG_HULL => {
                let faces = r.u32()? as usize;
                let (verts, tris) = r.mesh()?;
                let poly = ConvexPolyhedron::from_convex_mesh(verts.clone(), &tris)
                    .ok_or("corrupt: a hull is not convex")?;
                Proxy {
                    pose: Pose::IDENTITY,
                    shape: SharedShape::new(poly),
                    gap,
                    points: Vec::new(),
                    hull: true,
                    mesh: Some((verts, tris)),
                    faces,
                    outside_m,
                }
            }
            TAG_BOX => {
                let (c, h) = (r.vec3()?, r.vec3()?);
                Proxy {
                    pose: Pose::from_translation(c),
                    shape: SharedShape::cuboid(h.x, h.y, h.z),
                    gap,
                    points: Vec::new(),
                    hull: false,
                    mesh: None,
                    faces: 12,
                    outside_m,
                }
            }
            t => return Err(format!("corrupt: unknown proxy tag {t}")),
        };
        proxies.push(Some(p));
    }
    if !r.0.is_empty() {
        return Err("padded: bytes after the last proxy".into());
    }
    Ok(Cached {
        proxies,
        stats,
        proxy_depth,
    })
}

/// Writes the file; a failure is reported on stderr and is not an error (as the BVH cache's).
pub fn store(path: &std::path::Path, bytes: &[u8]) {
    if let Err(e) = write_atomic(path, bytes) {
        eprintln!(
            "rrm: could not write the proxy cache {}: {e}",
            path.display()
        );
    }
}
