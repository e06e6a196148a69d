// Packets in one invocation (Traversal::Packet and Interval): PACKET_RAYS = 4 coherent rays
// walk the BVH2 as one, an invocation's rays side by side in the four components of a vec4
// (Wald et al. 2001; the packet of a work unit). A node is entered when any ray of the packet enters it, with one
// stack for the packet: each node and triangle is loaded once for four rays, and the walk's
// bookkeeping is paid once for them. On lavapipe, where every load at a per-invocation address
// is a scalar loop over the SIMD lanes and every branch is masked, those were most of a ray's
// cost. Each ray either keeps the single-ray walk's decisions for itself (it is in a subtree only
// if it entered it, culled beyond its own closest hit, ties kept) or, with the packet's interval,
// visits a superset of its own nodes and tests its triangles alone: the hits are the stack's.

override MESH_PACKET: bool = false;
// The primary pass traces its pixels' shadow rays to the light in packets too (only where any
// triangle a shadow ray finds gives the same answer: Features::shadow_packets).
override MESH_SHADOW_PACKET: bool = false;
// Traversal::Interval: inner nodes are tested against the packet's interval (packet_span)
// instead of each ray's box, one test that enters or rejects a node for the whole packet; rays
// then test triangles of nodes their own boxes miss. On lavapipe that pays for rrm.trace's
// image rays and not for the renderer's packets, which straddle silhouettes (BENCHMARKS).
override MESH_PACKET_INTERVAL: bool = false;

// The renderer's primary pass traces a packet of its unit's next pixels first; closest_hit then
// takes each pixel's mesh hit from here (slot packet_slot, NO_PRIM when none waits).
var<private> packet_hits: array<MeshHit, 4>;
var<private> packet_slot: u32 = NO_PRIM;
// And the triangle each pixel's shadow ray found (NO_PRIM for none), which shadow_transmittance
// takes for slot shadow_slot.
var<private> shadow_hits: vec4<u32>;
var<private> shadow_slot: u32 = NO_PRIM;

// The packet's entry distances into a node's bounds (hit_node for each ray), -1 for rays that
// are not `live`.
fn packet_node(p: ptr<function, array<MeshRay, 4>>, n: BvhNode, lim: vec4<f32>, live: vec4<bool>) -> vec4<f32> {
    let t = vec4<f32>(
        hit_node((*p)[0], n, lim.x),
        hit_node((*p)[1], n, lim.y),
        hit_node((*p)[2], n, lim.z),
        hit_node((*p)[3], n, lim.w),
    );
    return select(vec4<f32>(-1.0), t, live);
}

// The packet's rays as intervals (Wald et al. 2001, Boulos et al. 2007): per axis, bounds of the
// used rays' origins and inverse directions, the axis mirrored where every direction is
// negative so that the inverse directions are positive. The bounds come from the very numbers
// hit_node computes with, so they bound what it computes: subtraction and multiplication round
// monotonically, and mirroring is exact (x - y = -((-x) - (-y)) in round-to-nearest).
struct PacketSpan {
    olo: vec3<f32>,
    ohi: vec3<f32>,
    ilo: vec3<f32>,
    ihi: vec3<f32>,
    neg: vec3<bool>,     // mirrored: every used ray's inv < 0 there
    axis: vec3<bool>,    // the signs agree (mixed, zero or NaN signs: the axis rejects nothing)
    on: bool,            // no used ray is parallel to an axis (hit_node's other branch)
}

fn span_add(s: ptr<function, PacketSpan>, r: MeshRay, used: bool, pos: ptr<function, vec3<bool>>) {
    if (used) {
        let neg = r.inv < vec3<f32>(0.0);
        *pos &= r.inv > vec3<f32>(0.0);
        (*s).neg &= neg;
        let o = select(r.o, -r.o, neg);
        (*s).olo = min((*s).olo, o);
        (*s).ohi = max((*s).ohi, o);
        (*s).ilo = min((*s).ilo, abs(r.inv));
        (*s).ihi = max((*s).ihi, abs(r.inv));
        (*s).on &= !r.any_par;
    }
}

fn packet_span(p: ptr<function, array<MeshRay, 4>>, used: vec4<bool>) -> PacketSpan {
    // Sentinels keep the bounds sound whatever the rays: min(BIG, x) <= x, max(-BIG, x) >= x.
    var s = PacketSpan(vec3<f32>(BIG), vec3<f32>(-BIG), vec3<f32>(BIG), vec3<f32>(0.0),
        vec3<bool>(true), vec3<bool>(false), true);
    var pos = vec3<bool>(true);
    span_add(&s, (*p)[0], used.x, &pos);
    span_add(&s, (*p)[1], used.y, &pos);
    span_add(&s, (*p)[2], used.z, &pos);
    span_add(&s, (*p)[3], used.w, &pos);
    s.axis = pos | s.neg;
    return s;
}

// A lower bound of the entry distance into node `n` of every ray of the span with a limit <=
// lim_hi, or -1 when none of them enters it (then hit_node misses for each). For each ray
// hit_node computes near = (lo - o) * inv and far = (hi - o) * inv on a mirrored axis's positive
// inv; the lowest near of the span is (lo - ohi) times ilo or ihi by its sign, the highest far
// likewise. Only a comparison that holds rejects, so a NaN anywhere rejects nothing.
fn span_entry(s: PacketSpan, n: BvhNode, lim_hi: f32) -> f32 {
    // hit_node's min and max take the slabs in either order, so an inverted box is entered too.
    let l = min(n.lo, n.hi);
    let h = max(n.lo, n.hi);
    let lo = select(l, -h, s.neg);
    let hi = select(h, -l, s.neg);
    let a = lo - s.ohi;
    let b = hi - s.olo;
    let near = a * select(s.ihi, s.ilo, a >= vec3<f32>(0.0));
    let far = b * select(s.ilo, s.ihi, b >= vec3<f32>(0.0));
    let nl = select(vec3<f32>(0.0), near, s.axis);
    let fh = select(vec3<f32>(lim_hi), far * SLAB_SCALE, s.axis);
    let tn = max(max(nl.x, nl.y), max(nl.z, 0.0));
    let tf = min(min(fh.x, fh.y), min(fh.z, lim_hi));
    return select(tn, -1.0, tn > tf);
}

// Which of the `live` rays enter node `n`, and from where. With the packet's interval the
// packet enters as one: every live ray goes where the span enters, from the span's entry. A ray
// in a node its own box test misses only tests triangles it cannot hit, each ray's triangles
// are tested on its own, and the closest hit with the lower face on ties does not depend on
// which nodes were visited beyond the ray's own: the hits stay the single-ray walk's. Without
// it, or where the interval does not apply (spheres have no slabs; a parallel axis takes
// hit_node's other branch), each ray's own box test decides.
fn packet_enter(p: ptr<function, array<MeshRay, 4>>, s: PacketSpan, n: BvhNode, lim: vec4<f32>, live: vec4<bool>) -> vec4<f32> {
    if (MESH_PACKET_INTERVAL) {
        if (!MESH_SPHERES && s.on) {
            let l = select(vec4<f32>(-BIG), lim, live);
            let t = span_entry(s, n, max(max(l.x, l.y), max(l.z, l.w)));
            return select(vec4<f32>(-1.0), vec4<f32>(t), live);
        }
    }
    return packet_node(p, n, lim, live);
}

// One ray of the packet against triangle `i` (test_leaf's step).
fn packet_tri(r: MeshRay, tr: Tri, i: u32, tmax: f32, best: ptr<function, MeshHit>) {
    let lim = select(tmax, (*best).t, (*best).tri != NO_PRIM);
    let h = hit_triangle(r, tr.v0, tr.v1, tr.v2, lim);
    if (better(h.x, tr.prim, tmax, *best)) {
        *best = MeshHit(h.x, h.y, h.z, i, tr.prim);
    }
}

fn packet_mask(live: vec4<bool>) -> u32 {
    let bits = select(vec4<u32>(0u), vec4<u32>(1u, 2u, 4u, 8u), live);
    return bits.x | bits.y | bits.z | bits.w;
}

fn packet_count(b: vec4<bool>) -> u32 {
    return dot(select(vec4<u32>(0u), vec4<u32>(1u), b), vec4<u32>(1u));
}

// The rays still looking: all of them for closest hits; with any_hit, those without a hit yet.
fn packet_open(b0: MeshHit, b1: MeshHit, b2: MeshHit, b3: MeshHit, any_hit: bool) -> vec4<bool> {
    let tri = vec4<u32>(b0.tri, b1.tri, b2.tri, b3.tri);
    return !vec4<bool>(any_hit) | (tri == vec4<u32>(NO_PRIM));
}

// Closest (or with any_hit, any) hits of the `used` rays of a packet, each with 0 < t < tmax. A
// ray with any_hit stops at its first hit, as mesh_intersect's does; which hit that is may
// differ from the single-ray walk's (the packet's order of visits is not the ray's own).
fn mesh_intersect_packet(rays: ptr<function, array<MeshRay, 4>>, tmax: vec4<f32>, used: vec4<bool>, any_hit: bool) -> array<MeshHit, 4> {
    // Each ray's closest hit so far (four variables: naga 30 cannot pass a pointer to an
    // element of a local array through nested blocks).
    var b0 = MeshHit(tmax.x, 0.0, 0.0, NO_PRIM, NO_PRIM);
    var b1 = MeshHit(tmax.y, 0.0, 0.0, NO_PRIM, NO_PRIM);
    var b2 = MeshHit(tmax.z, 0.0, 0.0, NO_PRIM, NO_PRIM);
    var b3 = MeshHit(tmax.w, 0.0, 0.0, NO_PRIM, NO_PRIM);
    var n = bvh_node(0u);
    // Each ray's node_limit, updated where it can change: after a leaf.
    var lim = packet_limits(b0, b1, b2, b3, tmax);
    // Which rays are in the node being visited.
    var live = used & (packet_node(rays, n, lim, used) >= vec4<f32>(0.0));
    if (!any(live)) {
        return array<MeshHit, 4>(b0, b1, b2, b3);
    }
    // Built only where it is used, rather than left for the driver to find dead.
    var span: PacketSpan;
    if (MESH_PACKET_INTERVAL) {
        span = packet_span(rays, used);
    }
    // Stack entries are node << PACKET_MASK_BITS | the mask of the packet's rays in it.
    let base = (mesh_lane % STACK_LANES) * STACK_SIZE;
    var sp = 0u;
    var i = 0u;
    loop {
        var next = NO_PRIM;
        if ((n.packed & LEAF_COUNT_MASK) != 0u) {
            let first = n.packed >> LEAF_COUNT_BITS;
            let end = first + (n.packed & LEAF_COUNT_MASK);
            for (var j = first; j < end; j++) {
                let tr = bvh_tri(j);
                let on = live & packet_open(b0, b1, b2, b3, any_hit);
                if (on.x) {
                    packet_tri((*rays)[0], tr, j, tmax.x, &b0);
                }
                if (on.y) {
                    packet_tri((*rays)[1], tr, j, tmax.y, &b1);
                }
                if (on.z) {
                    packet_tri((*rays)[2], tr, j, tmax.z, &b2);
                }
                if (on.w) {
                    packet_tri((*rays)[3], tr, j, tmax.w, &b3);
                }
            }
            if (any_hit && !any(used & packet_open(b0, b1, b2, b3, true))) {
                return array<MeshHit, 4>(b0, b1, b2, b3);
            }
            lim = packet_limits(b0, b1, b2, b3, tmax);
        } else {
            live &= packet_open(b0, b1, b2, b3, any_hit);
            let l = i + 1u;
            let rr = n.packed >> LEAF_COUNT_BITS;
            let nl = bvh_node(l);
            let nr = bvh_node(rr);
            let tl = packet_enter(rays, span, nl, lim, live);
            let tr = packet_enter(rays, span, nr, lim, live);
            let hl = tl >= vec4<f32>(0.0);
            let hr = tr >= vec4<f32>(0.0);
            if (any(hl) && any(hr)) {
                // The nearer child first for most of the rays that enter both.
                let both = hl & hr;
                let right_first = packet_count(both & (tr < tl)) * 2u > packet_count(both);
                if (right_first) {
                    next = rr;
                    n = nr;
                    live = hr;
                    mesh_stack[base + sp] = (l << PACKET_MASK_BITS) | packet_mask(hl);
                } else {
                    next = l;
                    n = nl;
                    live = hl;
                    mesh_stack[base + sp] = (rr << PACKET_MASK_BITS) | packet_mask(hr);
                }
                sp++;
            } else if (any(hl)) {
                next = l;
                n = nl;
                live = hl;
            } else if (any(hr)) {
                next = rr;
                n = nr;
                live = hr;
            }
        }
        if (next == NO_PRIM) {
            // Pop until a node some ray still enters: a ray is in it if it was when the node
            // was pushed and the node does not start beyond its closest hit (ties kept).
            loop {
                if (sp == 0u) {
                    return array<MeshHit, 4>(b0, b1, b2, b3);
                }
                sp--;
                let e = mesh_stack[base + sp];
                let k = e >> PACKET_MASK_BITS;
                n = bvh_node(k);
                let pushed = ((vec4<u32>(e) & vec4<u32>(1u, 2u, 4u, 8u)) != vec4<u32>(0u))
                    & packet_open(b0, b1, b2, b3, any_hit);
                live = pushed & (packet_enter(rays, span, n, lim, pushed) >= vec4<f32>(0.0));
                if (any(live)) {
                    next = k;
                    break;
                }
            }
        }
        i = next;
    }
    return array<MeshHit, 4>(b0, b1, b2, b3);
}

// Each ray's node_limit: its closest hit so far, else its tmax, NODE_SLACK past it.
fn packet_limits(b0: MeshHit, b1: MeshHit, b2: MeshHit, b3: MeshHit, tmax: vec4<f32>) -> vec4<f32> {
    let t = vec4<f32>(b0.t, b1.t, b2.t, b3.t);
    let tri = vec4<u32>(b0.tri, b1.tri, b2.tri, b3.tri);
    return select(tmax, t, tri != vec4<u32>(NO_PRIM)) * NODE_SLACK;
}
