//! A 4-wide BVH collapsed from the SAH BVH2, its child boxes quantised to 8 bits per axis
//! against a per-node origin and per-axis power-of-two scales, after the compressed wide BVH of
//! Ylitie, Karras and Laine (2017). shaders/common/mesh_wide.wgsl walks it.
//!
//! Four wide, not eight: a node is then 64 bytes, exactly two 32-byte slots of the node
//! bindings, so it never straddles a binding of a split mesh (chunks are powers of two of slots)
//! and needs no bindings of its own; each child slot costs one box test whether it is used or
//! not, and on lavapipe, where every invocation is one SIMD lane, there is no warp to spread
//! eight tests over.

use super::{Bounds, Bvh, NodeGpu, LEAF_COUNT_BITS, MAX_LEAF_SIZE, STACK_SIZE};
use crate::error::{invalid, Result};
use bytemuck::{Pod, Zeroable};
use std::time::Instant;

/// Children per node.
pub const WIDTH: usize = 4;
/// Bits of a traversal-stack entry that hold the children still to visit (one per slot); the
/// node index sits above them (mesh_wide.wgsl).
pub const WIDE_MASK_BITS: u32 = WIDTH as u32;
/// Wide nodes a stack entry can name.
const MAX_WIDE_NODES: usize = 1 << (32 - WIDE_MASK_BITS);
/// Largest coordinate magnitude the quantisation takes (2^100, about 1.3e30, beyond the
/// traversal's own BIG = 1e30): scales stay at most 2^94, so no decoded bound can overflow.
pub const WIDE_MAX_COORD: f32 = 1.267_650_6e30;
/// Smallest positive normal f32: a device may flush anything smaller to zero.
const MIN_NORMAL: f32 = f32::MIN_POSITIVE;

/// A wide node (64 bytes), laid out as two `NodeGpu` slots so the node bindings can hold it
/// (`wide_node` in mesh_wide.wgsl reads it through their fields).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable, PartialEq, Default)]
pub struct WideNodeGpu {
    /// The quantisation origin: at or below the node's box min corner.
    pub origin: [f32; 3],
    /// Biased scale exponents e_x | e_y << 8 | e_z << 16 (scale = f32 with exponent bits e:
    /// 2^(e - 127), or 0 for e = 0), children << 24 (3 bits), internal-child mask << 28.
    pub meta: u32,
    /// Per axis, byte c: child c's min corner in steps of that axis' scale above the origin.
    pub qlo: [u32; 3],
    pub child0: u32,
    /// Per axis, byte c: child c's max corner, likewise.
    pub qhi: [u32; 3],
    pub child1: u32,
    pub child23: [u32; 2],
    pub _pad: [u32; 2],
}

const _: () = assert!(std::mem::size_of::<WideNodeGpu>() == 2 * std::mem::size_of::<NodeGpu>());

impl WideNodeGpu {
    /// Each child: a wide node's index (an internal child), or a leaf as `NodeGpu::packed`
    /// encodes it (first triangle << LEAF_COUNT_BITS | count).
    pub fn children(&self) -> [u32; WIDTH] {
        [self.child0, self.child1, self.child23[0], self.child23[1]]
    }
    pub fn count(&self) -> usize {
        ((self.meta >> 24) & 7) as usize
    }
    pub fn internal(&self, c: usize) -> bool {
        (self.meta >> (28 + c)) & 1 != 0
    }
    pub fn scale(&self, axis: usize) -> f32 {
        scale_of((self.meta >> (8 * axis)) & 0xff)
    }
    /// Child c's box as the GPU decodes it: origin + q * scale in f32 (the product is exact).
    pub fn child_box(&self, c: usize) -> ([f32; 3], [f32; 3]) {
        let q = |w: &[u32; 3], a: usize| ((w[a] >> (8 * c)) & 0xff) as f32;
        let lo = std::array::from_fn(|a| self.origin[a] + q(&self.qlo, a) * self.scale(a));
        let hi = std::array::from_fn(|a| self.origin[a] + q(&self.qhi, a) * self.scale(a));
        (lo, hi)
    }
}

fn scale_of(e: u32) -> f32 {
    f32::from_bits(e << 23)
}

/// A device that flushes subnormal results to zero keeps the sign.
fn flushed(x: f32) -> f32 {
    if x.abs() < MIN_NORMAL {
        0.0f32.copysign(x)
    } else {
        x
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WideStats {
    pub collapse_ms: f64,
    pub nodes: u32,
    /// Levels below the root (the traversal stack holds one entry per level).
    pub max_depth: u32,
}

/// The wide BVH of one BVH2: nodes breadth-first per parent (a node's internal children are
/// consecutive), the root first; triangles stay the BVH2's (`Bvh::tris`).
#[derive(Debug, Clone, PartialEq)]
pub struct WideBvh {
    /// The BVH2's root: its exact box, which the walk tests first (as the stack walk does),
    /// so a ray that misses the mesh costs one box, not the root's four.
    pub root: NodeGpu,
    pub nodes: Vec<WideNodeGpu>,
    pub stats: WideStats,
}

type Box3 = ([f32; 3], [f32; 3]);

fn half_area((lo, hi): &Box3) -> f32 {
    let d: [f32; 3] = std::array::from_fn(|a| (hi[a] - lo[a]).max(0.0));
    d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
}

impl WideBvh {
    /// Collapses `bvh` (box bounds) greedily: a wide node takes its BVH2 node's two children,
    /// then opens the internal child of largest surface area until it has four. Fails for
    /// sphere bounds (there are no boxes to quantise) and for coordinates past WIDE_MAX_COORD.
    pub fn collapse(bvh: &Bvh) -> Result<WideBvh> {
        let t0 = Instant::now();
        if bvh.params.bounds != Bounds::Aabb {
            return Err(invalid(
                "traversal 'wide' quantises boxes: it needs bounds 'aabb', not 'sphere'",
            ));
        }
        let root = &bvh.nodes[0];
        let big = root
            .lo
            .iter()
            .chain(&root.hi)
            .any(|c| c.abs() > WIDE_MAX_COORD);
        if big {
            return Err(invalid(format!(
                "traversal 'wide' takes coordinates up to {WIDE_MAX_COORD:e} in magnitude; the \
                 mesh spans {:?} to {:?}: use 'stack'",
                root.lo, root.hi
            )));
        }
        let bx = |i: u32| -> Box3 { (bvh.nodes[i as usize].lo, bvh.nodes[i as usize].hi) };
        let leaf = |i: u32| bvh.nodes[i as usize].packed & MAX_LEAF_SIZE != 0;
        let kids_of = |i: u32| [i + 1, bvh.nodes[i as usize].packed >> LEAF_COUNT_BITS];
        let mut nodes = vec![WideNodeGpu::default()];
        let mut max_depth = 0;
        // (wide node, its BVH2 node, depth)
        let mut todo = vec![(0usize, 0u32, 0u32)];
        while let Some((w, b, depth)) = todo.pop() {
            max_depth = max_depth.max(depth);
            let mut kids: Vec<u32> = if leaf(b) {
                vec![b]
            } else {
                kids_of(b).to_vec()
            };
            while kids.len() < WIDTH {
                let open = kids
                    .iter()
                    .enumerate()
                    .filter(|(_, &k)| !leaf(k))
                    .max_by(|a, b| half_area(&bx(*a.1)).total_cmp(&half_area(&bx(*b.1))));
                let Some((j, &k)) = open else { break };
                kids.splice(j..=j, kids_of(k));
            }
            let mut refs = [0u32; WIDTH];
            let mut internal = 0u32;
            for (c, &k) in kids.iter().enumerate() {
                if leaf(k) {
                    refs[c] = bvh.nodes[k as usize].packed;
                } else {
                    internal |= 1 << c;
                    refs[c] = nodes.len() as u32;
                    todo.push((nodes.len(), k, depth + 1));
                    nodes.push(WideNodeGpu::default());
                }
            }
            let boxes: Vec<Box3> = kids.iter().map(|&k| bx(k)).collect();
            nodes[w] = quantise(&bx(b), &boxes, refs, internal);
        }
        if nodes.len() > MAX_WIDE_NODES {
            return Err(invalid(format!(
                "the wide BVH has {} nodes, more than the {MAX_WIDE_NODES} its traversal \
                 stack can name: use 'stack'",
                nodes.len()
            )));
        }
        // A wide level is at least one BVH2 level, so the build's depth bound holds.
        assert!(max_depth < STACK_SIZE, "wide depth {max_depth}");
        let stats = WideStats {
            collapse_ms: t0.elapsed().as_secs_f64() * 1e3,
            nodes: nodes.len() as u32,
            max_depth,
        };
        Ok(WideBvh {
            root: *root,
            nodes,
            stats,
        })
    }

    /// The 32-byte slots the node bindings hold: the root's box and an unused slot, then two
    /// per node (node k in slots 2k + 2 and 2k + 3: a node never straddles a binding).
    pub fn slots(&self) -> Vec<NodeGpu> {
        let mut s = vec![self.root, NodeGpu::default()];
        s.extend_from_slice(bytemuck::cast_slice(&self.nodes));
        s
    }

    /// Bytes of the node array on the GPU.
    pub fn node_bytes(&self) -> u64 {
        (std::mem::size_of_val(self.nodes.as_slice()) + 2 * std::mem::size_of::<NodeGpu>()) as u64
    }
}

/// The node over `node` (its exact box) with `kids` boxes. Per axis the origin is the box's
/// min corner (pulled to 0 or -MIN_NORMAL when subnormal, so that it survives a flush to zero),
/// the scale the smallest power of two with 255 steps covering the box; each child's min is
/// rounded down and its max up, then moved a step further while the decoded bound, as the GPU
/// computes it in f32 (with or without subnormals flushed), would not contain the child. Should
/// 255 steps not reach a max (a decoded value that a flush would pull below it), the axis takes
/// the next larger scale.
fn quantise(node: &Box3, kids: &[Box3], refs: [u32; WIDTH], internal: u32) -> WideNodeGpu {
    let mut n = WideNodeGpu {
        meta: ((kids.len() as u32) << 24) | (internal << 28),
        child0: refs[0],
        child1: refs[1],
        child23: [refs[2], refs[3]],
        ..Default::default()
    };
    for a in 0..3 {
        let lo = node.0[a];
        let p = if lo.abs() >= MIN_NORMAL {
            lo
        } else if lo < 0.0 {
            -MIN_NORMAL
        } else {
            0.0
        };
        n.origin[a] = p;
        let extent = f64::from(node.1[a]) - f64::from(p);
        let mut e = if extent <= 0.0 {
            0
        } else {
            // The smallest e >= 1 with 255 * 2^(e - 127) >= extent.
            let mut e = ((extent / 255.0).log2().ceil() as i32 + 127).clamp(1, 254) as u32;
            while e > 1 && 255.0 * f64::from(scale_of(e - 1)) >= extent {
                e -= 1;
            }
            while 255.0 * f64::from(scale_of(e)) < extent {
                e += 1;
            }
            e
        };
        let (qlo, qhi) = loop {
            if let Some(q) = quantise_axis(p, scale_of(e), kids.iter().map(|k| (k.0[a], k.1[a]))) {
                break q;
            }
            e += 1;
            assert!(e < 255, "no scale quantises the axis");
        };
        n.meta |= e << (8 * a);
        n.qlo[a] = qlo;
        n.qhi[a] = qhi;
    }
    n
}

/// One axis of every child: (qlo, qhi) packed a byte per child, or None if 255 steps of `s`
/// from `p` cannot reach some child's max.
fn quantise_axis(p: f32, s: f32, kids: impl Iterator<Item = (f32, f32)>) -> Option<(u32, u32)> {
    let decode = |q: u32| p + q as f32 * s;
    let below = |x: f32, v: f32| x <= v && flushed(x) <= v;
    let above = |x: f32, v: f32| x >= v && flushed(x) >= v;
    let (mut qlo, mut qhi) = (0u32, 0u32);
    for (c, (lo, hi)) in kids.enumerate() {
        let step = |v: f32, round: fn(f64) -> f64| {
            if s == 0.0 {
                0
            } else {
                round((f64::from(v) - f64::from(p)) / f64::from(s)).clamp(0.0, 255.0) as u32
            }
        };
        // q = 0 decodes to p, which is at or below every child's min.
        let mut l = step(lo, f64::floor);
        while l > 0 && !below(decode(l), lo) {
            l -= 1;
        }
        let mut h = step(hi, f64::ceil).max(l);
        while !above(decode(h), hi) {
            if h == 255 {
                return None;
            }
            h += 1;
        }
        qlo |= l << (8 * c);
        qhi |= h << (8 * c);
    }
    Some((qlo, qhi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::BuildParams;
    use crate::mesh::procedural::lumpy_torus;
    use crate::mesh::{icosphere, Mesh};

    fn ulp(x: f32) -> f32 {
        (f32::from_bits(x.abs().to_bits() + 1) - x.abs()).max(MIN_NORMAL)
    }

    /// The quantised child `q` contains the exact `e`, decoded as the GPU does with and without
    /// subnormals flushed, and is at most a step `s` and a few roundings looser (or the 8 bits
    /// would have bought nothing).
    fn assert_contains(q: &Box3, e: &Box3, s: [f32; 3], what: &str) {
        for (a, s) in s.into_iter().enumerate() {
            for f in [|x: f32| x, flushed] {
                assert!(
                    f(q.0[a]) <= e.0[a] && f(q.1[a]) >= e.1[a],
                    "{what} axis {a}: quantised {q:?} does not contain {e:?}"
                );
            }
            let slack = s + 4.0 * ulp(e.0[a]).max(ulp(e.1[a]));
            assert!(
                e.0[a] - q.0[a] <= slack && q.1[a] - e.1[a] <= slack,
                "{what} axis {a}: {q:?} is looser than {slack} around {e:?}"
            );
        }
    }

    /// The exact box of the triangles under each child, checked against its quantised box.
    fn check_subtree(b: &Bvh, w: &WideBvh, k: usize, seen: &mut [u32]) -> Box3 {
        let n = &w.nodes[k];
        let grow = |bb: &mut Box3, o: &Box3| {
            for a in 0..3 {
                bb.0[a] = bb.0[a].min(o.0[a]);
                bb.1[a] = bb.1[a].max(o.1[a]);
            }
        };
        let empty = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        let mut all = empty;
        assert!((1..=WIDTH).contains(&n.count()));
        for (c, &r) in n.children().iter().enumerate().take(n.count()) {
            let bb = if n.internal(c) {
                assert!((r as usize) < w.nodes.len());
                check_subtree(b, w, r as usize, seen)
            } else {
                let (first, count) = (r >> LEAF_COUNT_BITS, r & MAX_LEAF_SIZE);
                assert!(count > 0);
                let mut bb = empty;
                for t in first..first + count {
                    seen[t as usize] += 1;
                    let tr = &b.tris[t as usize];
                    for v in [tr.v0, tr.v1, tr.v2] {
                        grow(&mut bb, &(v, v));
                    }
                }
                bb
            };
            let s = std::array::from_fn(|a| n.scale(a));
            assert_contains(&n.child_box(c), &bb, s, &format!("node {k} child {c}"));
            grow(&mut all, &bb);
        }
        all
    }

    /// Every child box of the wide BVH of `m` contains its triangles; every triangle is under
    /// exactly one leaf.
    fn check(m: &Mesh) -> (Bvh, WideBvh) {
        let b = Bvh::build(m, BuildParams::default()).unwrap();
        let w = WideBvh::collapse(&b).unwrap();
        let mut seen = vec![0u32; b.tris.len()];
        check_subtree(&b, &w, 0, &mut seen);
        assert!(seen.iter().all(|&s| s == 1), "every triangle in one leaf");
        assert_eq!(w.stats.nodes as usize, w.nodes.len());
        (b, w)
    }

    #[test]
    fn quantised_boxes_contain_their_children() {
        for m in [icosphere(3), lumpy_torus(64, 24)] {
            let (b, w) = check(&m);
            // Four wide: each node stands for up to three of the BVH2's inner nodes, fewer where
            // the greedy collapse leaves a node with two or three children (about half here).
            let inner = (b.stats.nodes - b.stats.leaves) as usize;
            assert!(
                w.nodes.len() * 3 < inner * 2,
                "{} of {inner}",
                w.nodes.len()
            );
            assert!(w.stats.max_depth < b.stats.max_depth);
            // The root's exact box first, then two slots a node.
            let slots = w.slots();
            assert_eq!((slots[0], slots.len()), (b.nodes[0], 2 + 2 * w.nodes.len()));
            assert_eq!(
                w.node_bytes(),
                std::mem::size_of_val(slots.as_slice()) as u64
            );
        }
    }

    fn transformed(m: &Mesh, f: impl Fn([f32; 3]) -> [f32; 3]) -> Mesh {
        let v = m.vertices().iter().map(|p| f(p.to_array())).collect();
        Mesh::new(v, m.faces().to_vec()).unwrap()
    }

    #[test]
    fn flat_far_and_huge_meshes_are_contained() {
        let ico = icosphere(2);
        for (what, f) in [
            // Every box flat in z (scale 0 on that axis), or flat in x away from 0.
            (
                "flat z",
                &(|p: [f32; 3]| [p[0], p[1], 0.0]) as &dyn Fn([f32; 3]) -> [f32; 3],
            ),
            ("flat x", &|p| [1e-3, p[1], p[2] + 5.0]),
            // Far from the origin with a small extent: steps finer than the origin's ulp.
            ("far", &|p| [1e6 + p[0] * 1e-3, -1e6 + p[1], p[2] * 1e4]),
            ("huge", &|p| p.map(|c| c * 1e15)),
            // (Faces need finite areas: differences below 1.8e19, coordinates below about 1e26.)
            ("huge offset", &|p| p.map(|c| 1e25 + c * 1e19)),
            // Up to WIDE_MAX_COORD on an axis the faces are flat in.
            ("at the limit", &|p| [1.2e30, p[1], p[2]]),
            ("small", &|p| p.map(|c| c * 1e-15)),
        ] {
            eprintln!("{what}");
            check(&transformed(&ico, f));
        }
    }

    #[test]
    fn boxes_at_every_scale_are_contained() {
        // Boxes too small or too large for a mesh to keep its faces (their areas underflow or
        // overflow): subnormal, near MIN_NORMAL, straddling 0, up to WIDE_MAX_COORD, some flat
        // and some a point, quantised directly.
        let mut rng = crate::rng::Rng::new(0x9e37_79b9_7f4a_7c15);
        for exp in (-149..=100).step_by(3) {
            for _ in 0..40 {
                let size = 2f32.powi(exp);
                let centre: [f32; 3] = std::array::from_fn(|_| match rng.f32() {
                    x if x < 0.3 => 0.0,
                    x if x < 0.6 => (rng.f32() - 0.5) * size * 4.0,
                    _ => (rng.f32() - 0.5) * WIDE_MAX_COORD.min(size * 1e6),
                });
                let kids: Vec<Box3> = (0..1 + (rng.f32() * 4.0) as usize % WIDTH)
                    .map(|_| {
                        let mut b = ([0.0; 3], [0.0; 3]);
                        for (a, c) in centre.iter().enumerate() {
                            let x = (c + (rng.f32() - 0.5) * size)
                                .clamp(-WIDE_MAX_COORD, WIDE_MAX_COORD);
                            let flat = rng.f32() < 0.2;
                            let d = if flat { 0.0 } else { rng.f32() * size };
                            b.0[a] = x;
                            b.1[a] = (x + d).min(WIDE_MAX_COORD);
                        }
                        b
                    })
                    .collect();
                let mut node = kids[0];
                for k in &kids {
                    for a in 0..3 {
                        node.0[a] = node.0[a].min(k.0[a]);
                        node.1[a] = node.1[a].max(k.1[a]);
                    }
                }
                let n = quantise(&node, &kids, [0; WIDTH], 0);
                let s = std::array::from_fn(|a| n.scale(a));
                for (c, k) in kids.iter().enumerate() {
                    assert_contains(&n.child_box(c), k, s, &format!("2^{exp} child {c}"));
                }
            }
        }
    }

    #[test]
    fn a_single_leaf_is_a_root_with_one_child() {
        let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let m = Mesh::new(v, vec![[0, 1, 2]]).unwrap();
        let (_, w) = check(&m);
        assert_eq!((w.nodes.len(), w.nodes[0].count()), (1, 1));
        assert!(!w.nodes[0].internal(0));
    }

    #[test]
    fn spheres_and_huge_coordinates_are_refused() {
        let m = icosphere(1);
        let p = BuildParams {
            bounds: Bounds::Sphere,
            ..Default::default()
        };
        let e = WideBvh::collapse(&Bvh::build(&m, p).unwrap()).unwrap_err();
        assert!(e.to_string().contains("aabb"), "{e}");
        let far = transformed(&m, |p| [2e30, p[1], p[2]]);
        let e = WideBvh::collapse(&Bvh::build(&far, BuildParams::default()).unwrap());
        assert!(e.unwrap_err().to_string().contains("coordinates"));
    }
}
