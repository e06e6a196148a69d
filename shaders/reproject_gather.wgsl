// Reprojection's last pass, after the scatter: every pixel this frame does not trace takes the
// colour, age and surface of the source that claimed it. One that nothing landed on is either a
// gap where a surface spread out (both neighbours on a line got that surface: it takes the
// first one's colour, and records no surface of its own) or a disocclusion or the screen edge:
// those join the hole list, which the primary pass traces this frame.
// (Its counters, holes and scores are added once per span: common/reproject.wgsl.)

@group(3) @binding(3) var<storage, read_write> landing: array<u32>;

// What landed on a pixel: 1 + the source that won it (0: none), and its depth.
struct Landed {
    src: u32,
    depth: f32,
}

const NOTHING = Landed(0u, 0.0);

fn landed(j: u32) -> Landed {
    return Landed(landing[2u * j], bitcast<f32>(~landing[2u * j + 1u]));
}

// What landed on the pixel at a, NOTHING off the image.
fn neighbour(a: vec2<i32>) -> Landed {
    if (any(a < vec2<i32>(0)) || any(a >= vec2<i32>(frame.size))) {
        return NOTHING;
    }
    return landed(pixel_index(vec2<u32>(a)));
}

// Whether a gap between opposite neighbours a and b is one surface spread out: both got a
// source, at depths within GAP_DEPTH_REL.
fn bridges(a: Landed, b: Landed) -> bool {
    let near = min(a.depth, b.depth);
    return a.src != 0u && b.src != 0u && abs(a.depth - b.depth) <= GAP_DEPTH_REL * near;
}

// The source a gap at p takes: the first (left, then above) of two opposite neighbours that
// bridge it; 0 for a hole. Its left and right neighbours come from the span's walk, which reads
// each pixel's landing once: reading them here cost the gather as much as the rest of it.
fn gap_source(p: vec2<u32>, left: Landed, right: Landed) -> u32 {
    if (bridges(left, right)) {
        return left.src;
    }
    let c = vec2<i32>(p);
    let above = neighbour(c - vec2<i32>(0, 1));
    if (bridges(above, neighbour(c + vec2<i32>(0, 1)))) {
        return above.src;
    }
    return 0u;
}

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
    // What landed on the pixel before this one in its row (NOTHING at a row's start), and on
    // this one.
    var before = NOTHING;
    if (p.x > 0u) {
        before = landed(first - 1u);
    }
    var here = landed(first);
    var acc = Score(0u, 0u);
    var filled = 0u;
    // The span's holes, bit k for pixel first + k: a private array indexed per lane would live
    // in scratch memory on CPU backends.
    var found = 0u;
    for (var k = 0u; k < REPROJECT_SPAN; k++) {
        let i = first + k;
        if (i >= n) {
            break;
        }
        let px = p;
        let left = before;
        let src = here.src;
        // The next pixel in memory: this one's right neighbour, or the next row's first.
        var next = NOTHING;
        if (i + 1u < n) {
            next = landed(i + 1u);
        }
        var right = NOTHING;
        if (next_in_row(&p)) {
            right = next;
            before = here;
        } else {
            before = NOTHING;
        }
        here = next;
        if (traced_now(px)) {
            continue;
        }
        if (src != 0u) {
            pixels[i] = prev_pixels[src - 1u];
            last_refresh[i] = prev_last[src - 1u];
            surface[i] = prev_surface[src - 1u];
            if (frame.scored != 0u) {
                let origin = vec2<i32>(pixel_at(src - 1u));
                let d = abs(vec2<i32>(px) - origin);
                score(px, min(u32(max(d.x, d.y)), MOTION_SCORE_CAP), &acc);
            }
            continue;
        }
        let gap = gap_source(px, left, right);
        if (gap != 0u) {
            // The neighbour's colour, but not its surface: two pixels holding one point would
            // compete for one pixel next frame, and the loser could cover a fresh one.
            pixels[i] = prev_pixels[gap - 1u];
            last_refresh[i] = prev_last[gap - 1u];
            surface[i] = vec4<f32>(0.0, 0.0, 0.0, bitcast<f32>(SURF_NONE));
            filled += 1u;
            score(px, GAP_SCORE, &acc);
        } else {
            score(px, HOLE_SCORE, &acc);
            found |= 1u << k;
        }
    }
    flush_score(&acc);
    end_span(first, 1u, found, filled);
}
