//! The on-disk BVH cache. A file is keyed by a hash of the mesh and the build parameters and
//! carries a hash of its own payload: a corrupt, truncated or stale file is detected, rebuilt
//! and overwritten, never trusted.

use super::{Bounds, BuildParams, BuildStats, Bvh, NodeGpu, TriGpu};
use crate::error::Result;
use crate::mesh::{Hasher, Mesh};
use std::path::{Path, PathBuf};
use std::time::Instant;

const MAGIC: &[u8; 8] = b"RRMBVH\0\0";
/// Bumped whenever the layout or the builder changes what it emits.
const FORMAT: u32 = 1;
const HEADER: usize = 8 + 4 * 4 + 8 * 4 + 8 + 4 * 2 + 8;

/// What the cache did for one request.
#[derive(Debug, Clone, PartialEq)]
pub enum CacheOutcome {
    /// No cache directory: built in memory.
    Disabled,
    /// Loaded from the file.
    Hit(PathBuf),
    /// No file yet: built and written.
    Built(PathBuf),
    /// A file was there but unusable (the reason says why): built and overwritten.
    Rebuilt(PathBuf, String),
}

impl CacheOutcome {
    pub fn describe(&self) -> String {
        match self {
            CacheOutcome::Disabled => "disabled".into(),
            CacheOutcome::Hit(_) => "hit".into(),
            CacheOutcome::Built(_) => "built".into(),
            CacheOutcome::Rebuilt(_, why) => format!("rebuilt ({why})"),
        }
    }
}

/// `RRM_CACHE_DIR` (empty or "off": no cache), else `$XDG_CACHE_HOME/rrm`, else `~/.cache/rrm`.
pub fn default_dir() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("RRM_CACHE_DIR") {
        if d.is_empty() || d == "off" {
            return None;
        }
        return Some(PathBuf::from(d));
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return Some(PathBuf::from(d).join("rrm"));
    }
    std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache").join("rrm"))
}

fn key(mesh_hash: u64, p: &BuildParams) -> u64 {
    let mut h = Hasher::new();
    h.u64(u64::from(FORMAT));
    h.u64(mesh_hash);
    h.u64(u64::from(p.leaf_size));
    h.u64(p.bounds as u64);
    h.u64(u64::from(p.bins));
    h.finish()
}

/// The file a mesh's BVH is cached in.
pub fn path_for(dir: &Path, mesh: &Mesh, p: &BuildParams) -> PathBuf {
    dir.join(format!(
        "bvh-{:016x}-{}-leaf{}.bin",
        key(mesh.content_hash(), p),
        p.bounds.name(),
        p.leaf_size
    ))
}

fn payload_hash(nodes: &[u8], tris: &[u8]) -> u64 {
    let mut h = Hasher::new();
    h.bytes(nodes);
    h.bytes(tris);
    h.finish()
}

fn encode(bvh: &Bvh, key: u64) -> Vec<u8> {
    let nodes: &[u8] = bytemuck::cast_slice(&bvh.nodes);
    let tris: &[u8] = bytemuck::cast_slice(&bvh.tris);
    let s = &bvh.stats;
    let mut out = Vec::with_capacity(HEADER + nodes.len() + tris.len());
    out.extend_from_slice(MAGIC);
    for x in [
        FORMAT,
        bvh.params.leaf_size,
        bvh.params.bounds as u32,
        bvh.params.bins,
    ] {
        out.extend_from_slice(&x.to_le_bytes());
    }
    for x in [
        key,
        bvh.nodes.len() as u64,
        bvh.tris.len() as u64,
        payload_hash(nodes, tris),
    ] {
        out.extend_from_slice(&x.to_le_bytes());
    }
    out.extend_from_slice(&s.sah_cost.to_le_bytes());
    out.extend_from_slice(&s.leaves.to_le_bytes());
    out.extend_from_slice(&s.max_depth.to_le_bytes());
    out.extend_from_slice(&s.build_ms.to_le_bytes());
    debug_assert_eq!(out.len(), HEADER);
    out.extend_from_slice(nodes);
    out.extend_from_slice(tris);
    out
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes"))
}
fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

/// Parses a cache file; Err says why it cannot be used.
fn decode(
    b: &[u8],
    want_key: u64,
    p: &BuildParams,
    triangles: usize,
) -> std::result::Result<Bvh, String> {
    if b.len() < HEADER || &b[..8] != MAGIC {
        return Err("not an rrm BVH file".into());
    }
    if u32_at(b, 8) != FORMAT {
        return Err(format!(
            "format {} (this rrm writes {FORMAT})",
            u32_at(b, 8)
        ));
    }
    let bounds = match u32_at(b, 16) {
        0 => Bounds::Aabb,
        1 => Bounds::Sphere,
        x => return Err(format!("unknown bounds {x}")),
    };
    let params = BuildParams {
        leaf_size: u32_at(b, 12),
        bounds,
        bins: u32_at(b, 20),
    };
    if u64_at(b, 24) != want_key || params != *p {
        return Err("stale: made for another mesh or other parameters".into());
    }
    let (n_nodes, n_tris) = (u64_at(b, 32), u64_at(b, 40));
    if n_tris != triangles as u64 || n_nodes == 0 || n_nodes > 2 * n_tris {
        return Err("stale: wrong triangle or node count".into());
    }
    let nb = n_nodes as usize * std::mem::size_of::<NodeGpu>();
    let tb = n_tris as usize * std::mem::size_of::<TriGpu>();
    if b.len() != HEADER + nb + tb {
        return Err(format!(
            "truncated or padded: {} bytes, expected {}",
            b.len(),
            HEADER + nb + tb
        ));
    }
    let (nodes, tris) = (&b[HEADER..HEADER + nb], &b[HEADER + nb..]);
    if payload_hash(nodes, tris) != u64_at(b, 48) {
        return Err("corrupt: the payload hash does not match".into());
    }
    let stats = BuildStats {
        build_ms: f64::from_le_bytes(b[72..80].try_into().expect("8 bytes")),
        sah_cost: f64::from_le_bytes(b[56..64].try_into().expect("8 bytes")),
        nodes: n_nodes as u32,
        leaves: u32_at(b, 64),
        max_depth: u32_at(b, 68),
        triangles: n_tris as u32,
    };
    Ok(Bvh {
        nodes: bytemuck::pod_collect_to_vec(nodes),
        tris: bytemuck::pod_collect_to_vec(tris),
        params,
        stats,
    })
}

/// Writes through a temporary file and a rename, so a crash never leaves a half-written file
/// under the final name. The temporary name is unique per process and call, so concurrent
/// writers of the same mesh (threads or processes) never share one.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    static SERIAL: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d)?;
    }
    let n = SERIAL.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = path.with_extension(format!("tmp{}-{n}", std::process::id()));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}

/// The mesh's BVH from `dir` if a valid file is there, else built (and written when `dir` is
/// given). A failure to write the cache is reported on stderr and is not an error.
pub fn load_or_build(
    mesh: &Mesh,
    params: BuildParams,
    dir: Option<&Path>,
) -> Result<(Bvh, CacheOutcome, f64)> {
    params.validate()?;
    let t0 = Instant::now();
    let Some(dir) = dir else {
        return Ok((Bvh::build(mesh, params)?, CacheOutcome::Disabled, 0.0));
    };
    let k = key(mesh.content_hash(), &params);
    let path = path_for(dir, mesh, &params);
    let mut reason = None;
    match std::fs::read(&path) {
        Ok(bytes) => match decode(&bytes, k, &params, mesh.triangle_count()) {
            Ok(bvh) => {
                let ms = t0.elapsed().as_secs_f64() * 1e3;
                return Ok((bvh, CacheOutcome::Hit(path), ms));
            }
            Err(why) => reason = Some(why),
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => reason = Some(format!("unreadable: {e}")),
    }
    let bvh = Bvh::build(mesh, params)?;
    if let Err(e) = write_atomic(&path, &encode(&bvh, k)) {
        eprintln!("rrm: could not write the BVH cache {}: {e}", path.display());
    }
    let outcome = match reason {
        Some(why) => CacheOutcome::Rebuilt(path, why),
        None => CacheOutcome::Built(path),
    };
    Ok((bvh, outcome, t0.elapsed().as_secs_f64() * 1e3))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::icosphere;

    fn tmpdir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("rrm-cache-test-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn hit_after_build_and_rebuild_after_damage() {
        let dir = tmpdir("damage");
        let m = icosphere(3);
        let p = BuildParams::default();
        let (a, o, _) = load_or_build(&m, p, Some(&dir)).unwrap();
        let CacheOutcome::Built(path) = o else {
            panic!("first call builds: {o:?}")
        };
        let (b, o, _) = load_or_build(&m, p, Some(&dir)).unwrap();
        assert!(matches!(o, CacheOutcome::Hit(_)), "{o:?}");
        assert_eq!((a.nodes.clone(), a.tris.clone()), (b.nodes, b.tris));

        let good = std::fs::read(&path).unwrap();
        let mut flipped = good.clone();
        let at = good.len() - 100;
        flipped[at] ^= 0x10;
        let damages: [(&str, Vec<u8>); 4] = [
            ("corrupt", flipped),
            ("truncated", good[..good.len() - 7].to_vec()),
            ("not an rrm", b"hello".to_vec()),
            ("format", {
                let mut v = good.clone();
                v[8] = 99;
                v
            }),
        ];
        for (want, bytes) in damages {
            std::fs::write(&path, bytes).unwrap();
            let (c, o, _) = load_or_build(&m, p, Some(&dir)).unwrap();
            match &o {
                CacheOutcome::Rebuilt(_, why) => assert!(why.contains(want), "{why}"),
                _ => panic!("{want}: {o:?}"),
            }
            assert_eq!(c.nodes, a.nodes);
            // The rebuilt file is good again.
            assert!(matches!(
                load_or_build(&m, p, Some(&dir)).unwrap().1,
                CacheOutcome::Hit(_)
            ));
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn stale_file_for_other_parameters_is_not_used() {
        let dir = tmpdir("stale");
        let m = icosphere(2);
        let p = BuildParams::default();
        let (_, o, _) = load_or_build(&m, p, Some(&dir)).unwrap();
        let CacheOutcome::Built(path) = o else {
            panic!()
        };
        // Put a file made with other parameters under this mesh's name.
        let q = BuildParams { leaf_size: 2, ..p };
        let other = Bvh::build(&m, q).unwrap();
        std::fs::write(&path, encode(&other, key(m.content_hash(), &q))).unwrap();
        let (b, o, _) = load_or_build(&m, p, Some(&dir)).unwrap();
        assert!(
            matches!(&o, CacheOutcome::Rebuilt(_, w) if w.contains("stale")),
            "{o:?}"
        );
        assert_eq!(b.params, p);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
