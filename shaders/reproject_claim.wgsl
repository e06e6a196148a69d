// Reprojection's scatter without 64-bit atomics, 2 of 2: the sources whose depth won a pixel
// claim it; among equal depths the highest source index wins (atomicMax), so the result never
// depends on the order of execution.

@group(3) @binding(3) var<storage, read_write> landing: array<atomic<u32>>;

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>,
        @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let first = span_start(wid, nwg, lid);
    let n = pixel_count();
    for (var k = 0u; k < REPROJECT_SPAN; k++) {
        let s = first + k;
        if (s >= n) {
            return;
        }
        var q: u32;
        var bits: u32;
        if (landing_of(s, &q, &bits) && atomicLoad(&landing[2u * q + 1u]) == bits) {
            atomicMax(&landing[2u * q], s + 1u);
        }
    }
}
