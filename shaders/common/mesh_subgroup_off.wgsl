// Passes built without the subgroups' packet walk (another walk, or a device without subgroup
// operations): it compiles out. mesh_subgroup.wgsl is the real one.

const MESH_SUBGROUP: bool = false;

fn mesh_intersect_subgroup(r: MeshRay, tmax: f32, any_hit: bool) -> MeshHit {
    return MeshHit(tmax, 0.0, 0.0, NO_PRIM, NO_PRIM);
}
