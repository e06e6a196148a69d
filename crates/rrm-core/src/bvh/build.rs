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

/// An inner node with at least TASK_MIN triangles, above a depth set by the thread count, builds
/// its two subtrees as tasks on threads of their own (each with its own node list, appended in
/// depth-first order). The tree does not depend on the split of the work, nor do the SAH sums,
/// which add up bottom-up per subtree. Never deeper than MAX_SPAWN_DEPTH (2^4 threads). Below
/// TASK_MIN triangles the per-triangle passes (`in_chunks`) stay on one thread too: a thread
/// costs more than it saves there.
const TASK_MIN: usize = 8192;
const MAX_SPAWN_DEPTH: u32 = 4;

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
    fn centroid(&self) -> Vec3A {
        (self.lo + self.hi) * 0.5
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
    /// The triangles' boxes in build order, permuted with `idx` (their faces): every pass over a
    /// node's range reads them in sequence, where looking them up through `idx` missed the cache
    /// on every triangle once the order was shuffled. The centroid is the box's centre. A task
    /// holds its subtree's part, which starts at `base` in the whole order.
    boxes: &'a mut [Aabb],
    idx: &'a mut [u32],
    base: usize,
    /// The task's nodes, indexed from its root (`append` moves them into the parent's list).
    nodes: Vec<NodeGpu>,
    params: BuildParams,
    /// Below this depth a task's second subtree gets a thread of its own.
    spawn_depth: u32,
    leaves: u32,
    max_depth: u32,
}

struct Subtree {
    nodes: Vec<NodeGpu>,
    leaves: u32,
    max_depth: u32,
}

/// A subtree's SAH sums: its inner nodes' half areas, and its leaves' half area x triangles.
#[derive(Clone, Copy)]
struct Areas {
    inner: f64,
    leaf: f64,
}

#[derive(Clone, Copy)]
struct Bin {
    b: Aabb,
    n: u32,
}

impl<'a> Builder<'a> {
    fn new(
        mesh: &'a Mesh,
        boxes: &'a mut [Aabb],
        idx: &'a mut [u32],
        base: usize,
        params: BuildParams,
        spawn_depth: u32,
    ) -> Self {
        // A leaf holds one triangle at least: 2n - 1 nodes at most (SAH leaves average under
        // two triangles, so a bound from the leaf size fell short and the list was reallocated).
        let nodes = Vec::with_capacity(2 * boxes.len());
        Builder {
            mesh,
            scratch: Vec::with_capacity(3 * MAX_BINS),
            boxes,
            idx,
            base,
            nodes,
            params,
            spawn_depth,
            leaves: 0,
            max_depth: 0,
        }
    }

    /// What a finished task leaves behind, its part of the order released.
    fn finish(self) -> Subtree {
        Subtree {
            nodes: self.nodes,
            leaves: self.leaves,
            max_depth: self.max_depth,
        }
    }

    /// Moves a finished task's nodes to the end of this list, their indices shifted to match.
    fn append(&mut self, task: Subtree) {
        let o = self.nodes.len() as u32;
        self.nodes.extend(task.nodes.into_iter().map(|mut nd| {
            nd.escape += o;
            if nd.packed & super::MAX_LEAF_SIZE == 0 {
                nd.packed += o << LEAF_COUNT_BITS;
            }
            nd
        }));
        self.leaves += task.leaves;
        self.max_depth = self.max_depth.max(task.max_depth);
    }

    /// Builds the subtrees over [start, m) and [m, end) as two tasks, the second on a thread of
    /// its own, and appends them; returns the second's root and both subtrees' sums.
    fn build_tasks(
        &mut self,
        start: usize,
        m: usize,
        end: usize,
        depth: u32,
        c: [Aabb; 4],
    ) -> (usize, Areas, Areas) {
        let (boxes, idx) = (&mut self.boxes[start..end], &mut self.idx[start..end]);
        let (bl, br) = boxes.split_at_mut(m - start);
        let (il, ir) = idx.split_at_mut(m - start);
        let (mesh, params, sd) = (self.mesh, self.params, self.spawn_depth);
        let mut left = Builder::new(mesh, bl, il, self.base + start, params, sd);
        let mut right = Builder::new(mesh, br, ir, self.base + m, params, sd);
        let (nl, nr) = (m - start, end - m);
        let (la, ra) = std::thread::scope(|s| {
            let h = s.spawn(|| right.build(0, nr, depth + 1, c[2], c[3]).1);
            let la = left.build(0, nl, depth + 1, c[0], c[1]).1;
            (la, h.join().expect("a BVH build task panicked"))
        });
        let (left, right) = (left.finish(), right.finish());
        self.append(left);
        let r = self.nodes.len();
        self.append(right);
        (r, la, ra)
    }

    fn range_bounds(&self, start: usize, end: usize) -> (Aabb, Aabb) {
        let mut b = Aabb::EMPTY;
        let mut c = Aabb::EMPTY;
        for t in &self.boxes[start..end] {
            b.grow(t);
            c.grow_point(t.centroid());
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
            let t = self.boxes[i];
            let c = t.centroid();
            let side = if (((c[axis] - lo) * k) as usize) < split {
                self.boxes.swap(i, m);
                self.idx.swap(i, m);
                m += 1;
                0
            } else {
                2
            };
            s[side].grow(&t);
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
        for b in &self.boxes[start..end] {
            let j = ((b.centroid() - cb.lo) * k).min(Vec3A::splat(last));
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
    /// returns its root's index and its SAH sums.
    fn build(&mut self, start: usize, end: usize, depth: u32, b: Aabb, cb: Aabb) -> (usize, Areas) {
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
            let mut pairs: Vec<(Aabb, u32)> =
                (start..end).map(|i| (self.boxes[i], self.idx[i])).collect();
            pairs.select_nth_unstable_by(n / 2, |a, b| {
                a.0.centroid()[axis].total_cmp(&b.0.centroid()[axis])
            });
            for (i, (b, t)) in (start..end).zip(pairs) {
                self.boxes[i] = b;
                self.idx[i] = t;
            }
            let m = start + n / 2;
            let (l, r) = (self.range_bounds(start, m), self.range_bounds(m, end));
            mid = Some((m, [l.0, l.1, r.0, r.1]));
        }
        let (lo, hi) = self.node_bounds(&b, start, end);
        let area = f64::from(b.half_area());
        let sums = match mid {
            None => {
                self.leaves += 1;
                self.nodes[me] = NodeGpu {
                    lo,
                    escape: 0,
                    hi,
                    packed: (((self.base + start) as u32) << LEAF_COUNT_BITS) | n as u32,
                };
                Areas {
                    inner: 0.0,
                    leaf: area * n as f64,
                }
            }
            Some((m, c)) => {
                let (right, l, r) = if depth < self.spawn_depth && n >= TASK_MIN {
                    self.build_tasks(start, m, end, depth, c)
                } else {
                    let l = self.build(start, m, depth + 1, c[0], c[1]).1;
                    let (right, r) = self.build(m, end, depth + 1, c[2], c[3]);
                    (right, l, r)
                };
                self.nodes[me] = NodeGpu {
                    lo,
                    escape: 0,
                    hi,
                    packed: (right as u32) << LEAF_COUNT_BITS,
                };
                Areas {
                    inner: area + l.inner + r.inner,
                    leaf: l.leaf + r.leaf,
                }
            }
        };
        self.nodes[me].escape = self.nodes.len() as u32;
        (me, sums)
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

/// Builds on `threads` threads at most (the tree is the same for any count).
pub fn build(
    mesh: &Mesh,
    params: BuildParams,
    threads: usize,
) -> (Vec<NodeGpu>, Vec<TriGpu>, BuildStats) {
    let t0 = Instant::now();
    let n = mesh.triangle_count();
    let mut boxes = vec![Aabb::EMPTY; n];
    in_chunks(threads, &mut boxes, |first, out| {
        for (i, bb) in (first..).zip(out) {
            let [a, b, c] = mesh.triangle(i).map(Vec3A::from);
            *bb = Aabb {
                lo: a.min(b).min(c),
                hi: a.max(b).max(c),
            };
        }
    });
    let mut idx: Vec<u32> = (0..n as u32).collect();
    // Each level of tasks doubles the threads; one level more than the cores need, so that a
    // core whose subtree finishes first takes up the rest of a lopsided split.
    let spawn_depth = match threads {
        0 | 1 => 0,
        t => (t.next_power_of_two().ilog2() + 1).min(MAX_SPAWN_DEPTH),
    };
    let mut bld = Builder::new(mesh, &mut boxes, &mut idx, 0, params, spawn_depth);
    let (rb, rcb) = bld.range_bounds(0, n);
    let sums = bld.build(0, n, 0, rb, rcb).1;
    let root_area = f64::from(rb.half_area()).max(f64::MIN_POSITIVE);
    let mut tris = vec![TriGpu::default(); n];
    let order = &bld.idx;
    in_chunks(threads, &mut tris, |first, out| {
        for (&i, t) in order[first..].iter().zip(out) {
            let [a, b, c] = mesh.triangle(i as usize);
            *t = TriGpu {
                v0: a.to_array(),
                prim: i,
                v1: b.to_array(),
                material: 0,
                v2: c.to_array(),
                _pad: 0,
            };
        }
    });
    let mut nodes = bld.nodes;
    nodes.shrink_to_fit();
    let stats = BuildStats {
        build_ms: t0.elapsed().as_secs_f64() * 1e3,
        sah_cost: (sums.inner + sums.leaf) / root_area,
        nodes: nodes.len() as u32,
        leaves: bld.leaves,
        max_depth: bld.max_depth,
        triangles: n as u32,
    };
    (nodes, tris, stats)
}

/// Runs `f(first, chunk)` over `out` cut into one chunk per thread (`first`: the chunk's offset).
fn in_chunks<T: Send>(threads: usize, out: &mut [T], f: impl Fn(usize, &mut [T]) + Sync) {
    if threads <= 1 || out.len() < TASK_MIN {
        return f(0, out);
    }
    let len = out.len().div_ceil(threads);
    std::thread::scope(|s| {
        for (k, chunk) in out.chunks_mut(len).enumerate() {
            let f = &f;
            s.spawn(move || f(k * len, chunk));
        }
    });
}
