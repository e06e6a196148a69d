// Reprojection's scatter without 64-bit atomics, 1 of 2 (reproject_scatter does both in one
// pass where the device has them): every pixel of the last frame projects its recorded surface
// through this frame's camera and keeps the nearest depth at the pixel it lands on (a z-buffer
// by atomicMax of the inverted depth, so the order the sources run in does not matter).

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
        if (landing_of(s, &q, &bits)) {
            atomicMax(&landing[2u * q + 1u], bits);
        }
    }
}
