//! EyeLink ASC files as SR Research's edf2asc writes them.
//!
//! The line formats follow the EyeLink 1000 Plus User Manual (v1.0.12), section 4.9 "The ASC
//! File Format": 4.9.1 (blocks), 4.9.2 (sample lines, the corneal-reflection and remote-mode
//! flag fields), 4.9.3 (event lines) and 4.9.4 (data-specification lines); and SR Research's
//! support FAQ on message offsets ("How can I take advantage of the timing offset in sending
//! messages?": `MSG <time> <offset> <text>` happened at `time - offset`).
//!
//! - Samples are read only inside a recording block, `START` ... `END`; the block's `SAMPLES`
//!   line says which eyes and columns its sample lines hold (`VEL`, `RES`, `INPUT`, `HTARGET`).
//!   A sample line is `TIME`, then `X Y PUPIL` per eye, velocity (2 per eye), resolution (2),
//!   the input port, the CR flags (3 characters for one eye, 5 for two), and in remote mode the
//!   target's x, y, distance and 13 flag characters; `.` is a missing value.
//! - Only `SAMPLES GAZE` is screen pixels: `HREF` (head-referenced angles) and `PUPIL` (camera
//!   coordinates) are refused by name. Positions are divided by `PRESCALER` (1 from edf2asc).
//! - The screen: `GAZE_COORDS` (the tracker's gaze space) or else `DISPLAY_COORDS` messages,
//!   with or without `=`, after an optional message time offset.
//! - Events: `EFIX`, `ESACC` and `EBLINK` carry both times (`-nse` files have no start events);
//!   samples from `SBLINK` to its `EBLINK` (or the block's end) are invalid.
//! - Lines that continue a message (a calibration report's rows, its `>>>>` banners: indented or
//!   starting with `>`), comments (`#`, `;`, `/`), the `**` preamble and the documented header
//!   lines (`PRESCALER`, `VPRESCALER`, `PUPIL`, `EVENTS`, `INPUT`, `BUTTON`, start events) hold
//!   no samples. Any other line is counted as skipped (with its first line numbers), or, for a
//!   malformed sample or event line inside a block, an error.

use super::{invalidate, Event, EventKind, Eye, Options, Skipped};
use crate::error::{invalid, Result};
use crate::gaze::replay::Trace;

/// The samples of the blocks asked for, their events, the screen, and how many blocks the
/// file has.
pub(super) struct Asc {
    pub trace: Trace,
    pub events: Vec<Event>,
    pub screen_px: Option<(f64, f64)>,
    pub blocks: usize,
    pub skipped: Skipped,
}

/// Flag fields: corneal reflection (4.9.2.1: 3 characters for one eye, 5 for two) and remote
/// mode (4.9.2.2: 13 characters after the target's x, y and distance).
const CR_FLAGS_MONO: usize = 3;
const CR_FLAGS_BINO: usize = 5;
const REMOTE_FLAGS: usize = 13;
const REMOTE_VALUES: usize = 3;

/// What the block's `SAMPLES` line says its sample lines hold.
#[derive(Debug, Clone, Copy)]
struct Layout {
    eyes: [bool; 2],
    vel: bool,
    res: bool,
    input: bool,
    htarget: bool,
    line: usize,
}

impl Layout {
    fn n_eyes(&self) -> usize {
        usize::from(self.eyes[0]) + usize::from(self.eyes[1])
    }

    /// The numeric columns every sample line has: time, X Y PUPIL per eye, velocity, resolution.
    fn numeric(&self) -> usize {
        let e = self.n_eyes();
        1 + 3 * e + if self.vel { 2 * e } else { 0 } + if self.res { 2 } else { 0 }
    }

    fn describe(&self) -> String {
        let mut s = String::from(if self.n_eyes() == 2 {
            "binocular"
        } else {
            "monocular"
        });
        for (on, what) in [
            (self.vel, " VEL"),
            (self.res, " RES"),
            (self.input, " INPUT"),
            (self.htarget, " HTARGET"),
        ] {
            if on {
                s += what;
            }
        }
        s
    }
}

/// The recording block being read.
struct Block {
    index: usize,
    line: usize,
    wanted: bool,
    /// Eyes named on START (events of another eye are an error).
    eyes: [bool; 2],
    layout: Option<Layout>,
    open_blink: [Option<i64>; 2],
}

fn ms(s: &str, n: usize) -> Result<i64> {
    let v: f64 = s
        .parse()
        .map_err(|_| invalid(format!("line {n}: time '{s}' is not a number")))?;
    if !(0.0..9.0e12).contains(&v) {
        return Err(invalid(format!(
            "line {n}: time {s} is not a plausible timestamp"
        )));
    }
    Ok((v * 1e3).round() as i64)
}

/// A number or `.` (missing: NaN).
fn value(s: &str, n: usize, what: &str) -> Result<f64> {
    if s == "." {
        return Ok(f64::NAN);
    }
    s.parse()
        .map_err(|_| invalid(format!("line {n}: '{s}' is not a {what}")))
}

fn eye(s: &str, n: usize, head: &str) -> Result<Eye> {
    match s {
        "L" => Ok(Eye::Left),
        "R" => Ok(Eye::Right),
        _ => Err(invalid(format!(
            "line {n}: {head} names eye '{s}'; expected L or R"
        ))),
    }
}

fn eyes_named(f: &[&str]) -> [bool; 2] {
    [f.contains(&"LEFT"), f.contains(&"RIGHT")]
}

/// A flag field: `len` characters, each `.` or an uppercase letter.
fn is_flags(s: &str, len: usize) -> bool {
    s.len() == len && s.bytes().all(|c| c == b'.' || c.is_ascii_uppercase())
}

/// `DISPLAY_COORDS` / `GAZE_COORDS` `[=] left top right bottom`: the screen's size in pixels.
fn coords(key: &str, rest: &[&str], n: usize) -> Result<(f64, f64)> {
    let rest = rest.strip_prefix(&["="]).unwrap_or(rest);
    if rest.len() < 4 {
        return Err(invalid(format!(
            "line {n}: {key} needs left, top, right and bottom, got {}",
            rest.len()
        )));
    }
    let c = |j: usize| -> Result<f64> {
        rest[j]
            .parse()
            .map_err(|_| invalid(format!("line {n}: {key} '{}' is not a number", rest[j])))
    };
    let (l, t, r, b) = (c(0)?, c(1)?, c(2)?, c(3)?);
    // Inclusive pixel bounds: 0 0 1919 1079 is a 1920 x 1080 screen.
    let (w, h) = (r - l + 1.0, b - t + 1.0);
    if !(r > l && b > t && w.is_finite() && h.is_finite()) {
        return Err(invalid(format!(
            "line {n}: {key} give an empty or infinite screen"
        )));
    }
    Ok((w, h))
}

pub(super) fn parse(text: &str, opts: &Options) -> Result<Asc> {
    let mut tr = Trace::default();
    let mut events = Vec::new();
    let mut blinks: Vec<(i64, i64)> = Vec::new();
    let (mut gaze_coords, mut display_coords) = (None, None);
    let mut skipped = Skipped::default();
    let mut block: Option<Block> = None;
    let mut blocks = 0usize;
    // The END time of the last block read, for the invalid sample marking the gap after it
    // (put before the next block's first sample).
    let mut gap_at: Option<i64> = None;
    let mut prescaler = 1.0;
    let mut prev = i64::MIN;
    // Whether the last line was a message or its continuation.
    let mut in_msg = false;
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let f: Vec<&str> = line.split_whitespace().collect();
        let Some(&head) = f.first() else { continue };
        let first = line.as_bytes()[0];
        if first.is_ascii_whitespace() || first == b'>' {
            // A message's further lines (a calibration report's rows, its banners).
            if !in_msg {
                skipped.add(n);
            }
            continue;
        }
        in_msg = false;
        if matches!(first, b'#' | b';' | b'/' | b'*') {
            continue;
        }
        if first.is_ascii_digit() {
            let Some(b) = block.as_ref() else {
                // Not a recording's: the manual puts every sample inside a block.
                skipped.add(n);
                continue;
            };
            let lay = b.layout.ok_or_else(|| {
                invalid(format!(
                    "line {n}: a sample line before its block's SAMPLES line (which says its \
                     eyes and columns; the block starts at line {})",
                    b.line
                ))
            })?;
            let (t, x, y, valid) = sample(&f, &lay, prescaler, n)?;
            if t < prev {
                return Err(invalid(format!(
                    "line {n}: time goes backwards ({t} us after {prev} us)"
                )));
            }
            prev = t;
            if b.wanted {
                if let (Some(end), Some(&last)) = (gap_at.take(), tr.t_us.last()) {
                    // Between blocks the tracker did not record: no gaze there.
                    tr.push(end.clamp(last, t), f64::NAN, f64::NAN, false);
                }
                tr.push(t, x, y, valid);
            }
            continue;
        }
        match head {
            "MSG" => {
                in_msg = true;
                if f.len() < 2 {
                    return Err(invalid(format!("line {n}: MSG without a time")));
                }
                ms(f[1], n)?;
                // An integer before the text is the message's time offset.
                let at = if f.get(2).is_some_and(|s| s.parse::<i64>().is_ok()) {
                    3
                } else {
                    2
                };
                match f.get(at) {
                    Some(&"GAZE_COORDS") => gaze_coords = Some(coords(f[at], &f[at + 1..], n)?),
                    Some(&"DISPLAY_COORDS") => {
                        display_coords = Some(coords(f[at], &f[at + 1..], n)?)
                    }
                    _ => {}
                }
            }
            "START" => {
                if let Some(b) = &block {
                    return Err(invalid(format!(
                        "line {n}: START inside the block that starts at line {} (no END)",
                        b.line
                    )));
                }
                ms(f.get(1).copied().unwrap_or(""), n)?;
                let wanted = opts.block.is_none_or(|k| k == blocks);
                // Each block's header says its own (edf2asc writes PRESCALER after each START).
                prescaler = 1.0;
                block = Some(Block {
                    index: blocks,
                    line: n,
                    wanted,
                    eyes: eyes_named(&f),
                    layout: None,
                    open_blink: [None; 2],
                });
                blocks += 1;
            }
            "END" => {
                let Some(b) = block.take() else {
                    return Err(invalid(format!("line {n}: END without a START")));
                };
                let t = ms(f.get(1).copied().unwrap_or(""), n)?;
                if t < prev {
                    return Err(invalid(format!(
                        "line {n}: END at {t} us is before the block's last sample ({prev} us)"
                    )));
                }
                if b.wanted {
                    for s in b.open_blink.into_iter().flatten() {
                        blinks.push((s, t));
                    }
                    gap_at = Some(t);
                }
            }
            "SAMPLES" => {
                let Some(b) = block.as_mut() else {
                    skipped.add(n);
                    continue;
                };
                b.layout = Some(layout(&f, n)?);
            }
            "PRESCALER" => {
                let p = f.get(1).and_then(|s| s.parse::<f64>().ok());
                prescaler = p.filter(|p| p.is_finite() && *p > 0.0).ok_or_else(|| {
                    invalid(format!(
                        "line {n}: PRESCALER needs a positive number, got '{}'",
                        f.get(1).unwrap_or(&"")
                    ))
                })?;
            }
            // Documented header and event lines that hold nothing rrm reads.
            "VPRESCALER" | "PUPIL" | "EVENTS" | "INPUT" | "BUTTON" | "SFIX" | "SSACC" => {}
            "SBLINK" | "EFIX" | "ESACC" | "EBLINK" => {
                let Some(b) = block.as_mut() else {
                    skipped.add(n);
                    continue;
                };
                let need = if head == "SBLINK" { 3 } else { 4 };
                if f.len() < need {
                    return Err(invalid(format!(
                        "line {n}: {head} needs {need} fields (eye and times), got {}",
                        f.len()
                    )));
                }
                let e = eye(f[1], n, head)?;
                if !b.eyes[e as usize] {
                    return Err(invalid(format!(
                        "line {n}: {head} of the {} eye in a block recording {} (line {})",
                        e.name(),
                        describe_eyes(b.eyes),
                        b.line
                    )));
                }
                let s = ms(f[2], n)?;
                if head == "SBLINK" {
                    b.open_blink[e as usize] = Some(s);
                    continue;
                }
                let end = ms(f[3], n)?;
                if end < s {
                    return Err(invalid(format!(
                        "line {n}: {head} ends at {} before it starts at {}",
                        f[3], f[2]
                    )));
                }
                let kind = match head {
                    "EFIX" => EventKind::Fixation,
                    "ESACC" => EventKind::Saccade,
                    _ => {
                        b.open_blink[e as usize] = None;
                        if b.wanted {
                            blinks.push((s, end));
                        }
                        EventKind::Blink
                    }
                };
                if b.wanted {
                    events.push(Event {
                        kind,
                        eye: e,
                        start_us: s,
                        end_us: end,
                        block: b.index,
                    });
                }
            }
            _ => skipped.add(n),
        }
    }
    // A file cut off inside a block: what it has is read, a blink left open runs to its end.
    if let Some(b) = block.filter(|b| b.wanted) {
        for s in b.open_blink.into_iter().flatten() {
            blinks.push((s, i64::MAX));
        }
    }
    if let Some(k) = opts.block.filter(|&k| k >= blocks) {
        return Err(invalid(format!(
            "block {k} asked for, but the file has {blocks} recording block(s) (START ... END)"
        )));
    }
    if blocks == 0 {
        return Err(invalid(format!(
            "no gaze samples in this eyelink file: it has no recording block (START ... END){}",
            skipped.note()
        )));
    }
    for (s, e) in blinks {
        invalidate(&mut tr, s, e);
    }
    events.sort_by_key(|e| (e.start_us, e.eye as u8));
    Ok(Asc {
        trace: tr,
        events,
        screen_px: gaze_coords.or(display_coords),
        blocks,
        skipped,
    })
}

fn describe_eyes(eyes: [bool; 2]) -> &'static str {
    match eyes {
        [true, true] => "LEFT and RIGHT",
        [true, false] => "LEFT",
        [false, true] => "RIGHT",
        [false, false] => "no eye",
    }
}

/// A block's `SAMPLES <type> <eyes> <options>` line.
fn layout(f: &[&str], n: usize) -> Result<Layout> {
    match f.get(1).copied() {
        Some("GAZE") => {}
        Some(t @ ("HREF" | "PUPIL")) => {
            let what = if t == "HREF" {
                "head-referenced angles"
            } else {
                "raw camera coordinates"
            };
            return Err(invalid(format!(
                "line {n}: the samples are {t} data ({what}), not screen pixels; rrm reads \
                 SAMPLES GAZE (convert the EDF with edf2asc's default gaze output, -sg)"
            )));
        }
        t => {
            return Err(invalid(format!(
                "line {n}: SAMPLES names data type '{}'; expected GAZE, HREF or PUPIL",
                t.unwrap_or("")
            )))
        }
    }
    let eyes = eyes_named(f);
    if eyes == [false, false] {
        return Err(invalid(format!(
            "line {n}: SAMPLES names neither LEFT nor RIGHT"
        )));
    }
    Ok(Layout {
        eyes,
        vel: f.contains(&"VEL"),
        res: f.contains(&"RES"),
        input: f.contains(&"INPUT"),
        htarget: f.contains(&"HTARGET"),
        line: n,
    })
}

/// A sample line: its time, the mean of the eyes with a position, and whether it has one.
fn sample(f: &[&str], lay: &Layout, prescaler: f64, n: usize) -> Result<(i64, f64, f64, bool)> {
    let need = lay.numeric();
    if f.len() < need {
        return Err(invalid(format!(
            "line {n}: a {} sample (SAMPLES at line {}) needs {need} numeric fields, got {}",
            lay.describe(),
            lay.line,
            f.len()
        )));
    }
    let t = ms(f[0], n)?;
    let (mut sx, mut sy, mut k) = (0.0, 0.0, 0.0);
    for e in 0..lay.n_eyes() {
        let x = value(f[1 + 3 * e], n, "gaze coordinate")?;
        let y = value(f[2 + 3 * e], n, "gaze coordinate")?;
        value(f[3 + 3 * e], n, "pupil size")?;
        if x.is_finite() && y.is_finite() {
            (sx, sy, k) = (sx + x / prescaler, sy + y / prescaler, k + 1.0);
        }
    }
    for s in &f[1 + 3 * lay.n_eyes()..need] {
        value(s, n, "velocity or resolution")?;
    }
    check_tail(&f[need..], lay, n)?;
    let (x, y) = if k > 0.0 {
        (sx / k, sy / k)
    } else {
        (f64::NAN, f64::NAN)
    };
    // Two huge eyes can sum past f64's range: no position either.
    Ok((t, x, y, x.is_finite() && y.is_finite()))
}

/// The fields after the numeric columns: the input port (INPUT), the CR flags, and in remote
/// mode (HTARGET) the target's x, y, distance and flags. Anything else is an error.
fn check_tail(tail: &[&str], lay: &Layout, n: usize) -> Result<()> {
    let mut rest = tail;
    let unexpected = |s: &str, want: &str| {
        invalid(format!(
            "line {n}: '{s}' where a {} sample (SAMPLES at line {}) has {want}",
            lay.describe(),
            lay.line
        ))
    };
    if lay.input {
        let (s, r) = rest
            .split_first()
            .ok_or_else(|| unexpected("", "the input port"))?;
        value(s, n, "input port value")?;
        rest = r;
    }
    let cr = if lay.n_eyes() == 2 {
        CR_FLAGS_BINO
    } else {
        CR_FLAGS_MONO
    };
    // edf2asc -nflags leaves the flags out.
    if rest.first().is_some_and(|s| is_flags(s, cr)) {
        rest = &rest[1..];
    }
    if lay.htarget && !rest.is_empty() {
        if rest.len() < REMOTE_VALUES + 1 {
            return Err(unexpected(rest[0], "the target's x, y, distance and flags"));
        }
        for s in &rest[..REMOTE_VALUES] {
            value(s, n, "remote target value")?;
        }
        if !is_flags(rest[REMOTE_VALUES], REMOTE_FLAGS) {
            return Err(unexpected(rest[REMOTE_VALUES], "13 remote flag characters"));
        }
        rest = &rest[REMOTE_VALUES + 1..];
    }
    match rest.first() {
        None => Ok(()),
        Some(s) => Err(unexpected(s, "no further field")),
    }
}

#[cfg(test)]
mod tests {
    use super::super::{parse_with, Event, EventKind, Eye, Options, RecordFormat, Recording};
    use crate::error::Result;

    fn read(text: &str) -> Result<Recording> {
        parse_with(text, RecordFormat::EyelinkAsc, &Options::default())
    }

    fn read_block(text: &str, block: Option<usize>) -> Result<Recording> {
        let opts = Options {
            block,
            ..Options::default()
        };
        parse_with(text, RecordFormat::EyelinkAsc, &opts)
    }

    fn err(text: &str) -> String {
        read(text).unwrap_err().to_string()
    }

    /// One sample line variant of the manual's 4.9.2: which eyes, which optional columns.
    #[derive(Debug, Clone, Copy, Default)]
    struct Variant {
        left: bool,
        right: bool,
        vel: bool,
        res: bool,
        input: bool,
        cr: bool,
        remote: bool,
        prescaler: u32,
    }

    const RATE_MS: i64 = 2;
    const T0: i64 = 5000;

    /// Where sample `i` of eye `e` is, or None when that eye is lost (every 5th left, every
    /// 7th right: some samples have one eye, every 35th none).
    fn eye_at(i: usize, e: usize) -> Option<(f64, f64)> {
        let lost = if e == 0 { i % 5 == 3 } else { i % 7 == 4 };
        (!lost).then_some((100.25 + i as f64 + 2.0 * e as f64, 300.5 - i as f64))
    }

    /// A sample's time (us) and position, None where it is invalid.
    type Expected = (i64, Option<(f64, f64)>);

    /// An ASC text of `n` samples of one block as edf2asc writes it, with its header lines, a
    /// calibration report, messages, input and button lines and events between the samples;
    /// and the (time, position) each sample means.
    fn generate(v: Variant, n: usize) -> (String, Vec<Expected>) {
        let eyes: Vec<usize> = [v.left, v.right]
            .iter()
            .enumerate()
            .filter_map(|(e, &on)| on.then_some(e))
            .collect();
        let names = eyes
            .iter()
            .map(|&e| if e == 0 { "LEFT" } else { "RIGHT" })
            .collect::<Vec<_>>()
            .join("\t");
        let p = f64::from(v.prescaler.max(1));
        let mut opts = String::new();
        for (on, k) in [(v.vel, "\tVEL"), (v.res, "\tRES")] {
            if on {
                opts += k;
            }
        }
        let mut tail = String::new();
        for (on, k) in [(v.input, "\tINPUT"), (v.remote, "\tHTARGET")] {
            if on {
                tail += k;
            }
        }
        let mut s = format!(
            "** CONVERTED FROM D:\\rec.edf using edfapi 4.2.1 Jan 1 2020\n\
             ** DATE: Tue Dec 22 07:00:00 2026\n** TYPE: EDF_FILE BINARY EVENT SAMPLE TAGGED\n\
             \n\
             MSG\t{t}\t!CAL \n\
             >>>>>>> CALIBRATION (HV9,P-CR) FOR LEFT: <<<<<<<<<\n\
             MSG\t{t}\t!CAL Calibration points:  \n\
             MSG\t{t}\t!CAL -27.2, -50.3         0,     0 \n\
             MSG\t{t}\t!CAL Corner correction:\n\
             \x20 4.9577e-05, -1.1113e-05 \n\
             \x20-2.9447e-05, -4.0225e-05 \n\
             \t1.2345e-05,  3.3e-06\n\
             MSG\t{t}\t!CAL VALIDATION HV9 L LEFT  GOOD ERROR 0.31 avg. 0.62 max  OFFSET 0.13 deg.\n\
             MSG\t{t}\tDISPLAY_COORDS = 0 0 1279 1023\n\
             MSG\t{t}\tRECCFG CR 500 2 1 {lr}\n\
             MSG\t{t}\tGAZE_COORDS 0.00 0.00 1279.00 1023.00\n\
             START\t{t0} \t{names}\tSAMPLES\tEVENTS\n\
             PRESCALER\t{pre}\nVPRESCALER\t1\nPUPIL\tAREA\n\
             EVENTS\tGAZE\t{names}\tRATE\t 500.00\tTRACKING\tCR\tFILTER\t2\n\
             SAMPLES\tGAZE\t{names}{opts}\tRATE\t 500.00\tTRACKING\tCR\tFILTER\t2{tail}\n",
            t = T0 - 100,
            t0 = T0,
            pre = v.prescaler.max(1),
            lr = if eyes.len() == 2 { "LR" } else { "L" },
        );
        let mut want = Vec::new();
        for i in 0..n {
            let t = T0 + RATE_MS * i as i64;
            match i {
                3 => s += &format!("MSG\t{t} -8 TRIAL_VAR rt 250\n"),
                4 => s += &format!("INPUT\t{t}\t127\nBUTTON\t{t}\t1\t1\n"),
                5 => s += &format!("MSG\t{t}\tTRIAL 2 of 9\n   a message's further line\n"),
                _ => {}
            }
            let mut line = t.to_string();
            let mut sum = (0.0, 0.0, 0.0);
            for &e in &eyes {
                match eye_at(i, e) {
                    Some((x, y)) => {
                        line += &format!("\t{:8.2}\t{:8.2}\t  912.0", x * p, y * p);
                        sum = (sum.0 + x, sum.1 + y, sum.2 + 1.0);
                    }
                    None => line += "\t   .\t   .\t    0.0",
                }
            }
            if v.vel {
                for &e in &eyes {
                    line += if eye_at(i, e).is_some() {
                        "\t  -12.5\t   30.1"
                    } else {
                        "\t    .\t    ."
                    };
                }
            }
            if v.res {
                line += "\t   38.60\t   38.80";
            }
            if v.input {
                line += "\t  127.0";
            }
            if v.cr {
                line += "\t";
                line += match (eyes.len(), i % 3) {
                    (1, 0) => "...",
                    (1, 1) => ".C.",
                    (1, _) => "I.R",
                    (_, 0) => ".....",
                    (_, 1) => "C.R..",
                    _ => "I..C.",
                };
            }
            if v.remote {
                line += if i % 4 == 0 {
                    "\t .\t .\t .\tM............"
                } else {
                    "\t -3040\t -2180\t  650.7\t............."
                };
            }
            s += &line;
            s += "\n";
            let pos = (sum.2 > 0.0).then(|| (sum.0 / sum.2, sum.1 / sum.2));
            want.push((t * 1000, pos));
        }
        // Events of each recorded eye: a fixation over the first half, a saccade, a blink at
        // the end (its samples hold positions, and are invalid all the same).
        let at = |i: usize| T0 + RATE_MS * i as i64;
        let h = n / 2;
        for &e in &eyes {
            let l = if e == 0 { "L" } else { "R" };
            s += &format!(
                "EFIX {l}   {}\t{}\t{}\t  120.5\t  300.2\t   912\n",
                at(0),
                at(h - 1),
                at(h - 1) - at(0) + RATE_MS
            );
            s += &format!(
                "ESACC {l}  {}\t{}\t{}\t  110.0\t  290.0\t  130.0\t  280.0\t   1.05\t    90\n",
                at(h),
                at(h + 2),
                3 * RATE_MS
            );
            s += &format!("SBLINK {l} {}\n", at(n - 2));
        }
        s += &format!("END\t{}\tSAMPLES\tEVENTS\tRES\t  38.60\t  38.80\n", at(n));
        s += &format!("MSG\t{}\tTRIAL_RESULT 0\n", at(n) + 5);
        // Blinks are open at END: samples from their start on are invalid.
        for w in &mut want[n - 2..] {
            w.1 = None;
        }
        (s, want)
    }

    fn check_variant(v: Variant) {
        let n = 40;
        let (text, want) = generate(v, n);
        let r = read(&text).unwrap_or_else(|e| panic!("{v:?}: {e}\n{text}"));
        let t = &r.trace;
        assert_eq!(t.len(), n, "{v:?}: one sample per sample line");
        assert_eq!(r.screen_px, Some((1280.0, 1024.0)), "{v:?}");
        assert_eq!(r.skipped.count, 0, "{v:?}: {:?}", r.skipped);
        for (i, &(tw, pos)) in want.iter().enumerate() {
            assert_eq!(t.t_us[i], tw, "{v:?} sample {i}");
            assert_eq!(t.valid[i], pos.is_some(), "{v:?} sample {i}");
            if let Some((x, y)) = pos {
                assert!(
                    (t.x[i] - x).abs() < 1e-9 && (t.y[i] - y).abs() < 1e-9,
                    "{v:?} sample {i}: ({}, {}) for ({x}, {y})",
                    t.x[i],
                    t.y[i]
                );
            }
        }
        let eyes: Vec<Eye> = [(v.left, Eye::Left), (v.right, Eye::Right)]
            .iter()
            .filter_map(|&(on, e)| on.then_some(e))
            .collect();
        let us = |i: usize| (T0 + RATE_MS * i as i64) * 1000;
        let mut want_ev = Vec::new();
        for (kind, s, e) in [
            (EventKind::Fixation, us(0), us(n / 2 - 1)),
            (EventKind::Saccade, us(n / 2), us(n / 2 + 2)),
        ] {
            for &eye in &eyes {
                want_ev.push(Event {
                    kind,
                    eye,
                    start_us: s,
                    end_us: e,
                    block: 0,
                });
            }
        }
        // The open blinks are no events: the file has no EBLINK with their end.
        assert_eq!(r.events.as_deref(), Some(&want_ev[..]), "{v:?}");
    }

    #[test]
    fn every_sample_line_variant_of_the_manual_reads_to_its_positions_and_events() {
        let mut n = 0;
        for eyes in [(true, false), (false, true), (true, true)] {
            for bits in 0..32u32 {
                let v = Variant {
                    left: eyes.0,
                    right: eyes.1,
                    vel: bits & 1 != 0,
                    res: bits & 2 != 0,
                    input: bits & 4 != 0,
                    cr: bits & 8 != 0,
                    remote: bits & 16 != 0,
                    prescaler: 1,
                };
                check_variant(v);
                n += 1;
            }
        }
        assert_eq!(n, 96);
        // Integer data with a prescaler (not edf2asc's, which writes 1): positions divided.
        check_variant(Variant {
            left: true,
            right: true,
            cr: true,
            prescaler: 10,
            ..Variant::default()
        });
    }

    const BINO: Variant = Variant {
        left: true,
        right: true,
        vel: false,
        res: false,
        input: false,
        cr: true,
        remote: false,
        prescaler: 1,
    };

    #[test]
    fn several_blocks_read_one_by_index_or_all_with_the_gaps_invalid() {
        let (a, _) = generate(BINO, 20);
        let (b, _) = generate(BINO, 10);
        // The second recording 10 s later on the tracker clock.
        let b = b
            .replace("\n5", "\n15")
            .replace("\t5", "\t15")
            .replace(" 5", " 15");
        let both = format!("{a}{b}");
        let all = read(&both).unwrap();
        assert_eq!(all.blocks, 2);
        // 20 + 10 sample lines, and one invalid sample at the first block's END time.
        let t = &all.trace;
        assert_eq!(t.len(), 31);
        assert_eq!(t.t_us[20], (T0 + 20 * RATE_MS) * 1000);
        assert!(!t.valid[20] && t.x[20].is_nan());
        assert_eq!(t.t_us[21], (10_000 + T0) * 1000);
        let ev = all.events.unwrap();
        assert_eq!(ev.iter().filter(|e| e.block == 1).count(), 4);
        assert!(ev.windows(2).all(|w| w[0].start_us <= w[1].start_us));
        let second = read_block(&both, Some(1)).unwrap();
        assert_eq!(second.trace.len(), 10);
        assert_eq!(second.trace.t_us, t.t_us[21..].to_vec());
        assert_eq!(second.events.unwrap().len(), 4);
        assert_eq!(read_block(&both, Some(0)).unwrap().trace.t_us, t.t_us[..20]);
        // A block without samples (events only, edf2asc -ns) leaves no gap to mark.
        let r = read(&format!("START 10 LEFT EVENTS\nEND 20\n{a}")).unwrap();
        assert_eq!((r.blocks, r.trace.len()), (2, 20));
        assert!(r.trace.valid[0]);
        let e = read_block(&both, Some(2)).unwrap_err().to_string();
        assert!(
            e.contains("block 2 asked for") && e.contains("2 recording block"),
            "{e}"
        );
    }

    #[test]
    fn samples_outside_blocks_and_unknown_lines_are_skipped_and_counted() {
        let (a, _) = generate(BINO, 20);
        // A stray number line before the block, an unknown keyword inside it.
        let text = format!(
            "1 2 3 4 5 6 7\n{}",
            a.replace("INPUT\t", "FUTURE_EVENT 1\nINPUT\t")
        );
        let r = read(&text).unwrap();
        assert_eq!(r.trace.len(), 20);
        assert_eq!(r.skipped.count, 2);
        let unknown = text.lines().position(|l| l.starts_with("FUTURE")).unwrap() + 1;
        assert_eq!(r.skipped.first_lines, vec![1, unknown]);
        // A file of samples without blocks (edf2asc -s) is not read: it says no eye nor type.
        let e = err("1000 1 2 3\n1001 1 2 3\n");
        assert!(
            e.contains("no recording block") && e.contains("2 line(s) skipped"),
            "{e}"
        );
        assert!(e.contains("first at line 1, 2"), "{e}");
    }

    #[test]
    fn href_and_pupil_samples_are_refused_by_name() {
        let (a, _) = generate(BINO, 10);
        for (t, what) in [("HREF", "head-referenced"), ("PUPIL", "raw camera")] {
            let e = err(&a.replace("SAMPLES\tGAZE", &format!("SAMPLES\t{t}")));
            assert!(e.contains(&format!("{t} data ({what}")), "{e}");
            assert!(e.contains("not screen pixels"), "{e}");
        }
        let e = err(&a.replace("SAMPLES\tGAZE", "SAMPLES\tRAW"));
        assert!(e.contains("expected GAZE, HREF or PUPIL"), "{e}");
    }

    #[test]
    fn screens_from_either_message_with_offsets_and_equals_signs() {
        let block = "START 10 LEFT SAMPLES\nSAMPLES GAZE LEFT\n10 1 2 3\nEND 11\n";
        let screen = |msgs: &str| read(&format!("{msgs}{block}")).unwrap().screen_px;
        assert_eq!(
            screen("MSG 5 DISPLAY_COORDS 0 0 1919 1079\n"),
            Some((1920.0, 1080.0))
        );
        assert_eq!(
            screen("MSG 5 DISPLAY_COORDS = 0 0 1919 1079\n"),
            Some((1920.0, 1080.0))
        );
        assert_eq!(
            screen("MSG 5 -8 DISPLAY_COORDS 0 0 799 599\n"),
            Some((800.0, 600.0))
        );
        // The tracker's gaze space wins over the application's display.
        let both =
            "MSG 5 GAZE_COORDS 0.00 0.00 1023.00 767.00\nMSG 6 DISPLAY_COORDS 0 0 1919 1079\n";
        assert_eq!(screen(both), Some((1024.0, 768.0)));
        assert_eq!(screen("MSG 5 TRIAL 1\n"), None);
        let e = err(&format!("MSG 1 DISPLAY_COORDS = 0 0 x 1079\n{block}"));
        assert!(
            e.contains("line 1: DISPLAY_COORDS 'x' is not a number"),
            "{e}"
        );
        let e = err(&format!("MSG 1 GAZE_COORDS 0 0 1919\n{block}"));
        assert!(e.contains("needs left, top, right and bottom"), "{e}");
        let e = err(&format!("MSG 1 DISPLAY_COORDS -inf 0 1919 1079\n{block}"));
        assert!(e.contains("infinite screen"), "{e}");
    }

    #[test]
    fn malformed_lines_inside_a_block_name_the_line_and_what_was_expected() {
        let head = "START 10 LEFT RIGHT SAMPLES EVENTS\nSAMPLES GAZE LEFT RIGHT VEL RATE 500\n";
        let at = |body: &str| err(&format!("{head}{body}END 100\n"));
        let e = at("10 1 2 3 4 5 6 1 1 1\n");
        assert!(
            e.contains("line 3: a binocular VEL sample (SAMPLES at line 2) needs 11"),
            "{e}"
        );
        let e = at("10 1 2 3 4 5 6 1 1 1 1 .....\n11 1 2 3 4 5 6 1 1 1 1 ..... 42\n");
        assert!(
            e.contains("line 4: '42' where a binocular VEL sample"),
            "{e}"
        );
        assert!(at("10 x 2 3 4 5 6 1 1 1 1\n").contains("'x' is not a gaze coordinate"));
        assert!(at("11 1 2 3 4 5 6 1 1 1 1\n10 1 2 3 4 5 6 1 1 1 1\n").contains("backwards"));
        let e = err("START 10 LEFT SAMPLES\n10 1 2 3\n");
        assert!(
            e.contains("line 2: a sample line before its block's SAMPLES line"),
            "{e}"
        );
        let e = at("EBLINK R 50 40 1\n");
        assert!(
            e.contains("line 3: EBLINK ends at 40 before it starts at 50"),
            "{e}"
        );
        assert!(at("EFIX X 1 2 3\n").contains("names eye 'X'; expected L or R"));
        let e = err("START 10 LEFT SAMPLES\nSAMPLES GAZE LEFT\nESACC R 10 12 3\nEND 20\n");
        assert!(
            e.contains("line 3: ESACC of the right eye in a block recording LEFT"),
            "{e}"
        );
        assert!(err("START 1 LEFT\nSTART 2 LEFT\n").contains("line 2: START inside the block"));
        assert!(err("END 5\n").contains("line 1: END without a START"));
        assert!(err("START 1 LEFT\nEND 2\n").contains("no gaze samples"));
    }

    /// Issue 43's three files, cut down: (a) a monocular 1000 Hz recording whose calibration
    /// report's continuation rows (numbers, indented) were read as short samples; (b) a
    /// binocular 500 Hz one with `DISPLAY_COORDS = ...`; (c) an HREF one, accepted with the
    /// report's numbers as samples and angles as pixels.
    #[test]
    fn the_three_misread_recordings_of_issue_43() {
        let report = "MSG\t990 !CAL Corner correction:\n  4.9577e-05, -1.1113e-05 \n\
                      \x20-2.9447e-05, -4.0225e-05 \n  1.0e-05,  2.0e-05 \n";
        let mono = format!(
            "{report}START\t1000 \tLEFT\tSAMPLES\tEVENTS\n\
             SAMPLES\tGAZE\tLEFT\tRATE\t1000.00\tTRACKING\tCR\tFILTER\t2\n\
             1000\t 512.0\t 384.0\t 1000.0\t...\n{report}1001\t 513.0\t 385.0\t 1000.0\t...\n\
             END\t1002 \tSAMPLES\tEVENTS\tRES\t 40.0\t 40.0\n"
        );
        let r = read(&mono).unwrap();
        assert_eq!(
            (r.trace.x.clone(), r.trace.valid.clone()),
            (vec![512.0, 513.0], vec![true; 2])
        );
        assert_eq!(r.skipped.count, 0);
        let bino = "MSG\t1990 DISPLAY_COORDS = 0 0 1919 1079\n\
                    START\t2000 \tLEFT\tRIGHT\tSAMPLES\tEVENTS\n\
                    SAMPLES\tGAZE\tLEFT\tRIGHT\tRATE\t 500.00\tTRACKING\tCR\tFILTER\t2\n\
                    2000\t 900.0\t 500.0\t 800.0\t 910.0\t 500.0\t 800.0\t.....\n\
                    END\t2002 \tSAMPLES\tEVENTS\tRES\t 40.0\t 40.0\n";
        let r = read(bino).unwrap();
        assert_eq!((r.screen_px, r.trace.x[0]), (Some((1920.0, 1080.0)), 905.0));
        let href = mono
            .replace("SAMPLES\tGAZE", "SAMPLES\tHREF")
            .replace("512.0", "-3600.0");
        let e = err(&href);
        assert!(e.contains("line 6: the samples are HREF data"), "{e}");
    }

    /// Found by tests/suite/cpu/fuzz_parsers.rs: an END before its block's samples closed a blink left
    /// open before it started, and slicing the samples it covers panicked.
    #[test]
    fn an_end_before_the_blocks_samples_or_its_blink_is_refused_or_covers_nothing() {
        let e = err("START 2000 LEFT\nSAMPLES GAZE LEFT\n2000 10 20 800\nSBLINK L 2004\nEND 0\n");
        assert!(
            e.contains("line 5: END at 0 us is before the block's last sample"),
            "{e}"
        );
        let r =
            read("START 2000 LEFT\nSAMPLES GAZE LEFT\n2000 10 20 800\nSBLINK L 2004\nEND 2001\n");
        assert_eq!(r.unwrap().trace.valid, vec![true]);
    }

    /// Found by tests/suite/cpu/fuzz_parsers.rs: two eyes' huge coordinates averaged to an infinite
    /// valid sample.
    #[test]
    fn infinite_means_are_not_valid() {
        let asc = "START 1000 LEFT RIGHT\nSAMPLES GAZE LEFT RIGHT\n\
                   1000 1e308 1 0 1e308 1 0\n1001 1 1 0 3 1 0\nEND 1002\n";
        let t = read(asc).unwrap().trace;
        assert_eq!(t.valid, vec![false, true]);
        assert_eq!(t.x[1], 2.0);
    }
}
