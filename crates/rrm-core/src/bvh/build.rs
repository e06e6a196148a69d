//! Binned SAH build (Wald 2007), emitting nodes directly in depth-first order: a node's left
//! child is the next node and its escape index is the node after its subtree.

use super::{Bounds, BuildParams, BuildStats, NodeGpu, TriGpu, LEAF_COUNT_BITS, MAX_BINS};
use crate::mesh::Mesh;
use glam::Vec3A;
use std::time::Instant;

/// Nodes deeper than this are split at the object median, which bounds the depth of any tree by
/// this plus log2(triangles): the GPU's traversal stack has STACK_SIZE entries.
const SAH_DEPTH_LIMIT: u32 = 32;
const _: () = assert!(
    SAH_DEPTH_LIMIT + crate::mesh::MAX_TRIANGLES.ilog2() < super::STACK_SIZE,
    "a tree may outgrow the GPU's traversal stack"
);

#[derive(Clone, Copy)]
struct Aabb {
    lo: Vec3A,
    hi: Vec3A,
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        lo: Vec3A::splat(f32::INFINITY),
        hi: Vec3A::splat(f32::NEG_INFINITY),
    };
    fn grow(&mut self, b: &Aabb) {
        self.lo = self.lo.min(b.lo);
        self.hi = self.hi.max(b.hi);
    }
    fn grow_point(&mut self, p: Vec3A) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }
    /// Half the surface area (the SAH only uses ratios).
    fn half_area(&self) -> f32 {
        let d = (self.hi - self.lo).max(Vec3A::ZERO);
        d.x * d.y + d.y * d.z + d.z * d.x
    }
}

/// A chosen SAH split: its cost, the axis, the bin boundary, and the bin count it was found with.
struct Split {
    cost: f32,
    axis: usize,
    split: usize,
    bins: usize,
}

struct Builder<'a> {
    mesh: &'a Mesh,
    /// Reused bins of `best_split`.
    scratch: Vec<Bin>,
    boxes: Vec<Aabb>,
    centroids: Vec<Vec3A>,
    idx: Vec<u32>,
    nodes: Vec<NodeGpu>,
    params: BuildParams,
    leaves: u32,
    max_depth: u32,
    inner_area: f64,
    leaf_area: f64,
}

#[derive(Clone, Copy)]
struct Bin {
    b: Aabb,
    n: u32,
}

impl Builder<'_> {
    fn range_bounds(&self, start: usize, end: usize) -> (Aabb, Aabb) {
        let mut b = Aabb::EMPTY;
        let mut c = Aabb::EMPTY;
        for &i in &self.idx[start..end] {
            b.grow(&self.boxes[i as usize]);
            c.grow_point(self.centroids[i as usize]);
        }
        (b, c)
    }

    /// Moves the triangles whose centroid bins below `split` on `axis` to the front; returns
    /// how many there are and the (box, centroid) bounds of both sides, found in the same pass.
    fn partition(
        &mut self,
        start: usize,
        end: usize,
        axis: usize,
        lo: f32,
        k: f32,
        split: usize,
    ) -> (usize, [Aabb; 4]) {
        let mut s = [Aabb::EMPTY; 4];
        let mut m = start;
        for i in start..end {
            let t = self.idx[i] as usize;
            let c = self.centroids[t];
            let side = if (((c[axis] - lo) * k) as usize) < split {
                self.idx.swap(i, m);
                m += 1;
                0
            } else {
                2
            };
            s[side].grow(&self.boxes[t]);
            s[side + 1].grow_point(c);
        }
        (m - start, s)
    }

    /// Best SAH split over all three axes: (cost, axis, bin boundary), or None if the
    /// centroids coincide. All three axes are binned in one pass over the triangles.
    fn best_split(&mut self, start: usize, end: usize, cb: &Aabb) -> Option<Split> {
        // Small nodes get fewer bins (never fewer than their triangles, so no candidate plane
        // between distinct centroids is lost to bin width more than with the full count), and
        // only the bins in use are cleared: clearing all of them dominated small nodes.
        let nb = (self.params.bins as usize).min((end - start).max(4));
        let ext = cb.hi - cb.lo;
        let k = Vec3A::select(
            ext.cmpgt(Vec3A::ZERO),
            Vec3A::splat(nb as f32 * (1.0 - 1e-6)) / ext,
            Vec3A::ZERO,
        );
        let empty = Bin {
            b: Aabb::EMPTY,
            n: 0,
        };
        let mut flat = std::mem::take(&mut self.scratch);
        flat.clear();
        flat.resize(3 * nb, empty);
        let last = (nb - 1) as f32;
        for &i in &self.idx[start..end] {
            let (c, b) = (self.centroids[i as usize], &self.boxes[i as usize]);
            let j = ((c - cb.lo) * k).min(Vec3A::splat(last));
            for axis in 0..3 {
                let bin = &mut flat[axis * nb + j[axis] as usize];
                bin.b.grow(b);
                bin.n += 1;
            }
        }
        let best = Self::sweep(&flat, nb, &ext);
        self.scratch = flat;
        best.map(|(cost, axis, split)| Split {
            cost,
            axis,
            split,
            bins: nb,
        })
    }

    /// The cheapest bin boundary over the axes with extent: (cost, axis, boundary).
    fn sweep(flat: &[Bin], nb: usize, ext: &Vec3A) -> Option<(f32, usize, usize)> {
        let mut best: Option<(f32, usize, usize)> = None;
        for (axis, bins) in flat.chunks_exact(nb).enumerate() {
            if ext[axis] <= 0.0 {
                continue;
            }
            // Sweep from the right for the right-side areas, then from the left.
            let mut right = [0.0f32; MAX_BINS];
            let mut right_n = [0u32; MAX_BINS];
            let mut acc = Aabb::EMPTY;
            let mut n = 0u32;
            for j in (1..nb).rev() {
                acc.grow(&bins[j].b);
                n += bins[j].n;
                right[j] = acc.half_area();
                right_n[j] = n;
            }
            let mut acc = Aabb::EMPTY;
            let mut n = 0u32;
            for j in 1..nb {
                acc.grow(&bins[j - 1].b);
                n += bins[j - 1].n;
                if n == 0 || right_n[j] == 0 {
                    continue;
                }
                let cost = acc.half_area() * n as f32 + right[j] * right_n[j] as f32;
                if best.is_none_or(|b| cost < b.0) {
                    best = Some((cost, axis, j));
                }
            }
        }
        best
    }

    /// Emits the subtree over idx[start..end], whose box and centroid bounds are `b` and `cb`;
    /// returns its root's index.
    fn build(&mut self, start: usize, end: usize, depth: u32, b: Aabb, cb: Aabb) -> usize {
        let n = end - start;
        let me = self.nodes.len();
        self.nodes.push(NodeGpu::default());
        self.max_depth = self.max_depth.max(depth);
        let leaf_max = self.params.leaf_size as usize;
        let mut mid = None;
        // A single triangle cannot be split: no binning for it.
        if depth < SAH_DEPTH_LIMIT && n > 1 {
            if let Some(Split {
                cost,
                axis,
                split,
                bins,
            }) = self.best_split(start, end, &cb)
            {
                // Leaf cost n * C_int against C_trav + split cost, with C_trav = C_int = 1.
                let split_cost = 1.0 + cost / b.half_area().max(f32::MIN_POSITIVE);
                if n > leaf_max || split_cost < n as f32 {
                    let k = bins as f32 * (1.0 - 1e-6) / (cb.hi[axis] - cb.lo[axis]);
                    let (m, bounds) = self.partition(start, end, axis, cb.lo[axis], k, split);
                    if m > 0 && m < n {
                        mid = Some((start + m, bounds));
                    }
                }
            }
        }
        if mid.is_none() && n > leaf_max {
            // Coincident centroids or a deep node: split at the object median of the widest axis.
            let ext = cb.hi - cb.lo;
            let axis = if ext.x >= ext.y && ext.x >= ext.z {
                0
            } else if ext.y >= ext.z {
                1
            } else {
                2
            };
            let c = &self.centroids;
            self.idx[start..end].select_nth_unstable_by(n / 2, |&a, &bb| {
                c[a as usize][axis].total_cmp(&c[bb as usize][axis])
            });
            let m = start + n / 2;
            let (l, r) = (self.range_bounds(start, m), self.range_bounds(m, end));
            mid = Some((m, [l.0, l.1, r.0, r.1]));
        }
        let (lo, hi) = self.node_bounds(&b, start, end);
        match mid {
            None => {
                self.leaves += 1;
                self.leaf_area += f64::from(b.half_area()) * n as f64;
                self.nodes[me] = NodeGpu {
                    lo,
                    escape: 0,
                    hi,
                    packed: ((start as u32) << LEAF_COUNT_BITS) | n as u32,
                };
            }
            Some((m, [lb, lcb, rb, rcb])) => {
                self.inner_area += f64::from(b.half_area());
                self.build(start, m, depth + 1, lb, lcb);
                let right = self.build(m, end, depth + 1, rb, rcb);
                self.nodes[me] = NodeGpu {
                    lo,
                    escape: 0,
                    hi,
                    packed: (right as u32) << LEAF_COUNT_BITS,
                };
            }
        }
        self.nodes[me].escape = self.nodes.len() as u32;
        me
    }

    /// The node's bounds as the GPU stores them: the box, or a bounding sphere about its centre.
    fn node_bounds(&self, b: &Aabb, start: usize, end: usize) -> ([f32; 3], [f32; 3]) {
        match self.params.bounds {
            Bounds::Aabb => (b.lo.to_array(), b.hi.to_array()),
            Bounds::Sphere => {
                let c = (b.lo + b.hi) * 0.5;
                let mut r2 = 0.0f32;
                for &i in &self.idx[start..end] {
                    for p in self.mesh.triangle(i as usize) {
                        r2 = r2.max((Vec3A::from(p) - c).length_squared());
                    }
                }
                // Enlarged by a few ulps of the largest coordinate, so that rounding in the
                // GPU's sphere test can never cull a triangle the sphere contains.
                let scale = c.abs().max_element().max(r2.sqrt());
                let r = r2.sqrt() * (1.0 + 1e-6) + scale * 4.0 * f32::EPSILON;
                (c.to_array(), [r, 0.0, 0.0])
            }
        }
    }
}

pub fn build(mesh: &Mesh, params: BuildParams) -> (Vec<NodeGpu>, Vec<TriGpu>, BuildStats) {
    let t0 = Instant::now();
    let n = mesh.triangle_count();
    let mut boxes = Vec::with_capacity(n);
    let mut centroids = Vec::with_capacity(n);
    for i in 0..n {
        let [a, b, c] = mesh.triangle(i).map(Vec3A::from);
        let bb = Aabb {
            lo: a.min(b).min(c),
            hi: a.max(b).max(c),
        };
        centroids.push((bb.lo + bb.hi) * 0.5);
        boxes.push(bb);
    }
    let mut bld = Builder {
        mesh,
        scratch: Vec::with_capacity(3 * MAX_BINS),
        boxes,
        centroids,
        idx: (0..n as u32).collect(),
        nodes: Vec::with_capacity(2 * n / params.leaf_size.max(1) as usize + 1),
        params,
        leaves: 0,
        max_depth: 0,
        inner_area: 0.0,
        leaf_area: 0.0,
    };
    let (rb, rcb) = bld.range_bounds(0, n);
    bld.build(0, n, 0, rb, rcb);
    let root_area = f64::from(rb.half_area()).max(f64::MIN_POSITIVE);
    let tris = bld
        .idx
        .iter()
        .map(|&i| {
            let [a, b, c] = mesh.triangle(i as usize);
            TriGpu {
                v0: a.to_array(),
                prim: i,
                v1: b.to_array(),
                material: 0,
                v2: c.to_array(),
                _pad: 0,
            }
        })
        .collect();
    let stats = BuildStats {
        build_ms: t0.elapsed().as_secs_f64() * 1e3,
        sah_cost: (bld.inner_area + bld.leaf_area) / root_area,
        nodes: bld.nodes.len() as u32,
        leaves: bld.leaves,
        max_depth: bld.max_depth,
        triangles: n as u32,
    };
    (bld.nodes, tris, stats)
}
