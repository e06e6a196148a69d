// What any reprojection pays at least (DebugOptions::reproject_copy, python -m
// rrm.bench_reproject): every pixel this frame does not trace moves its colour, age and surface
// into this frame's target, from where it was, with no search and no holes. Its frames equal
// plain RRM's; its cost is the floor of moving RRM's per-pixel state on this device.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>,
        @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let first = span_start(wid, nwg, lid);
    let n = pixel_count();
    if (first >= n) {
        return;
    }
    var p = pixel_at(first);
    for (var k = 0u; k < REPROJECT_SPAN; k++) {
        let i = first + k;
        if (i >= n) {
            return;
        }
        let px = p;
        next_in_row(&p);
        if (traced_now(px)) {
            continue;
        }
        pixels[i] = prev_pixels[i];
        last_refresh[i] = prev_last[i];
        surface[i] = prev_surface[i];
    }
}
