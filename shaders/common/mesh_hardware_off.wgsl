// Passes built without ray queries (the scene asks for a WGSL traversal, or the device has
// none): the hardware path compiles out. mesh_hardware.wgsl is the real one.

const MESH_HARDWARE: bool = false;

fn mesh_intersect_hardware(o: vec3<f32>, d: vec3<f32>, tmax: f32, any_hit: bool) -> MeshHit {
    return MeshHit(tmax, 0.0, 0.0, NO_PRIM, NO_PRIM);
}
