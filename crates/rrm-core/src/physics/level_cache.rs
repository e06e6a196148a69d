//! The on-disk cache of a mesh's simplified levels (`simplified`), beside the proxy cache (the
//! BVH cache's directory and rules): a file keyed by a hash of the mesh, carrying a hash of its
//! own payload. A corrupt, truncated or stale file is detected and rebuilt, never trusted.
//! Bounding the 69k bunny's levels takes seconds; loading them, a fraction of that.

use super::proxy_cache::{put_f32s, Reader};
use super::simplified::{Level, Levels};
use crate::bvh::cache::default_dir;
use crate::mesh::{Hasher, Mesh};
use std::path::PathBuf;

const MAGIC: &[u8; 8] = b"RRMLEVEL";
/// Bumped whenever the layout or what the builder emits (the decimation, the bounds) changes.
const FORMAT: u32 = 1;

fn key(mesh: &Mesh) -> u64 {
    let mut h = Hasher::new();
    h.u64(u64::from(FORMAT));
    h.u64(mesh.content_hash());
    h.finish()
}

/// The cache file for the levels of `mesh`, if there is a cache directory.
pub fn path(mesh: &Mesh) -> Option<PathBuf> {
    default_dir().map(|d| d.join(format!("levels-{:016x}.bin", key(mesh))))
}

fn put_u32(out: &mut Vec<u8>, x: u32) {
    out.extend_from_slice(&x.to_le_bytes());
}

pub fn encode(mesh: &Mesh, l: &Levels) -> Vec<u8> {
    let mut body = Vec::new();
    put_u32(&mut body, l.refused as u32);
    body.extend_from_slice(&l.build_ms.to_le_bytes());
    for lv in &l.levels {
        put_f32s(&mut body, &[lv.reach_m]);
        put_u32(&mut body, lv.vertices.len() as u32);
        put_u32(&mut body, lv.faces.len() as u32);
        for v in &lv.vertices {
            put_f32s(&mut body, &v.to_array());
        }
        for f in &lv.faces {
            f.iter().for_each(|&i| put_u32(&mut body, i));
        }
        put_f32s(&mut body, lv.tri_gap());
    }
    let mut h = Hasher::new();
    h.bytes(&body);
    let mut out = Vec::with_capacity(32 + body.len());
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT.to_le_bytes());
    put_u32(&mut out, l.levels.len() as u32);
    out.extend_from_slice(&key(mesh).to_le_bytes());
    out.extend_from_slice(&h.finish().to_le_bytes());
    out.extend_from_slice(&body);
    out
}

/// Parses a cache file for `mesh`'s levels; Err says why it cannot be used.
pub fn decode(b: &[u8], mesh: &Mesh) -> Result<Levels, String> {
    let mut r = Reader(b);
    r.header(MAGIC, FORMAT, "level")?;
    let n = r.u32()? as usize;
    if r.u64()? != key(mesh) {
        return Err("stale: made for another mesh".into());
    }
    r.payload_hash()?;
    let refused = r.u32()? as usize;
    let build_ms = f64::from_bits(r.u64()?);
    let mut levels = Vec::with_capacity(n);
    for _ in 0..n {
        let reach_m = r.f32()?;
        let (vertices, faces) = r.mesh()?;
        let tri_gap = (0..faces.len())
            .map(|_| r.f32())
            .collect::<Result<Vec<_>, _>>()?;
        levels.push(
            Level::new(vertices, faces, reach_m, tri_gap)
                .ok_or("corrupt: Rapier refuses a level's mesh")?,
        );
    }
    if !r.0.is_empty() {
        return Err("padded: bytes after the last level".into());
    }
    Ok(Levels {
        levels,
        refused,
        build_ms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::icosphere;
    use crate::physics::hausdorff::truth_of;

    #[test]
    fn a_file_round_trips_and_a_damaged_or_stale_one_is_refused() {
        let m = icosphere(4);
        let built = crate::physics::simplified::build(&m, &truth_of(&m));
        let bytes = encode(&m, &built);
        let back = decode(&bytes, &m).unwrap();
        assert_eq!(back.levels.len(), built.levels.len());
        for (a, b) in back.levels.iter().zip(&built.levels) {
            assert_eq!(a.stats(), b.stats());
            assert_eq!(
                (a.tri_gap(), &a.faces, &a.vertices),
                (b.tri_gap(), &b.faces, &b.vertices)
            );
        }
        let mut bad = bytes.clone();
        let last = bad.len() - 5;
        bad[last] ^= 0x40;
        let why = |b: &[u8], m: &Mesh| decode(b, m).err().expect("refused");
        assert!(why(&bad, &m).starts_with("corrupt"));
        assert!(
            why(&bytes[..bytes.len() - 3], &m).starts_with("corrupt"),
            "truncated"
        );
        assert!(why(&bytes, &icosphere(3)).starts_with("stale"));
    }
}
