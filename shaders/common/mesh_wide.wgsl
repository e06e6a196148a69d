// The 4-wide BVH (Traversal::Wide, crates/rrm-core/src/bvh/wide.rs): the SAH tree collapsed to
// up to four children a node, their boxes quantised to 8 bits per axis against the node's origin
// and per-axis power-of-two scales (Ylitie, Karras and Laine 2017). A node is two 32-byte slots
// of the node bindings (mesh.wgsl's BvhNode), so a split mesh is addressed as the BVH2 is: slot
// 0 is the root's exact box (a BvhNode), slot 1 unused, node k slots 2k + 2 and 2k + 3.
// Ordered like the stack walk: nearest child first, and the same closest hit.

override MESH_WIDE: bool = false;

struct WideNode {
    origin: vec3<f32>,
    scale: vec3<f32>,    // 2^(e - 127) from the biased exponent e, or 0 for e = 0 (a flat axis)
    count: u32,          // children, 1..=4, in slots 0..count
    internal: u32,       // bit c: child c is a wide node (else a leaf: first triangle << 4 | count)
    qlo: vec3<u32>,      // per axis, byte c: child c's min in steps of scale above origin
    qhi: vec3<u32>,
    child: vec4<u32>,
}

// The slots' fields as WideNodeGpu lays them out (tests/shaders.rs checks the offsets).
fn wide_node(k: u32) -> WideNode {
    let a = bvh_node(2u * k + 2u);
    let b = bvh_node(2u * k + 3u);
    let m = a.escape;
    let e = (vec3<u32>(m, m >> 8u, m >> 16u) & vec3<u32>(255u)) << vec3<u32>(23u);
    return WideNode(
        a.lo,
        bitcast<vec3<f32>>(e),
        (m >> 24u) & 7u,
        m >> 28u,
        bitcast<vec3<u32>>(a.hi),
        bitcast<vec3<u32>>(b.lo),
        vec4<u32>(a.packed, b.escape, bitcast<vec2<u32>>(b.hi.xy)),
    );
}

// The four bytes of a word, as floats.
fn wide_bytes(w: u32) -> vec4<f32> {
    return vec4<f32>((vec4<u32>(w) >> vec4<u32>(0u, 8u, 16u, 24u)) & vec4<u32>(255u));
}

struct Slabs {
    near: vec4<f32>,
    far: vec4<f32>,
}

// One axis of hit_node's slab test for the four children side by side. origin + q * scale is
// the bound wide.rs made conservative (the product is exact, so a fused multiply-add rounds the
// same).
fn wide_slab(o: f32, inv: f32, par: bool, origin: f32, scale: f32, qlo: u32, qhi: u32) -> Slabs {
    let lo = origin + wide_bytes(qlo) * scale;
    let hi = origin + wide_bytes(qhi) * scale;
    let t0 = (lo - o) * inv;
    let t1 = (hi - o) * inv;
    var s = Slabs(min(t0, t1), max(t0, t1));
    if (par) {
        let inside = (vec4<f32>(o) >= lo) & (vec4<f32>(o) <= hi);
        s.near = select(s.near, vec4<f32>(-BIG), inside);
        s.far = select(s.far, vec4<f32>(BIG), inside);
    }
    return s;
}

// Entry distances of the children in `mask` within [0, tmax], -1 for the others: hit_node's
// test, step for step, on the decoded boxes.
fn wide_children(r: MeshRay, w: WideNode, mask: u32, tmax: f32) -> vec4<f32> {
    let x = wide_slab(r.o.x, r.inv.x, r.par.x, w.origin.x, w.scale.x, w.qlo.x, w.qhi.x);
    let y = wide_slab(r.o.y, r.inv.y, r.par.y, w.origin.y, w.scale.y, w.qlo.y, w.qhi.y);
    let z = wide_slab(r.o.z, r.inv.z, r.par.z, w.origin.z, w.scale.z, w.qlo.z, w.qhi.z);
    let tn = max(max(x.near, y.near), max(z.near, vec4<f32>(0.0)));
    let tf = min(min(x.far, y.far) * SLAB_SCALE, min(z.far * SLAB_SCALE, vec4<f32>(tmax)));
    let slot = vec4<u32>(1u, 2u, 4u, 8u);
    let want = (vec4<u32>(mask) & slot) != vec4<u32>(0u);
    return select(vec4<f32>(-1.0), tn, want & (tn <= tf));
}

fn wide_mask(live: vec4<bool>) -> u32 {
    let bits = select(vec4<u32>(0u), vec4<u32>(1u, 2u, 4u, 8u), live);
    return bits.x | bits.y | bits.z | bits.w;
}

fn mesh_intersect_wide(r: MeshRay, tmax: f32, any_hit: bool) -> MeshHit {
    var best = MeshHit(tmax, 0.0, 0.0, NO_PRIM, NO_PRIM);
    // A ray that misses the mesh costs one exact box, as in the stack walk.
    if (hit_node(r, bvh_node(0u), node_limit(tmax, best)) < 0.0) {
        return best;
    }
    // Each stack entry is a node whose other children wait, with the mask of those children
    // (node << WIDE_MASK_BITS | mask): one entry per level, so STACK_SIZE bounds it as it does
    // the stack walk's. Popped children are tested again (with the closest hit so far) rather
    // than their distances stored: the stack stays one word an entry.
    let base = (mesh_lane % STACK_LANES) * STACK_SIZE;
    var sp = 0u;
    var k = 0u;
    var w = wide_node(0u);
    // The children's entry distances, -1 once visited or missed.
    var t = wide_children(r, w, (1u << w.count) - 1u, node_limit(tmax, best));
    loop {
        let lim = node_limit(tmax, best);
        // A child entered beyond the closest hit is culled (ties kept), as a fresh test would.
        let live = (t >= vec4<f32>(0.0)) & (t <= vec4<f32>(lim));
        if (!any(live)) {
            if (sp == 0u) {
                return best;
            }
            sp--;
            let e = mesh_stack[base + sp];
            k = e >> WIDE_MASK_BITS;
            w = wide_node(k);
            t = wide_children(r, w, e & ((1u << WIDE_MASK_BITS) - 1u), lim);
            continue;
        }
        // The nearest live child, the lowest slot among equals; selects, not a run-time index.
        let top = max(max(t.x, t.y), max(t.z, t.w));
        let tt = select(vec4<f32>(top), t, live);
        let near = min(min(tt.x, tt.y), min(tt.z, tt.w));
        let at = live & (tt == vec4<f32>(near));
        let c = select(select(select(3u, 2u, at.z), 1u, at.y), 0u, at.x);
        let ch = select(select(select(w.child.w, w.child.z, c == 2u), w.child.y, c == 1u), w.child.x, c == 0u);
        t = select(t, vec4<f32>(-1.0), vec4<u32>(0u, 1u, 2u, 3u) == vec4<u32>(c));
        if (((w.internal >> c) & 1u) == 0u) {
            // A leaf: its triangles now, then this node's next child.
            let leaf = BvhNode(vec3<f32>(0.0), 0u, vec3<f32>(0.0), ch);
            if (test_leaf(r, leaf, tmax, any_hit, &best)) {
                return best;
            }
            continue;
        }
        let rest = wide_mask(live & (t >= vec4<f32>(0.0)));
        if (rest != 0u) {
            mesh_stack[base + sp] = (k << WIDE_MASK_BITS) | rest;
            sp++;
        }
        k = ch;
        w = wide_node(k);
        t = wide_children(r, w, (1u << w.count) - 1u, lim);
    }
    return best;
}
