// Reprojection's scatter in one pass, where the device has 64-bit atomic max
// (SHADER_INT64_ATOMIC_MIN_MAX): every pixel of the last frame lands with its inverted depth in
// the high word and 1 + its index in the low word, so one atomicMax keeps the nearest depth and,
// among equal depths, the highest source: what reproject_depth then reproject_claim give.

@group(3) @binding(3) var<storage, read_write> landing: array<atomic<u64>>;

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
            atomicMax(&landing[q], (u64(bits) << 32u) | u64(s + 1u));
        }
    }
}
