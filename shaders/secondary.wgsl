// Secondary pass for one level: exactly one invocation per queued ray (indirect dispatch sized by
// the previous pass), adding its colour into the pixel's accumulator and queueing its children.

@compute @workgroup_size(WG)
fn main(@builtin(global_invocation_id) gid: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    mesh_lane = lid;
    let level = pass_info.level;
    let n = min(atomicLoad(&control.count[level]), frame.queue_capacity);
    if (gid.x >= n) {
        return;
    }
    let r = ray_in[gid.x];
    let c = trace(vec3<f32>(r.ox, r.oy, r.oz), vec3<f32>(r.dx, r.dy, r.dz),
                  vec3<f32>(r.wr, r.wg, r.wb), level, r.pixel);
    accum_add(r.pixel, c);
}
