// Reprojection, pass 3 of 3: every pixel this frame does not trace takes the colour, age and
// surface of the source that claimed it. One that nothing landed on is either a gap where a
// surface spread out (both neighbours on a line got that surface: it takes the first one's
// colour, and records no surface of its own) or a disocclusion or the screen edge: those join
// the hole list, which the primary pass traces this frame.
//
// The counters, the hole list and the groups' scores are shared by every invocation, and an
// atomic on one address from every lane is slow (on lavapipe it serialises the cores): each
// invocation sums its span's and adds once.

@group(3) @binding(3) var<storage, read_write> landing: array<u32>;

// A run of score for one cycle group: consecutive pixels of a span mostly share their group.
struct Score {
    group: u32,
    sum: u32,
}

fn flush_score(acc: ptr<function, Score>) {
    if ((*acc).sum != 0u) {
        atomicAdd(&group_score[(*acc).group], (*acc).sum);
    }
    (*acc).sum = 0u;
}

// Adds w to pixel p's cycle group's score (adaptive refresh only), through the run in acc.
fn score(p: vec2<u32>, w: u32, acc: ptr<function, Score>) {
    if (frame.adaptive == 0u) {
        return;
    }
    let b = vec2<u32>(div_u(p.x, frame.block.x), div_u(p.y, frame.block.y));
    let g = vec2<u32>(div_u(b.x, frame.group.x), div_u(b.y, frame.group.y));
    let gi = g.y * frame.groups.x + g.x;
    if (gi != (*acc).group) {
        flush_score(acc);
        (*acc).group = gi;
    }
    (*acc).sum += w;
}

// The source of pixel i's neighbour at a (in the image), with its depth; 0 for none.
fn neighbour(a: vec2<i32>, out_depth: ptr<function, f32>) -> u32 {
    if (any(a < vec2<i32>(0)) || any(a >= vec2<i32>(frame.size))) {
        return 0u;
    }
    let j = pixel_index(vec2<u32>(a));
    *out_depth = bitcast<f32>(~landing[2u * j]);
    return landing[2u * j + 1u];
}

// The source a gap at p takes: the first of two opposite neighbours that both got a source at
// depths within GAP_DEPTH_REL; 0 for a hole.
fn gap_source(p: vec2<u32>) -> u32 {
    let c = vec2<i32>(p);
    let axes = array<vec2<i32>, 2>(vec2<i32>(1, 0), vec2<i32>(0, 1));
    for (var k = 0u; k < 2u; k++) {
        var da: f32;
        var db: f32;
        let a = neighbour(c - axes[k], &da);
        let b = neighbour(c + axes[k], &db);
        if (a != 0u && b != 0u && abs(da - db) <= GAP_DEPTH_REL * min(da, db)) {
            return a;
        }
    }
    return 0u;
}

@compute @workgroup_size(WG)
fn main(@builtin(workgroup_id) wid: vec3<u32>,
        @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_index) lid: u32) {
    let first = span_start(wid, nwg, lid);
    let n = pixel_count();
    // Holes per SPREAD workgroups of hole units: the dispatch grows by SPREAD at a time.
    let per_spread = SPREAD * WG * block_pixels();
    var y = div_u(first, frame.size.x);
    var x = first - y * frame.size.x;
    var acc = Score(0u, 0u);
    var filled = 0u;
    var found: array<u32, REPROJECT_SPAN>;  // the span's holes, x | y << 16
    var found_n = 0u;
    for (var k = 0u; k < REPROJECT_SPAN; k++) {
        let i = first + k;
        if (i >= n) {
            break;
        }
        let px = vec2<u32>(x, y);
        x += 1u;
        if (x == frame.size.x) {
            x = 0u;
            y += 1u;
        }
        if (traced_now(px)) {
            continue;
        }
        let src = landing[2u * i + 1u];
        if (src != 0u) {
            pixels[i] = prev_pixels[src - 1u];
            last_refresh[i] = prev_last[src - 1u];
            surface[i] = prev_surface[src - 1u];
            if (frame.adaptive != 0u) {
                let sy = div_u(src - 1u, frame.size.x);
                let origin = vec2<i32>(vec2<u32>(src - 1u - sy * frame.size.x, sy));
                let d = abs(vec2<i32>(px) - origin);
                score(px, min(u32(max(d.x, d.y)), MOTION_SCORE_CAP), &acc);
            }
            continue;
        }
        let gap = gap_source(px);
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
            found[found_n] = px.x | (px.y << 16u);
            found_n += 1u;
        }
    }
    flush_score(&acc);
    if (filled != 0u) {
        atomicAdd(&control.filled, filled);
    }
    if (found_n == 0u) {
        return;
    }
    let j = atomicAdd(&control.holes, found_n);
    for (var h = 0u; h < found_n; h++) {
        holes[j + h] = found[h];
    }
    // SPREAD more workgroups of hole units for every multiple of per_spread in [j, j + found_n).
    let grown = (j + found_n + per_spread - 1u) / per_spread - (j + per_spread - 1u) / per_spread;
    if (grown != 0u) {
        atomicAdd(&hole_args[0], SPREAD * grown);
    }
}
