// The subgroup's packet walk (Traversal::Subgroup): the lanes of a subgroup walk the BVH2
// together, one node at a time for all of them (Wald et al. 2001, on a subgroup). A node is
// entered when any lane's ray hits it; the stack and the node index are the same in every lane,
// so each node and triangle is loaded once per subgroup at a uniform address (on lavapipe a
// load at a per-lane address is a scalar loop over the lanes). Its votes are such loops too
// there, which is why the packets in one invocation (mesh_packet.wgsl) beat it on lavapipe.
// Each lane keeps the single-ray walk's decisions for its own ray (it is in a subtree only if
// its ray entered it, culled beyond its own closest hit, ties kept), so the hits are the stack
// walk's. Needs wgpu's SUBGROUP feature; mesh_subgroup_off.wgsl stands in without it.

const MESH_SUBGROUP: bool = true;

// Bit k of a lane's 64-bit mask `m`: whether the lane is in stack entry k.
fn subgroup_bit(m: vec2<u32>, k: u32) -> bool {
    let w = select(m.x, m.y, k >= 32u);
    return ((w >> (k & 31u)) & 1u) != 0u;
}

fn subgroup_set(m: vec2<u32>, k: u32, on: bool) -> vec2<u32> {
    let bit = select(0u, 1u << (k & 31u), on);
    let keep = ~(1u << (k & 31u));
    return select(vec2<u32>((m.x & keep) | bit, m.y), vec2<u32>(m.x, (m.y & keep) | bit), k >= 32u);
}

fn mesh_intersect_subgroup(r: MeshRay, tmax: f32, any_hit: bool) -> MeshHit {
    var best = MeshHit(tmax, 0.0, 0.0, NO_PRIM, NO_PRIM);
    var n = bvh_node(0u);
    // Whether this lane's ray is in the node being visited.
    var live = hit_node(r, n, node_limit(tmax, best)) >= 0.0;
    if (!subgroupAny(live)) {
        return best;
    }
    // The stack of the subgroup's first lane serves the whole subgroup: its entries are the
    // same in every lane, and other subgroups' first lanes are other lanes.
    let base = subgroupBroadcastFirst(mesh_lane % STACK_LANES) * STACK_SIZE;
    var sp = 0u;
    var in_entry = vec2<u32>(0u);
    var i = 0u;
    loop {
        var next = NO_PRIM;
        if ((n.packed & LEAF_COUNT_MASK) != 0u) {
            if (live && test_leaf(r, n, tmax, any_hit, &best)) {
                live = false;
            }
            // An any-hit ray is done at its first hit; the packet at its last lane's.
            if (any_hit && subgroupAll(best.tri != NO_PRIM)) {
                return best;
            }
        } else {
            let lim = node_limit(tmax, best);
            let l = i + 1u;
            let rr = n.packed >> LEAF_COUNT_BITS;
            let nl = bvh_node(l);
            let nr = bvh_node(rr);
            let tl = select(-1.0, hit_node(r, nl, lim), live);
            let tr = select(-1.0, hit_node(r, nr, lim), live);
            let hl = tl >= 0.0;
            let hr = tr >= 0.0;
            // One reduction for the step (each is a loop over the lanes on lavapipe): the
            // lanes entering the left child, the right one, both, and both with the right
            // one nearer, one byte each (a subgroup has at most 128 lanes).
            let near_right = hl && hr && tr < tl;
            let c = subgroupAdd(select(0u, 1u, hl) | select(0u, 0x100u, hr)
                | select(0u, 0x10000u, hl && hr) | select(0u, 0x1000000u, near_right));
            let any_l = (c & 0xFFu) != 0u;
            let any_r = (c & 0xFF00u) != 0u;
            if (any_l && any_r) {
                // The nearer child first for most of the lanes whose rays enter both.
                let right_first = (c >> 24u) * 2u > ((c >> 16u) & 0xFFu);
                if (right_first) {
                    next = rr;
                    n = nr;
                } else {
                    next = l;
                    n = nl;
                }
                mesh_stack[base + sp] = select(rr, l, right_first);
                in_entry = subgroup_set(in_entry, sp, select(hr, hl, right_first));
                sp++;
                live = select(hl, hr, right_first);
            } else if (any_l) {
                next = l;
                n = nl;
                live = hl;
            } else if (any_r) {
                next = rr;
                n = nr;
                live = hr;
            }
        }
        if (next == NO_PRIM) {
            // Pop until a node that some lane's ray still enters: a lane is in it if it was
            // when the node was pushed and the node does not start beyond its closest hit.
            loop {
                if (sp == 0u) {
                    return best;
                }
                sp--;
                let k = mesh_stack[base + sp];
                n = bvh_node(k);
                let done = any_hit && best.tri != NO_PRIM;
                live = subgroup_bit(in_entry, sp) && !done
                    && (best.tri == NO_PRIM || hit_node(r, n, best.t * NODE_SLACK) >= 0.0);
                if (subgroupAny(live)) {
                    next = k;
                    break;
                }
            }
        }
        i = next;
    }
    return best;
}
