//! Seeded mutation fuzzing of every parser of outside bytes (issue 26, part 4): HID report
//! descriptors and reports, `.rrmscene` files, SMI lines, native datagrams, replay CSV, the
//! recorded formats (EyeLink ASC, Pupil, Pupil surface, Tobii Pro Lab) and OBJ. Each target
//! runs `INPUTS` mutated inputs from valid seeds and checks that every one
//!
//! - returns (no panic) within `MAX_PARSE`, and the whole loop within `MAX_LOOP`;
//! - allocates at most its target's `Bound` (a multiple of the input's size plus a constant)
//!   while parsing, measured by the counting allocator below;
//! - is rejected with a typed error (`rrm_core::Error` with a message, or a `DropReason`), or
//!   accepted as a value that can be used: a scene re-serialises to itself and builds its BVH,
//!   a mesh has finite bounds and builds its BVH, a trace's columns have equal lengths with
//!   time non-decreasing, a valid gaze sample is finite.
//!
//! Inputs are at most `MAX_INPUT` bytes. Everything is seeded, so a failure names an input
//! that the same iteration makes again on any machine.
//!
//! Run: `cargo test --release --workspace --test suite -- fuzz_parsers --nocapture` (with a
//! summary line per target). On the 2-core development machine, beside a CI run, the 10
//! targets' 1,000,000 inputs take 5 s (6 s on one test thread), after the build. Release
//! builds wrap on arithmetic overflow; adding
//! `--config 'profile.release.package.rrm-core.overflow-checks=true'` makes an overflow in a
//! parser a panic the fuzzer reports (it passes at 1,000,000 inputs per target too).

use crate::common::mutate::{Kind, Mutator};
use rrm_core::bvh::{BuildParams, Bvh};
use rrm_core::gaze::recorded::{self, RecordFormat, Recording, MIN_CONFIDENCE};
use rrm_core::gaze::{hid, native, smi, DropReason, Parsed, Trace};
use rrm_core::mesh::{icosphere, obj, Mesh};
use rrm_core::{scene, Error, Scene};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

/// Mutated inputs per target.
const INPUTS: usize = 100_000;
/// Largest input: keeps each parse's time and memory small whatever the mutations do.
const MAX_INPUT: usize = 64 << 10;
/// Longest one input may take to parse and use: generous (inputs take microseconds), so only
/// a hang or a super-linear blow-up fails it, not a loaded CI machine.
const MAX_PARSE: Duration = Duration::from_secs(1);
/// Longest one target's whole loop may take.
const MAX_LOOP: Duration = Duration::from_secs(120);

// ---------------------------------------------------------------------------------------------
// Counting allocator: live and peak bytes per thread, so that targets running on libtest's
// parallel threads measure only their own parse.

struct Counting;

thread_local! {
    static LIVE: Cell<usize> = const { Cell::new(0) };
    static PEAK: Cell<usize> = const { Cell::new(0) };
}

fn grew(n: usize) {
    let _ = LIVE.try_with(|l| {
        let now = l.get().wrapping_add(n);
        l.set(now);
        let _ = PEAK.try_with(|p| p.set(p.get().max(now)));
    });
}

fn shrank(n: usize) {
    // Memory freed here but allocated on another thread can take this below zero: wrap, and
    // measure only differences of readings on one thread.
    let _ = LIVE.try_with(|l| l.set(l.get().wrapping_sub(n)));
}

// SAFETY: every call goes to System with the caller's arguments; the counters are
// const-initialised thread-locals without destructors, which never allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = System.alloc(l);
        if !p.is_null() {
            grew(l.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        let p = System.alloc_zeroed(l);
        if !p.is_null() {
            grew(l.size());
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l);
        shrank(l.size());
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        let q = System.realloc(p, l, new);
        if !q.is_null() {
            shrank(l.size());
            grew(new);
        }
        q
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// `f`'s value and the most bytes it held allocated at once beyond those live before it.
fn peak_bytes<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let base = LIVE.with(Cell::get);
    PEAK.with(|p| p.set(base));
    let v = f();
    (v, PEAK.with(Cell::get).wrapping_sub(base))
}

// ---------------------------------------------------------------------------------------------
// The driver.

/// At most `per_byte` bytes per input byte plus `fixed` live at once while parsing.
#[derive(Clone, Copy, Debug)]
struct Bound {
    per_byte: usize,
    fixed: usize,
}

impl Bound {
    fn of(self, len: usize) -> usize {
        self.per_byte * len + self.fixed
    }
}

/// One fuzz target: where its inputs come from and what bounds them.
struct Target {
    name: &'static str,
    rng_seed: u64,
    seeds: Vec<Vec<u8>>,
    kind: Kind,
    /// Text parsers take &str: inputs are made UTF-8 (lossily) before the parse.
    utf8: bool,
    bound: Bound,
}

/// Runs the target's seeds, then `INPUTS` mutations of them, through `parse` (measured) and
/// `check` (which asserts the properties of what `parse` returned, and says whether the input
/// was accepted). Fails on a panic, a slow input, an allocation past the bound, or a loop that
/// accepts nothing or everything (a fuzzer that never gets past the first check, or never
/// breaks the input, tests little).
fn fuzz<T>(t: Target, parse: impl Fn(&[u8]) -> T, check: impl Fn(&[u8], T) -> bool) {
    let start = Instant::now();
    for (i, s) in t.seeds.iter().enumerate() {
        let (accepted, ..) = run_one(&t, ("seed", i), s, &parse, &check);
        assert!(accepted, "{}: seed {i} is rejected", t.name);
    }
    let mut m = Mutator::new(t.rng_seed, t.seeds.clone(), t.kind, MAX_INPUT);
    let (mut raw, mut accepted, mut worst) = (Vec::new(), 0usize, (0usize, 0usize));
    let mut slowest = Duration::ZERO;
    for i in 0..INPUTS {
        m.next_into(&mut raw);
        let text;
        let input = if t.utf8 {
            text = String::from_utf8_lossy(&raw);
            text.as_bytes()
        } else {
            &raw[..]
        };
        let (ok, bytes, took) = run_one(&t, ("input", i), input, &parse, &check);
        slowest = slowest.max(took);
        accepted += usize::from(ok);
        if bytes > worst.0 {
            worst = (bytes, input.len());
        }
    }
    let took = start.elapsed();
    eprintln!(
        "{}: {INPUTS} inputs, {accepted} accepted, {:.2} s, slowest {:.3} ms, most allocated \
         {} B for a {} B input (bound {:?})",
        t.name,
        took.as_secs_f64(),
        slowest.as_secs_f64() * 1e3,
        worst.0,
        worst.1,
        t.bound
    );
    assert!(took < MAX_LOOP, "{}: the loop took {took:?}", t.name);
    assert!(
        accepted > INPUTS / 200 && accepted < INPUTS - INPUTS / 200,
        "{}: {accepted} of {INPUTS} accepted",
        t.name
    );
}

/// One input (`which`: "seed" or "input", and its number): parse and check it under
/// catch_unwind, the clock and the allocation counter. Returns whether it was accepted, the
/// bytes its parse allocated and the time both took.
fn run_one<T>(
    t: &Target,
    which: (&str, usize),
    input: &[u8],
    parse: &impl Fn(&[u8]) -> T,
    check: &impl Fn(&[u8], T) -> bool,
) -> (bool, usize, Duration) {
    let t0 = Instant::now();
    let got = catch_unwind(AssertUnwindSafe(|| {
        let (v, bytes) = peak_bytes(|| parse(input));
        (check(input, v), bytes)
    }));
    let took = t0.elapsed();
    let show = || format!("{} {} {}: {}", t.name, which.0, which.1, escape(input));
    let Ok((accepted, bytes)) = got else {
        panic!(
            "{} failed: a panic in the parser, or a property asserted above",
            show()
        );
    };
    assert!(took < MAX_PARSE, "{} took {took:?}", show());
    assert!(
        bytes <= t.bound.of(input.len()),
        "{} allocated {bytes} B, past the bound {} B",
        show(),
        t.bound.of(input.len())
    );
    (accepted, bytes, took)
}

/// An input as a Rust byte-string literal (its first 4 KiB), to paste into a regression test.
fn escape(b: &[u8]) -> String {
    let head = &b[..b.len().min(4096)];
    let s: String = head
        .iter()
        .flat_map(|&c| std::ascii::escape_default(c))
        .map(char::from)
        .collect();
    format!("{} bytes: b\"{s}\"", b.len())
}

/// The driver hands text targets UTF-8.
fn text(b: &[u8]) -> &str {
    std::str::from_utf8(b).expect("the driver makes text inputs UTF-8")
}

/// A typed rejection: rrm's error for a bad argument, with a message saying what is wrong.
fn rejected<T>(r: &Result<T, Error>) -> bool {
    match r {
        Ok(_) => false,
        Err(Error::InvalidArgument(m)) => {
            assert!(!m.is_empty(), "an error without a message");
            true
        }
        Err(e) => panic!("a parser rejected its input with {e:?}, not InvalidArgument"),
    }
}

// ---------------------------------------------------------------------------------------------
// HID.

/// hid.rs's limits: fields per descriptor, collection depth.
const HID_MAX_FIELDS: usize = 4096;
const HID_MAX_DEPTH: usize = 32;

/// The unit tests' descriptor without report ids: a 12-bit timestamp in ms, 10-bit gaze.
const BIT_PACKED: &[u8] = &[
    0x05, 0x12, 0x09, 0x01, 0xA1, 0x01, 0x09, 0x10, 0xA1, 0x02, //
    0x09, 0x20, 0x75, 0x0C, 0x95, 0x01, 0x66, 0x01, 0x10, 0x55, 0x0D, 0x81, 0x02, //
    0x09, 0x24, 0xA1, 0x00, 0x15, 0x00, 0x26, 0xFF, 0x03, 0x75, 0x0A, 0x95, 0x02, //
    0x09, 0x21, 0x09, 0x22, 0x81, 0x02, 0xC0, 0xC0, 0xC0,
];

/// A tracker whose timestamp bytes come from a 4-byte Usage Minimum/Maximum range, and a
/// Push/Pop around a long item: the item forms the example descriptor lacks.
const RANGED: &[u8] = &[
    0x05, 0x12, 0x09, 0x01, 0xA1, 0x01, 0x09, 0x10, 0xA1, 0x02, 0x85, 0x01, //
    0x75, 0x08, 0x95, 0x04, 0x1B, 0x20, 0x00, 0x12, 0x00, 0x2B, 0x20, 0x00, 0x12, 0x00, 0x81,
    0x02, // Usage Minimum/Maximum (0x12:0x20), 4 x 8-bit timestamp
    0xA4, 0xFE, 0x02, 0x00, 0x00, 0x00, 0xB4, // Push, a long item, Pop
    0x09, 0x24, 0xA1, 0x00, 0x16, 0x00, 0x80, 0x26, 0xFF, 0x7F, 0x75, 0x10, 0x95, 0x02, //
    0x19, 0x21, 0x29, 0x22, 0x81, 0x02, 0xC0, 0xC0, 0xC0,
];

/// Reports worth parsing with an accepted descriptor: zeros, ones and a pattern, at the
/// Tracking Data length, one byte short and one long, under its report id.
fn reports_for(d: &hid::Descriptor) -> Vec<Vec<u8>> {
    let (id, len) = d
        .tracking
        .as_ref()
        .map_or((0, 8), |t| (t.report_id, t.report_len));
    let mut out = vec![hid::example_report(7, 1, 2), vec![], vec![id]];
    for fill in [0x00, 0xFF, 0x5A] {
        for n in [len.saturating_sub(1), len, len + 1] {
            let mut r = vec![fill; n];
            if d.uses_report_ids {
                r.insert(0, id);
            }
            out.push(r);
        }
    }
    out
}

/// A parsed report's values fit their fields, and `valid` means in the logical range.
fn check_report(d: &hid::Descriptor, r: &[u8], got: Result<Option<hid::TrackingData>, DropReason>) {
    let Ok(Some(td)) = got else { return };
    let t = d
        .tracking
        .as_ref()
        .expect("a report parsed without Tracking Data");
    for (v, f) in [
        (td.gaze_x, &d.fields[t.gaze_x]),
        (td.gaze_y, &d.fields[t.gaze_y]),
    ] {
        let n = f.bit_size;
        let fits = if n >= 64 {
            true
        } else if f.logical_min < 0 {
            (-(1i128 << (n - 1))..(1i128 << (n - 1))).contains(&i128::from(v))
        } else {
            (0..(1i128 << n)).contains(&i128::from(v))
        };
        assert!(fits, "gaze {v} does not fit a {n}-bit field ({r:?})");
        if td.valid && f.logical_min < f.logical_max {
            assert!((f.logical_min..=f.logical_max).contains(&v));
        }
    }
    let ts_bits: u32 = t.timestamp.iter().map(|&i| d.fields[i].bit_size).sum();
    assert!(ts_bits >= 64 || td.timestamp >> ts_bits == 0);
}

/// An accepted descriptor: within hid.rs's limits, its Tracking Data indices valid, and every
/// report parses to a typed result through each entry point.
fn use_descriptor(d: &hid::Descriptor) {
    assert!(d.fields.len() <= HID_MAX_FIELDS);
    if let Some(t) = &d.tracking {
        let n = d.fields.len();
        assert!(t.gaze_x < n && t.gaze_y < n && t.timestamp.iter().all(|&i| i < n));
        assert!(!t.timestamp.is_empty() && t.report_len <= 4096);
    }
    for r in reports_for(d) {
        check_report(d, &r, d.parse_report(&r));
        let _ = d.parse_sample(&r);
        if !r.is_empty() {
            rejected(&d.tracking_data(&r));
        }
    }
}

#[test]
fn fuzz_hid_descriptors() {
    let field = std::mem::size_of::<hid::Field>() + 4 * HID_MAX_DEPTH;
    let t = Target {
        name: "hid descriptor",
        rng_seed: 0x41D_DE5C,
        seeds: vec![
            hid::EXAMPLE_DESCRIPTOR.to_vec(),
            BIT_PACKED.to_vec(),
            RANGED.to_vec(),
        ],
        kind: Kind::Binary,
        utf8: false,
        // hid.rs caps a descriptor at 4096 fields, each with a copy of its collection stack (at
        // most 32 deep), whatever the descriptor's size: a 10-byte descriptor may declare them
        // all. Twice that for Vec doubling, plus the usage list (a u32 per 2-byte item, doubled:
        // 4 per byte), the Push stack and the report-offset map.
        bound: Bound {
            per_byte: 8,
            fixed: 2 * HID_MAX_FIELDS * field + (16 << 10),
        },
    };
    fuzz(t, hid::parse_descriptor, |_, r| {
        if rejected(&r) {
            return false;
        }
        use_descriptor(&r.unwrap());
        true
    });
}

#[test]
fn fuzz_hid_reports() {
    let descs = [hid::EXAMPLE_DESCRIPTOR, BIT_PACKED, RANGED]
        .map(|d| hid::parse_descriptor(d).expect("a seed descriptor"));
    let t = Target {
        name: "hid report",
        rng_seed: 0x41D_4E9,
        seeds: vec![
            hid::example_report(0x0123_4567_89AB_CDEF, 265_650, -12),
            hid::example_report(0, i32::MIN, i32::MAX),
            (0x123u64 | 0x2AB << 12 | 0x3CD << 22).to_le_bytes()[..4].to_vec(),
            vec![0x01, 0x10, 0x20, 0x30, 0x40, 0x00, 0x80, 0xFF, 0x7F],
        ],
        kind: Kind::Binary,
        utf8: false,
        // Parsing a report allocates nothing.
        bound: Bound {
            per_byte: 0,
            fixed: 0,
        },
    };
    fuzz(
        t,
        |r| {
            descs
                .each_ref()
                .map(|d| (d.parse_report(r), d.parse_sample(r)))
        },
        |r, got| {
            let mut accepted = false;
            for (d, (report, sample)) in descs.iter().zip(got) {
                accepted |= matches!(report, Ok(Some(_)));
                check_report(d, r, report);
                if let Parsed::Sample(s) = sample {
                    assert!(s.x.is_finite() && s.y.is_finite());
                }
            }
            accepted
        },
    );
}

// ---------------------------------------------------------------------------------------------
// Scenes.

/// An accepted scene validates, re-serialises to bytes that parse back to the same bytes, and
/// builds its meshes' BVH.
fn use_scene(s: &Scene) {
    s.validate().expect("an accepted scene validates");
    let bytes = s.to_bytes();
    let back = Scene::from_bytes(&bytes).expect("a scene's own bytes parse");
    // Compared as bytes: the file format is what must round-trip.
    assert_eq!(back.to_bytes(), bytes, "a scene's bytes do not round-trip");
    if let Some((mesh, materials)) = s.combined_mesh() {
        check_mesh(&mesh);
        assert_eq!(materials.len(), mesh.triangle_count());
        Bvh::build_on(&mesh, s.bvh, 1).expect("an accepted scene's BVH builds");
    }
}

#[test]
fn fuzz_scene_bytes() {
    let mut mirror = scene::mesh_mirror(&icosphere(1), 2);
    mirror.traversal = Some(rrm_core::bvh::Traversal::Stackless);
    mirror.bvh.leaf_size = 2;
    let t = Target {
        name: "rrmscene",
        rng_seed: 0x5CE4E,
        seeds: vec![
            scene::whitted(3).to_bytes(),
            mirror.to_bytes(),
            scene::mesh_floor(&icosphere(0)).to_bytes(),
        ],
        kind: Kind::Binary,
        utf8: false,
        // Every count is checked against the bytes left before anything is read, and the
        // lists grow as items parse (no allocation from a declared count). An item takes at
        // most twice its serialised size in memory (a sphere: 48 B from 28), and a Vec at
        // most twice its items: 4 per byte, plus error messages.
        bound: Bound {
            per_byte: 4,
            fixed: 4 << 10,
        },
    };
    fuzz(t, Scene::from_bytes, |_, r| {
        if rejected(&r) {
            return false;
        }
        use_scene(&r.unwrap());
        true
    });
}

// ---------------------------------------------------------------------------------------------
// Gaze datagrams.

/// A valid sample's coordinates are finite.
fn check_sample(p: &Parsed) -> bool {
    match p {
        Parsed::Sample(r) => {
            assert!(!r.valid || (r.x.is_finite() && r.y.is_finite()), "{r:?}");
            true
        }
        Parsed::Ignored | Parsed::Dropped(_) => false,
    }
}

#[test]
fn fuzz_smi_datagrams() {
    let seeds: [&[u8]; 5] = [
        b"ET_SPL 91555722812 l 420.5 380 11.0 4.2",
        b"ET_SPL 100 b 400 420 380 390 11 11 0 0 600 600",
        b"ET_SPL 100 b 0 420 0 390\r\nET_SPL 101 r 0 0\n",
        b"ET_SPL 1 l 1 2\r\nET_SPL 2 l 3 4\n\nET_FRM \"%TS %SX %SY\"\n",
        b"ET_CAL 9\nET_SPL 3 b 1.5e2 2 3 4 11 11\n",
    ];
    let t = Target {
        name: "smi",
        rng_seed: 0x5E1,
        seeds: seeds.map(<[u8]>::to_vec).to_vec(),
        kind: Kind::Text,
        utf8: false,
        // Each line's tokens are parsed in place; per line only the lower-cased eye token (at
        // most the 1 KiB a line may have) and two small Vecs, freed before the next line.
        bound: Bound {
            per_byte: 0,
            fixed: 2 << 10,
        },
    };
    fuzz(
        t,
        |d| {
            let mut samples = 0usize;
            smi::parse_datagram(d, |p| samples += usize::from(check_sample(&p)));
            samples
        },
        |_, samples| samples > 0,
    );
}

#[test]
fn fuzz_native_datagrams() {
    let t = Target {
        name: "native",
        rng_seed: 0x4A7,
        seeds: vec![
            native::encode(7, 123_456, 10.5, -2.25, true, false).to_vec(),
            native::encode(1, 2, 0.5, 0.5, false, true).to_vec(),
            native::encode(u32::MAX, u64::MAX, f32::NAN, f32::NAN, false, false).to_vec(),
        ],
        kind: Kind::Binary,
        utf8: false,
        // A fixed 32-byte layout read in place: nothing to allocate.
        bound: Bound {
            per_byte: 0,
            fixed: 0,
        },
    };
    fuzz(t, native::parse, |_, p| {
        if let Parsed::Sample(r) = p {
            assert!(r.seq.is_some());
        }
        assert_ne!(p, Parsed::Ignored, "native datagrams are samples or drops");
        check_sample(&p)
    });
}

// ---------------------------------------------------------------------------------------------
// Recorded traces.

/// A trace's columns have one length, time never goes backwards, valid samples are finite.
fn check_trace(t: &Trace) {
    let n = t.len();
    assert!(t.x.len() == n && t.y.len() == n && t.valid.len() == n);
    assert!(
        t.t_us.windows(2).all(|w| w[0] <= w[1]),
        "time goes backwards"
    );
    for i in 0..n {
        assert!(!t.valid[i] || (t.x[i].is_finite() && t.y[i].is_finite()));
    }
}

/// An accepted recording: a non-empty trace, a screen (where given) of finite size, events
/// (ASC's alone) sorted, each ending no earlier than it starts, in one of the file's blocks,
/// and the skipped lines' first few numbers in order.
fn check_recording(r: &Recording, format: RecordFormat) {
    assert_eq!(r.format, format);
    assert!(!r.trace.is_empty());
    check_trace(&r.trace);
    if let Some((w, h)) = r.screen_px {
        assert!(
            w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0,
            "{w} x {h}"
        );
    }
    assert_eq!(r.events.is_some(), format == RecordFormat::EyelinkAsc);
    for e in r.events.iter().flatten() {
        assert!(e.start_us <= e.end_us && e.block < r.blocks, "{e:?}");
    }
    let ev = r.events.as_deref().unwrap_or_default();
    assert!(ev.windows(2).all(|w| w[0].start_us <= w[1].start_us));
    let s = &r.skipped;
    assert!(s.first_lines.len() <= s.count && s.first_lines.windows(2).all(|w| w[0] < w[1]));
}

/// Text parsers hold a Vec of fields per line (16 B per `&str`, 24 per header `String`, for as
/// little as one byte each: a comma), doubled by Vec growth, and the trace's columns (25 B per
/// sample of at least 6 bytes); 64 per byte covers both with room, plus error messages.
const TEXT_BOUND: Bound = Bound {
    per_byte: 64,
    fixed: 4 << 10,
};

fn recorded_target(name: &'static str, rng_seed: u64, seeds: &[&str]) -> Target {
    Target {
        name,
        rng_seed,
        seeds: seeds.iter().map(|s| s.as_bytes().to_vec()).collect(),
        kind: Kind::Text,
        utf8: true,
        bound: TEXT_BOUND,
    }
}

/// Fuzzes `recorded::parse` in one format.
fn fuzz_recorded(t: Target, format: RecordFormat) {
    fuzz(
        t,
        |b| recorded::parse(text(b), format, MIN_CONFIDENCE),
        |_, r| {
            if rejected(&r) {
                return false;
            }
            check_recording(&r.unwrap(), format);
            true
        },
    );
}

/// A longer CSV: 40 rows in microseconds, some invalid.
fn long_csv() -> String {
    let mut s = String::from("t_us,x,y,valid,pupil\n");
    for i in 0..40 {
        s += &format!(
            "{},{}.25,{},{},3.5\n",
            1000 * i,
            100 + i,
            50 - i,
            i % 7 != 0
        );
    }
    s
}

#[test]
fn fuzz_replay_csv() {
    let long = long_csv();
    let t = recorded_target(
        "replay csv",
        0xC5F,
        &[
            "t_ms,x,y,valid\n0,1.5,2,1\n1.5,3,4,0\n2,nan,1,1\n3,,1,1\n",
            "y,x,t_s,other\n1,2,0.25,zz\n",
            "\u{feff}T_MS, X, Y\r\n1,2,3\r\n\r\n2,3,4\r\n",
            &long,
        ],
    );
    // Trace::parse_csv, and recorded::parse on the same text: the same trace, or an error
    // from both (recorded files must also be non-empty).
    fuzz(
        t,
        |b| {
            let s = text(b);
            (
                Trace::parse_csv(s),
                recorded::parse(s, RecordFormat::Csv, MIN_CONFIDENCE),
            )
        },
        |_, (tr, rec)| {
            if rejected(&tr) {
                assert!(rejected(&rec));
                return false;
            }
            let tr = tr.unwrap();
            check_trace(&tr);
            match rec {
                Ok(r) => {
                    check_recording(&r, RecordFormat::Csv);
                    assert_eq!((&r.trace.t_us, &r.trace.valid), (&tr.t_us, &tr.valid));
                }
                Err(_) => assert!(tr.is_empty()),
            }
            !tr.is_empty()
        },
    );
}

/// recorded.rs's example file: two eyes, blinks, lost samples, a screen size.
const ASC: &str = rrm_core::gaze::recorded::EXAMPLE_ASC;

/// One eye, a blink left open at the end.
const ASC_MONO: &str = "START 2000 LEFT SAMPLES EVENTS\nSAMPLES GAZE LEFT RATE 500\n\
    2000 10 20 800\n2002 11 21 800\nSBLINK L 2004\n2004 . . 0\n2006 12 22 800\nEND 2008\n";

/// Two eyes with every optional column (velocity, resolution, input, CR flags), a prescaler,
/// a message with a time offset, fixation and saccade events.
const ASC_BINO_FULL: &str = "MSG 900 DISPLAY_COORDS = 0 0 1279 1023\n\
    START 1000 LEFT RIGHT SAMPLES EVENTS\nPRESCALER 1\nVPRESCALER 1\nPUPIL AREA\n\
    EVENTS GAZE LEFT RIGHT RATE 1000.00 TRACKING CR FILTER 2\n\
    SAMPLES GAZE LEFT RIGHT VEL RES RATE 1000.00 TRACKING CR FILTER 2 INPUT\n\
    SFIX L 1000\nSFIX R 1000\n\
    1000 100.5 200.5 900 102.5 200.5 910 1.2 -3.4 1.1 -3.3 38.6 38.8 127 .....\n\
    MSG 1001 -8 TRIAL_VAR rt 250\n\
    1001 . . 0.0 103.0 201.0 905 . . 1.0 -3.0 38.6 38.8 127 C.R..\n\
    INPUT 1001 0\nBUTTON 1001 1 1\n\
    1002 101.0 202.0 901 104.0 202.0 906 1.0 -3.0 1.0 -3.0 38.6 38.8 0 I..C.\n\
    EFIX L 1000 1002 3 100.7 201.2 900\nEFIX R 1000 1002 3 103.2 201.2 907\n\
    SSACC L 1003\n1003 140 240 900 150 240 900 80 5 80 5 38.6 38.8 0 .....\n\
    ESACC L 1003 1003 1 101 202 140 240 1.05 90\n\
    END 1004 SAMPLES EVENTS RES 38.6 38.8\n";

/// Remote mode (HTARGET: target x, y, distance and 13 flags), one eye, `.` targets.
const ASC_REMOTE: &str = "MSG 5 GAZE_COORDS 0.00 0.00 1919.00 1079.00\n\
    START 10 RIGHT SAMPLES EVENTS\nSAMPLES GAZE RIGHT RATE 500.00 TRACKING CR FILTER 2 HTARGET\n\
    10 960.0 540.0 1200 ... -3040 -2180 650.7 .............\n\
    12 961.0 541.0 1200 .C. . . . M............\n\
    SBLINK R 14\n14 . . 0.0 ... 5 6 651.0 .............\nEBLINK R 14 14 2\nEND 16\n";

/// Two blocks, a calibration report with its banner and continuation rows between them, a
/// stray number line outside the blocks, an unknown keyword inside one.
const ASC_BLOCKS: &str = "** CONVERTED FROM x.edf\n\
    START 100 LEFT SAMPLES\nSAMPLES GAZE LEFT RATE 1000\n100 1 2 3\nFUTURE 101 x\n101 2 3 4\n\
    END 102\nMSG 150 !CAL \n>>>>>>> CALIBRATION (HV9,P-CR) FOR LEFT: <<<<<<<<<\n\
    MSG 150 !CAL Corner correction:\n  4.9577e-05, -1.1113e-05\n -2.9447e-05, -4.0225e-05\n\
    7 8 9\nSTART 200 LEFT SAMPLES\nSAMPLES GAZE LEFT RATE 1000\n200 5 6 7\nEND 201\n";

#[test]
fn fuzz_eyelink_asc() {
    let t = recorded_target(
        "eyelink asc",
        0xA5C,
        &[ASC, ASC_MONO, ASC_BINO_FULL, ASC_REMOTE, ASC_BLOCKS],
    );
    fuzz_recorded(t, RecordFormat::EyelinkAsc);
}

#[test]
fn fuzz_tobii_pro_lab() {
    let seeds = [
        "Recording timestamp [\u{3bc}s]\tSensor\tRecording resolution width\t\
         Recording resolution height\tGaze point X [DACS px]\tGaze point Y [DACS px]\t\
         Validity left\tValidity right\tEvent\n\
         1000\tEye Tracker\t1920\t1080\t960\t540\tValid\tValid\t\n\
         1500\t\t1920\t1080\t\t\t\t\tImageStimulusStart\n\
         9333\tEye Tracker\t1920\t1080\t961,5\t541\tInvalid\tValid\t\n\
         9400\tMouse\t1920\t1080\t\t\t\t\t\n\
         17667\tEye Tracker\t1920\t1080\t\t\tInvalid\tInvalid\t\n",
        "Recording timestamp\tGaze point X\tGaze point Y\n12.5\t1\t2\n13\t3\t4\n",
    ];
    let t = recorded_target("tobii pro lab", 0x70B, &seeds);
    fuzz_recorded(t, RecordFormat::TobiiProLab);
}

#[test]
fn fuzz_pupil_gaze() {
    let seeds = [
        "gaze_timestamp,world_index,confidence,norm_pos_x,norm_pos_y,base_data\n\
         10.002,0,0.9,0.25,0.75,1-0\n10.001,0,0.95,0.5,0.5,0-0\n10.003,1,0.3,0.1,0.1,1-1\n",
        "norm_pos_y,norm_pos_x,confidence,gaze_timestamp\n0.5,0.5,1.0,1\n,0.2,0.99,2\n",
    ];
    fuzz_recorded(
        recorded_target("pupil gaze", 0x9E1, &seeds),
        RecordFormat::PupilGaze,
    );
}

#[test]
fn fuzz_pupil_surface() {
    let seeds = [
        "world_timestamp,world_index,gaze_timestamp,x_norm,y_norm,x_scaled,y_scaled,on_surf,\
         confidence\n1.0,0,1.0,0.5,0.2,1,1,True,0.99\n1.1,0,1.001,1.5,0.2,1,1,False,0.99\n",
        "gaze_timestamp,x_norm,y_norm,on_surf,confidence\n5,0.1,0.9,1,0.7\n4.5,0.2,0.8,0,0.1\n",
    ];
    let t = recorded_target("pupil surface", 0x5F4, &seeds);
    fuzz_recorded(t, RecordFormat::PupilSurface);
}

// ---------------------------------------------------------------------------------------------
// OBJ.

/// A mesh's bounds are finite and ordered, its faces index its vertices, and its BVH builds.
fn check_mesh(m: &Mesh) {
    assert!(m.triangle_count() > 0);
    let (lo, hi) = m.bounds();
    assert!(
        lo.is_finite() && hi.is_finite() && lo.cmple(hi).all(),
        "{lo} {hi}"
    );
    let n = m.vertices().len();
    assert!(m.faces().iter().flatten().all(|&k| (k as usize) < n));
}

/// A mesh as OBJ text: `v` lines, then 1-based `f` lines.
fn to_obj(m: &Mesh) -> String {
    let mut s = String::from("# icosphere\n");
    for v in m.vertices() {
        s += &format!("v {} {} {}\n", v.x, v.y, v.z);
    }
    for f in m.faces() {
        s += &format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
    }
    s
}

/// A unit cube of quads, in the forms OBJ writers use: `v/vt/vn` and `v//vn` indices, negative
/// (relative) ones, comments, normals and texture coordinates the reader skips.
const CUBE: &str = "# cube\nmtllib cube.mtl\no cube\n\
    v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
    vt 0 0\nvn 0 0 -1\ns off\n\
    f 1/1/1 4/1/1 3/1/1 2/1/1\nf 5//1 6//1 7//1 8//1\nf 1 2 6 5\n\
    f -7 -6 -2 -3\nf 3 4 8 7\nf 4 1 5 8\n";

#[test]
fn fuzz_obj() {
    let ico = to_obj(&icosphere(1));
    let t = Target {
        name: "obj",
        rng_seed: 0x0B1,
        seeds: vec![CUBE.as_bytes().to_vec(), ico.into_bytes()],
        kind: Kind::Text,
        utf8: true,
        bound: TEXT_BOUND,
    };
    fuzz(
        t,
        |b| obj::parse(text(b)),
        |_, r| {
            if rejected(&r) {
                return false;
            }
            let m = r.unwrap();
            check_mesh(&m);
            Bvh::build_on(&m, BuildParams::default(), 1).expect("an accepted mesh's BVH builds");
            true
        },
    );
}
