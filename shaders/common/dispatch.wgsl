// The invocation index of a 2-D dispatch, shared by every pass (the host sizes dispatches with
// gpu::dispatch::dims; WG and SPREAD come from the Rust prelude).
//
// Workgroups take the work interleaved: consecutive workgroup indices get every SPREAD-th slice
// of it. A driver that hands each CPU thread a contiguous range of workgroups (lavapipe) then
// still gives every thread the same mix of costly and cheap units: without this, the foveal
// units (first in the order, and often on the most expensive geometry) all went to one thread
// and the other sat idle. The host pads every dispatch to a multiple of SPREAD workgroups.

fn linear_id(wid: vec3<u32>, nwg: vec3<u32>, lid: u32) -> u32 {
    let w = wid.y * nwg.x + wid.x;
    let per = nwg.x * nwg.y / SPREAD;
    return ((w % SPREAD) * per + w / SPREAD) * WG + lid;
}
