// Resolve pass: turns the accumulators of exactly the pixels refreshed this frame into
// display-ready RGBA8 in the persistent buffer, skipping those the primary pass finished.
// Never a full-screen pass.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>,
        @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    var u: WorkUnit;
    if (!scheduled_unit(linear_id(wid, nwg, lid), &u)) {
        return;
    }
    for (var k = 0u; k < block_pixels(); k++) {
        var px: vec2<u32>;
        var c: vec3<f32>;
        if (!unit_pixel(u, k, &px)) {
            continue;
        }
        let i = pixel_index(px);
        if (accum_take(i, &c)) {
            store_colour(u, k, i, encode(c));
        }
    }
}
