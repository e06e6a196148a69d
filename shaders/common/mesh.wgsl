// Triangle meshes: the flattened BVH (crates/rrm-core/src/bvh), its traversal and the watertight
// ray/triangle test. The CPU reference in bvh/traverse.rs follows this file step by step.
// Self-contained, so the ray-query pass can use it without the renderer's declarations.

override HAS_MESH: bool = false;
// Stackless traversal through escape indices (the paper's) instead of the ordered stack; the
// wide BVH's walk is mesh_wide.wgsl (MESH_WIDE), the subgroup's packet walk mesh_subgroup.wgsl.
// Packets of rays in one invocation (mesh_packet.wgsl) take several rays at once, so the passes
// call them directly.
override MESH_STACKLESS: bool = false;
// Bounding spheres (the paper's) instead of boxes.
override MESH_SPHERES: bool = false;

// A node, 32 bytes, depth-first: the left child of an inner node is the next node.
struct BvhNode {
    lo: vec3<f32>,   // box min corner, or the bounding sphere's centre
    escape: u32,     // the node after this subtree (stackless traversal goes there on a miss)
    hi: vec3<f32>,   // box max corner, or x: the bounding sphere's radius
    packed: u32,     // leaf: first triangle << 4 | count (1..=15); inner: right child << 4
}

struct Tri {
    v0: vec3<f32>,
    prim: u32,       // index of the face in its mesh, as ray queries report it
    v1: vec3<f32>,
    material: u32,   // material index
    v2: vec3<f32>,
    _pad: u32,
}

// A mesh larger than one storage binding is split over up to four bindings per array
// (MAX_MESH_CHUNKS in gpu/mesh.rs): chunk c holds 2^NODE_SHIFT nodes (2^TRI_SHIFT triangles)
// from index c << NODE_SHIFT on, the largest power of two the device's binding limit allows, so a
// chunk is found with a shift. MESH_SPLIT is false when each array fits one binding: the loads
// then fold to the first binding and cost nothing.
override MESH_SPLIT: bool = false;
override NODE_SHIFT: u32 = 31u;
override TRI_SHIFT: u32 = 31u;
@group(3) @binding(0) var<storage, read> bvh_nodes0: array<BvhNode>;
@group(3) @binding(1) var<storage, read> bvh_tris0: array<Tri>;
@group(3) @binding(2) var<storage, read> bvh_nodes1: array<BvhNode>;
@group(3) @binding(3) var<storage, read> bvh_tris1: array<Tri>;
@group(3) @binding(4) var<storage, read> bvh_nodes2: array<BvhNode>;
@group(3) @binding(5) var<storage, read> bvh_tris2: array<Tri>;
@group(3) @binding(6) var<storage, read> bvh_nodes3: array<BvhNode>;
@group(3) @binding(7) var<storage, read> bvh_tris3: array<Tri>;

fn bvh_node(i: u32) -> BvhNode {
    if (!MESH_SPLIT) {
        return bvh_nodes0[i];
    }
    let j = i & ((1u << NODE_SHIFT) - 1u);
    var n: BvhNode;
    switch (i >> NODE_SHIFT) {
        case 0u: { n = bvh_nodes0[j]; }
        case 1u: { n = bvh_nodes1[j]; }
        case 2u: { n = bvh_nodes2[j]; }
        default: { n = bvh_nodes3[j]; }
    }
    return n;
}

fn bvh_tri(i: u32) -> Tri {
    if (!MESH_SPLIT) {
        return bvh_tris0[i];
    }
    let j = i & ((1u << TRI_SHIFT) - 1u);
    var t: Tri;
    switch (i >> TRI_SHIFT) {
        case 0u: { t = bvh_tris0[j]; }
        case 1u: { t = bvh_tris1[j]; }
        case 2u: { t = bvh_tris2[j]; }
        default: { t = bvh_tris3[j]; }
    }
    return t;
}

// The traversal stack lives in workgroup memory, one slice per invocation: a function-local
// array would be zero-filled on every call (WGSL initialises every var), which cost more than
// the traversal itself on lavapipe. STACK_LANES (= WG) x STACK_SIZE entries x 4 bytes = 16 KiB,
// the default workgroup storage limit. Every entry point that traces meshes sets `mesh_lane`.
var<workgroup> mesh_stack: array<u32, STACK_LANES * STACK_SIZE>;
var<private> mesh_lane: u32;
// NO_PRIM, the leaf encoding and the traversal's epsilons (SLAB_SCALE: Ize 2013's robust slab
// test; EDGE_REL; TMAX_SLACK; NODE_SLACK; MIN_DIR; SPHERE_WIDEN) come from the Rust prelude,
// documented in crates/rrm-core/src/bvh.

struct MeshRay {
    o: vec3<f32>,
    d: vec3<f32>,
    inv: vec3<f32>,
    par: vec3<bool>,     // axes with |d| < MIN_DIR
    any_par: bool,
    // The watertight test's axes: kz is the largest |d| component and (kx, ky, kz) a cyclic
    // rotation of (x, y, z), so that rotating a vector is two selects, never a run-time index
    // (slow on SIMD CPUs). Woop et al. also swap kx and ky when d[kz] < 0 to keep the winding;
    // without culling the swap only flips the signs of U, V, W and det together, so it is left out.
    kz: u32,
    s: vec3<f32>,        // Sx, Sy, Sz of the shear
}

struct MeshHit {
    t: f32,
    u: f32,
    v: f32,
    tri: u32,            // triangle index (bvh_tri), NO_PRIM for a miss
    prim: u32,
}

// (v[kx], v[ky], v[kz]) with kx = kz + 1, ky = kz + 2 (mod 3).
fn rotate(v: vec3<f32>, kz: u32) -> vec3<f32> {
    return select(select(v.yzx, v.zxy, kz == 1u), v, kz == 2u);
}

fn safe_rcp(x: f32) -> f32 {
    return 1.0 / select(x, select(MIN_DIR, -MIN_DIR, x < 0.0), abs(x) < MIN_DIR);
}

fn mesh_ray(o: vec3<f32>, d: vec3<f32>) -> MeshRay {
    var r: MeshRay;
    r.o = o;
    r.d = d;
    r.inv = vec3<f32>(safe_rcp(d.x), safe_rcp(d.y), safe_rcp(d.z));
    let a = abs(d);
    r.par = a < vec3<f32>(MIN_DIR);
    r.any_par = any(r.par);
    var kz = 2u;
    if (a.x > a.y) {
        if (a.x > a.z) { kz = 0u; }
    } else if (a.y > a.z) {
        kz = 1u;
    }
    r.kz = kz;
    let dr = rotate(d, kz);
    let sz = 1.0 / dr.z;
    r.s = vec3<f32>(dr.x * sz, dr.y * sz, sz);
    return r;
}

// a*b - c*d with the exact sign (Kahan's algorithm on fused multiply-adds).
fn diff_of_products(a: f32, b: f32, c: f32, d: f32) -> f32 {
    let cd = c * d;
    let err = fma(-c, d, cd);
    let dop = fma(a, b, -cd);
    return dop + err;
}

fn edge(ax: f32, ay: f32, bx: f32, by: f32) -> f32 {
    let e = ax * by - ay * bx;
    if (abs(e) <= EDGE_REL * (abs(ax * by) + abs(ay * bx))) {
        return diff_of_products(ax, by, ay, bx);
    }
    return e;
}

// Watertight ray/triangle test (Woop, Benthin and Wald 2013), both sides. Returns (t, u, v) with
// t > 0, or t = -1 for a miss. The cut-off at tmax is loose: callers compare t exactly.
fn hit_triangle(r: MeshRay, v0: vec3<f32>, v1: vec3<f32>, v2: vec3<f32>, tmax: f32) -> vec3<f32> {
    let miss = vec3<f32>(-1.0, 0.0, 0.0);
    let a = rotate(v0 - r.o, r.kz);
    let b = rotate(v1 - r.o, r.kz);
    let c = rotate(v2 - r.o, r.kz);
    let ax = a.x - r.s.x * a.z;
    let ay = a.y - r.s.y * a.z;
    let bx = b.x - r.s.x * b.z;
    let by = b.y - r.s.y * b.z;
    let cx = c.x - r.s.x * c.z;
    let cy = c.y - r.s.y * c.z;
    let u = edge(cx, cy, bx, by);
    let v = edge(ax, ay, cx, cy);
    let w = edge(bx, by, ax, ay);
    if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) {
        return miss;
    }
    let det = u + v + w;
    if (det == 0.0) {
        return miss;
    }
    let ts = r.s.z * (u * a.z + v * b.z + w * c.z);
    if (ts * sign(det) <= 0.0 || abs(ts) > tmax * TMAX_SLACK * abs(det)) {
        return miss;
    }
    let inv = 1.0 / det;
    return vec3<f32>(ts * inv, v * inv, w * inv);
}

// Entry distance into a node's bounds within [0, tmax], or -1.
fn hit_node(r: MeshRay, n: BvhNode, tmax: f32) -> f32 {
    if (MESH_SPHERES) {
        let rad = n.hi.x;
        let f = r.o - n.lo;
        let b = -dot(f, r.d);
        let l = f + b * r.d;
        let re = rad + SPHERE_WIDEN * (abs(b) + rad);
        let disc = re * re - dot(l, l);
        if (disc < 0.0) {
            return -1.0;
        }
        let s = sqrt(disc);
        if (b + s >= 0.0 && b - s <= tmax) {
            return max(b - s, 0.0);
        }
        return -1.0;
    }
    let t0 = (n.lo - r.o) * r.inv;
    let t1 = (n.hi - r.o) * r.inv;
    var near = min(t0, t1);
    var far = max(t0, t1);
    if (r.any_par) {
        // A parallel axis: inside its slab (faces included) for the whole ray, or never.
        let inside = r.par & (r.o >= n.lo) & (r.o <= n.hi);
        near = select(near, vec3<f32>(-BIG), inside);
        far = select(far, vec3<f32>(BIG), inside);
    }
    let tn = max(max(near.x, near.y), max(near.z, 0.0));
    let tf = min(min(far.x, far.y) * SLAB_SCALE, min(far.z * SLAB_SCALE, tmax));
    return select(-1.0, tn, tn <= tf);
}

// The distance a walk enters nodes up to: the closest hit so far, else tmax, NODE_SLACK past it
// (hit_node's entry into a node can lie an ulp or two beyond a hit inside it).
fn node_limit(tmax: f32, best: MeshHit) -> f32 {
    return select(tmax, best.t, best.tri != NO_PRIM) * NODE_SLACK;
}

// Ties at equal distance go to the lower face index: the answer never depends on traversal order.
fn better(t: f32, prim: u32, tmax: f32, best: MeshHit) -> bool {
    return t > 0.0 && t < tmax && (best.tri == NO_PRIM || t < best.t || (t == best.t && prim < best.prim));
}

fn test_leaf(r: MeshRay, n: BvhNode, tmax: f32, any_hit: bool, best: ptr<function, MeshHit>) -> bool {
    let first = n.packed >> LEAF_COUNT_BITS;
    let end = first + (n.packed & LEAF_COUNT_MASK);
    for (var i = first; i < end; i++) {
        let tr = bvh_tri(i);
        let lim = select(tmax, (*best).t, (*best).tri != NO_PRIM);
        let h = hit_triangle(r, tr.v0, tr.v1, tr.v2, lim);
        if (better(h.x, tr.prim, tmax, *best)) {
            *best = MeshHit(h.x, h.y, h.z, i, tr.prim);
            if (any_hit) {
                return true;
            }
        }
    }
    return false;
}

// Closest (or with any_hit, any) hit with 0 < t < tmax. d need not be unit length for boxes;
// bounding spheres need a unit d.
fn mesh_intersect(o: vec3<f32>, d: vec3<f32>, tmax: f32, any_hit: bool) -> MeshHit {
    var best = MeshHit(tmax, 0.0, 0.0, NO_PRIM, NO_PRIM);
    if (!HAS_MESH) {
        return best;
    }
    if (MESH_HARDWARE) {
        return mesh_intersect_hardware(o, d, tmax, any_hit);
    }
    let r = mesh_ray(o, d);
    if (MESH_SUBGROUP) {
        return mesh_intersect_subgroup(r, tmax, any_hit);
    }
    if (MESH_WIDE) {
        return mesh_intersect_wide(r, tmax, any_hit);
    }
    if (MESH_STACKLESS) {
        let end = bvh_node(0).escape;
        var i = 0u;
        while (i < end) {
            let n = bvh_node(i);
            if (hit_node(r, n, node_limit(tmax, best)) < 0.0) {
                i = n.escape;
            } else if ((n.packed & LEAF_COUNT_MASK) != 0u) {
                if (test_leaf(r, n, tmax, any_hit, &best)) {
                    return best;
                }
                i = n.escape;
            } else {
                i = i + 1u;
            }
        }
        return best;
    }
    if (hit_node(r, bvh_node(0), node_limit(tmax, best)) < 0.0) {
        return best;
    }
    // Far children still to visit, in this invocation's slice of the workgroup stack.
    let base = (mesh_lane % STACK_LANES) * STACK_SIZE;
    var sp = 0u;
    var i = 0u;
    // The node being visited is carried from its parent's bounds test, not loaded again.
    var n = bvh_node(0);
    loop {
        var next = NO_PRIM;
        if ((n.packed & LEAF_COUNT_MASK) != 0u) {
            if (test_leaf(r, n, tmax, any_hit, &best)) {
                return best;
            }
        } else {
            let lim = node_limit(tmax, best);
            let l = i + 1u;
            let rr = n.packed >> LEAF_COUNT_BITS;
            let nl = bvh_node(l);
            let nr = bvh_node(rr);
            let tl = hit_node(r, nl, lim);
            let tr = hit_node(r, nr, lim);
            if (tl >= 0.0 && tr >= 0.0) {
                let near_right = tr < tl;
                if (near_right) {
                    next = rr;
                    n = nr;
                } else {
                    next = l;
                    n = nl;
                }
                mesh_stack[base + sp] = select(rr, l, near_right);
                sp++;
            } else if (tl >= 0.0) {
                next = l;
                n = nl;
            } else if (tr >= 0.0) {
                next = rr;
                n = nr;
            }
        }
        if (next == NO_PRIM) {
            // Pop, skipping nodes that start strictly beyond the closest hit (ties are kept):
            // their bounds are tested again rather than stored, which keeps the stack small.
            loop {
                if (sp == 0u) {
                    return best;
                }
                sp--;
                let k = mesh_stack[base + sp];
                n = bvh_node(k);
                if (best.tri == NO_PRIM || hit_node(r, n, best.t * NODE_SLACK) >= 0.0) {
                    next = k;
                    break;
                }
            }
        }
        i = next;
    }
    return best;
}

// Geometric unit normal of a triangle (v0, v1, v2 counter-clockwise seen from outside).
fn tri_normal(tr: Tri) -> vec3<f32> {
    return normalize(cross(tr.v1 - tr.v0, tr.v2 - tr.v0));
}
