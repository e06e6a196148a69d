//! A minimal Wavefront OBJ reader (`v` and `f` lines; polygons fanned into triangles) for the
//! Rust benches and tests. Python users load meshes with trimesh (`rrm.load_mesh`).

use super::Mesh;
use crate::error::{invalid, Result};

pub fn parse(text: &str) -> Result<Mesh> {
    let mut v: Vec<[f32; 3]> = Vec::new();
    let mut f: Vec<[u32; 3]> = Vec::new();
    for (line_no, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        let bad = |what: &str| invalid(format!("OBJ line {}: {what}: '{line}'", line_no + 1));
        match it.next() {
            Some("v") => {
                let mut p = [0.0f32; 3];
                for c in &mut p {
                    *c = it
                        .next()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| bad("expected three coordinates"))?;
                }
                v.push(p);
            }
            Some("f") => {
                let idx: Vec<u32> = it
                    .map(|s| {
                        let k: i64 = s
                            .split('/')
                            .next()
                            .unwrap_or("")
                            .parse()
                            .map_err(|_| bad("bad index"))?;
                        // 1-based, or negative: relative to the end.
                        let k = if k < 0 { v.len() as i64 + k } else { k - 1 };
                        u32::try_from(k).map_err(|_| bad("index out of range"))
                    })
                    .collect::<Result<_>>()?;
                if idx.len() < 3 {
                    return Err(bad("a face needs three vertices"));
                }
                for k in 1..idx.len() - 1 {
                    f.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Mesh::new(v, f)
}

/// Reads an OBJ file; one named `*.gz` is gunzipped first (the package's bunny is).
pub fn load(path: &std::path::Path) -> Result<Mesh> {
    let cannot = |e: std::io::Error| invalid(format!("cannot read {}: {e}", path.display()));
    let gz = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"));
    let text = if gz {
        let mut text = String::new();
        let file = std::fs::File::open(path).map_err(cannot)?;
        std::io::Read::read_to_string(&mut flate2::read::GzDecoder::new(file), &mut text)
            .map_err(cannot)?;
        text
    } else {
        std::fs::read_to_string(path).map_err(cannot)?
    };
    parse(&text)
}
