// Primary pass: one invocation per scheduled work unit (the foveal blocks, this frame's block
// of every cycle group, and with reprojection the holes it left), tracing the unit's pixels in
// turn. A pixel that queued no secondary ray (every pixel at depth 0) gets its display-ready
// colour here (a degraded peripheral sample in the compact target); otherwise the local colour starts the pixel's accumulator and the resolve pass
// finishes it.

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>,
        @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    mesh_lane = lid;
    var u: WorkUnit;
    if (!scheduled_unit(linear_id(wid, nwg, lid), &u)) {
        return;
    }
    for (var k = 0u; k < block_pixels(); k++) {
        if (MESH_PACKET && HAS_MESH && k % PACKET_RAYS == 0u) {
            packet_pixels(u, k);
        }
        var px: vec2<u32>;
        if (!unit_pixel(u, k, &px)) {
            continue;
        }
        let i = pixel_index(px);
        queued_ray = false;
        if (MESH_PACKET && HAS_MESH) {
            packet_slot = k % PACKET_RAYS;
        }
        let c = trace(frame.eye.xyz, camera_ray(px), vec3<f32>(1.0), 0u, i);
        if (MAX_DEPTH == 0u) {
            store_colour(u, k, i, encode(c));
        } else if (!queued_ray) {
            // Nothing will add to this pixel (most pixels of a Whitted frame): finish it here,
            // through the fixed point so it is byte for byte what resolve would write.
            store_colour(u, k, i, encode(through_fixed(c)));
            accum_mark_resolved(i);
        } else {
            accum_start(i, c);
        }
        last_refresh[i] = frame.frame;
        if (frame.reproject != 0u) {
            surface[i] = primary_surface;
        }
    }
}

// With packets (Traversal::Packet): the camera rays of the unit's pixels k0 .. k0 + 3 walk the
// mesh together (neighbours in a block's row, or in the hole list); closest_hit takes each
// pixel's hit from packet_hits.
fn packet_pixels(u: WorkUnit, k0: u32) {
    var rays: array<MeshRay, 4>;
    var used = vec4<bool>(false);
    for (var j = 0u; j < PACKET_RAYS; j++) {
        var px: vec2<u32>;
        if (k0 + j < block_pixels() && unit_pixel(u, k0 + j, &px)) {
            rays[j] = mesh_ray(frame.eye.xyz, camera_ray(px));
            used[j] = true;
        }
    }
    packet_hits = mesh_intersect_packet(&rays, vec4<f32>(BIG), used);
}
