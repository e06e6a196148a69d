//! Recorded gaze files of real trackers, besides rrm's own CSV (`replay.rs`): an EyeLink ASC
//! file's samples (edf2asc's text) and Pupil Player's exports (`gaze_positions.csv`, and
//! `gaze_positions_on_surface_NAME.csv` of the surface tracker). Each becomes a [`Trace`] with
//! its blinks and lost samples invalid; the format is named or detected from the file.
//!
//! - **EyeLink ASC**: sample lines `TIME X Y PUPIL [X Y PUPIL] ...` (ms on the tracker clock;
//!   two eyes when `SAMPLES` names LEFT and RIGHT), `.` for a lost eye; samples between an
//!   `SBLINK` and its `EBLINK` are invalid whatever they hold. Gaze is in screen pixels of
//!   `DISPLAY_COORDS` (a `MSG` line), which give the screen size. Of two eyes the mean of those
//!   valid is taken. Events, messages and other lines are skipped.
//! - **Pupil Player**: `gaze_timestamp` (s, Pupil time), `norm_pos_x`/`norm_pos_y` (or
//!   `x_norm`/`y_norm`, with `on_surf`, on a surface) normalised with the origin bottom-left,
//!   and `confidence`. Coordinates become fractions of the screen with y down; a sample below
//!   the confidence threshold or off its surface is invalid. Rows are sorted by time (Pupil
//!   merges its two eyes' streams, which can interleave by a sample).

use super::replay::{read_text, Trace};
use crate::error::{invalid, Result};
use std::path::Path;

/// A recorded gaze file's format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordFormat {
    /// rrm's CSV: `t_ms`/`t_us`/`t_s`, `x`, `y`, optional `valid`.
    Csv,
    /// An EyeLink EDF converted to text by edf2asc.
    EyelinkAsc,
    /// Pupil Player's `gaze_positions.csv`.
    PupilGaze,
    /// Pupil Player's `gaze_positions_on_surface_NAME.csv`.
    PupilSurface,
}

/// Every format, in the order `detect` tries them.
pub const FORMATS: [RecordFormat; 4] = [
    RecordFormat::Csv,
    RecordFormat::EyelinkAsc,
    RecordFormat::PupilGaze,
    RecordFormat::PupilSurface,
];

impl RecordFormat {
    pub fn name(self) -> &'static str {
        match self {
            RecordFormat::Csv => "csv",
            RecordFormat::EyelinkAsc => "eyelink",
            RecordFormat::PupilGaze => "pupil",
            RecordFormat::PupilSurface => "pupil-surface",
        }
    }

    pub fn parse(name: &str) -> Result<Self> {
        FORMATS
            .into_iter()
            .find(|f| f.name() == name)
            .ok_or_else(|| {
                invalid(format!(
                    "unknown gaze file format '{name}'; choose from {}",
                    FORMATS.map(|f| f.name()).join(", ")
                ))
            })
    }

    /// The format of a file from its first line (and name, for ASC files without a header).
    pub fn detect(path: &Path, text: &str) -> RecordFormat {
        let first = text
            .lines()
            .find(|l| !l.trim().is_empty())
            .unwrap_or("")
            .trim_start_matches('\u{feff}');
        let cols: Vec<&str> = first.split(',').map(str::trim).collect();
        let has = |c: &str| cols.contains(&c);
        if has("x_norm") && has("on_surf") {
            RecordFormat::PupilSurface
        } else if has("norm_pos_x") && has("gaze_timestamp") {
            RecordFormat::PupilGaze
        } else if first.starts_with("**")
            || path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("asc"))
        {
            RecordFormat::EyelinkAsc
        } else {
            RecordFormat::Csv
        }
    }
}

/// A recorded file, read.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    pub trace: Trace,
    pub format: RecordFormat,
    /// The screen in the file's pixels, where the file says (ASC's DISPLAY_COORDS).
    pub screen_px: Option<(f64, f64)>,
}

/// A small EyeLink ASC file (two eyes, a blink, lost samples, the screen): for tests.
pub const EXAMPLE_ASC: &str = "** CONVERTED FROM test.edf\n** DATE: Tue Dec 22 2026\n\
    MSG\t1000 DISPLAY_COORDS 0 0 1919 1079\n\
    START\t1000 \tLEFT\tRIGHT\tSAMPLES\tEVENTS\n\
    SAMPLES\tGAZE\tLEFT\tRIGHT\tRATE\t1000.00\tTRACKING\tCR\tFILTER\t2\n\
    1000\t 100.0\t 200.0\t 900.0\t 110.0\t 210.0\t 910.0\t.....\n\
    1001\t   .\t   .\t    0.0\t 120.0\t 220.0\t 900.0\t.....\n\
    SBLINK R 1002\n\
    1002\t   .\t   .\t    0.0\t 130.0\t 230.0\t 900.0\t.....\n\
    EBLINK R 1002 1003 2\n\
    1003\t 140.0\t 240.0\t 900.0\t 150.0\t 250.0\t 900.0\t.....\n\
    SFIX L 1004\n\
    1004\t   .\t   .\t    0.0\t   .\t   .\t    0.0\t.....\n\
    1005.5\t 160.0\t 260.0\t 900.0\t 170.0\t 270.0\t 900.0\t.....\n\
    END\t1006 \tSAMPLES\tEVENTS\tRES\t 38.0\t 38.0\n";

/// The confidence below which Pupil's samples are invalid (Pupil's own default for its views).
pub const MIN_CONFIDENCE: f64 = 0.6;

/// Reads a recorded gaze file of `format` (None: detected); `min_confidence` applies to Pupil's
/// exports. Errors name the file and the line.
pub fn load(path: &Path, format: Option<RecordFormat>, min_confidence: f64) -> Result<Recording> {
    if !(0.0..=1.0).contains(&min_confidence) {
        return Err(invalid(format!(
            "min_confidence must be in [0, 1], got {min_confidence}"
        )));
    }
    let text = read_text(path)?;
    let format = format.unwrap_or_else(|| RecordFormat::detect(path, &text));
    parse(&text, format, min_confidence).map_err(|e| invalid(format!("{}: {e}", path.display())))
}

/// `load` of a file's text.
pub fn parse(text: &str, format: RecordFormat, min_confidence: f64) -> Result<Recording> {
    let (trace, screen_px) = match format {
        RecordFormat::Csv => (Trace::parse_csv(text)?, None),
        RecordFormat::EyelinkAsc => parse_asc(text)?,
        RecordFormat::PupilGaze | RecordFormat::PupilSurface => {
            (parse_pupil(text, format, min_confidence)?, None)
        }
    };
    if trace.is_empty() {
        return Err(invalid(format!(
            "no gaze samples in this {} file",
            format.name()
        )));
    }
    Ok(Recording {
        trace,
        format,
        screen_px,
    })
}

fn parse_asc(text: &str) -> Result<(Trace, Option<(f64, f64)>)> {
    let mut tr = Trace::default();
    let mut screen = None;
    let mut blinks: Vec<(i64, i64)> = Vec::new();
    let mut open_blink: Option<i64> = None;
    let mut eyes = 1usize;
    let mut prev = i64::MIN;
    let ms = |s: &str, n: usize| -> Result<i64> {
        let v: f64 = s
            .parse()
            .map_err(|_| invalid(format!("line {n}: time '{s}' is not a number")))?;
        if !(0.0..9.0e12).contains(&v) {
            return Err(invalid(format!(
                "line {n}: time {s} is not a plausible timestamp"
            )));
        }
        Ok((v * 1e3).round() as i64)
    };
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let f: Vec<&str> = line.split_whitespace().collect();
        let Some(&head) = f.first() else { continue };
        if head.as_bytes()[0].is_ascii_digit() {
            // TIME then per eye X Y PUPIL; further columns (velocity, resolution, flags) follow.
            let need = 1 + 3 * eyes;
            if f.len() < need {
                return Err(invalid(format!(
                    "line {n}: a sample of {eyes} eye(s) needs {need} fields, got {}",
                    f.len()
                )));
            }
            let t = ms(head, n)?;
            if t < prev {
                return Err(invalid(format!(
                    "line {n}: time goes backwards ({t} us after {prev} us)"
                )));
            }
            prev = t;
            let (mut sx, mut sy, mut k) = (0.0, 0.0, 0.0);
            for e in 0..eyes {
                let (x, y) = (coord(f[1 + 3 * e], n)?, coord(f[2 + 3 * e], n)?);
                if x.is_finite() && y.is_finite() {
                    (sx, sy, k) = (sx + x, sy + y, k + 1.0);
                }
            }
            let (x, y) = if k > 0.0 {
                (sx / k, sy / k)
            } else {
                (f64::NAN, f64::NAN)
            };
            // Two huge eyes can sum past f64's range: no position either.
            tr.push(t, x, y, x.is_finite() && y.is_finite());
            continue;
        }
        match head {
            "SAMPLES" => {
                let left = f.contains(&"LEFT");
                let right = f.contains(&"RIGHT");
                eyes = if left && right { 2 } else { 1 };
            }
            "SBLINK" if f.len() >= 3 => open_blink = Some(ms(f[2], n)?),
            "EBLINK" if f.len() >= 4 => {
                blinks.push((ms(f[2], n)?, ms(f[3], n)?));
                open_blink = None;
            }
            "MSG" if f.len() >= 7 && f[2] == "DISPLAY_COORDS" => {
                let c = |j: usize| -> Result<f64> {
                    f[j].parse().map_err(|_| {
                        invalid(format!(
                            "line {n}: DISPLAY_COORDS '{}' is not a number",
                            f[j]
                        ))
                    })
                };
                let (l, t, r, b) = (c(3)?, c(4)?, c(5)?, c(6)?);
                // Inclusive pixel bounds: 0 0 1919 1079 is a 1920 x 1080 screen.
                let (w, h) = (r - l + 1.0, b - t + 1.0);
                if !(r > l && b > t && w.is_finite() && h.is_finite()) {
                    return Err(invalid(format!(
                        "line {n}: DISPLAY_COORDS give an empty or infinite screen"
                    )));
                }
                screen = Some((w, h));
            }
            _ => {}
        }
    }
    // A recording that ends inside a blink: invalid to its end.
    if let Some(s) = open_blink {
        blinks.push((s, i64::MAX));
    }
    for (s, e) in blinks {
        let from = tr.t_us.partition_point(|&t| t < s);
        let to = tr.t_us.partition_point(|&t| t <= e);
        // An EBLINK that ends before it starts (a corrupt file) covers nothing.
        for v in &mut tr.valid[from..to.max(from)] {
            *v = false;
        }
    }
    Ok((tr, screen))
}

/// An ASC coordinate: `.` (no data) is NaN.
fn coord(s: &str, n: usize) -> Result<f64> {
    if s == "." {
        return Ok(f64::NAN);
    }
    s.parse()
        .map_err(|_| invalid(format!("line {n}: '{s}' is not a gaze coordinate")))
}

fn parse_pupil(text: &str, format: RecordFormat, min_confidence: f64) -> Result<Trace> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or_else(|| invalid("empty file"))?;
    let cols: Vec<&str> = header
        .trim_start_matches('\u{feff}')
        .split(',')
        .map(str::trim)
        .collect();
    let surface = format == RecordFormat::PupilSurface;
    let (xn, yn) = if surface {
        ("x_norm", "y_norm")
    } else {
        ("norm_pos_x", "norm_pos_y")
    };
    let mut want = vec!["gaze_timestamp", xn, yn, "confidence"];
    if surface {
        want.push("on_surf");
    }
    let idx: Vec<usize> = want
        .iter()
        .map(|w| {
            cols.iter().position(|c| c == w).ok_or_else(|| {
                invalid(format!(
                    "a {} export needs a column '{w}'; the header is '{header}'",
                    format.name()
                ))
            })
        })
        .collect::<Result<_>>()?;
    let mut rows: Vec<(i64, f64, f64, bool)> = Vec::new();
    for (i, line) in lines {
        let n = i + 1;
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let get = |k: usize| -> Result<&str> {
            f.get(idx[k]).copied().ok_or_else(|| {
                invalid(format!(
                    "line {n}: {} fields, expected {}",
                    f.len(),
                    cols.len()
                ))
            })
        };
        let num = |k: usize| -> Result<f64> {
            let s = get(k)?;
            if s.is_empty() {
                return Ok(f64::NAN);
            }
            s.parse().map_err(|_| {
                invalid(format!(
                    "line {n}: '{s}' in column {} is not a number",
                    want[k]
                ))
            })
        };
        let t = num(0)?;
        if !(t.is_finite() && t.abs() < 9.0e9) {
            return Err(invalid(format!(
                "line {n}: gaze_timestamp {t} is not plausible"
            )));
        }
        let (x, y, conf) = (num(1)?, num(2)?, num(3)?);
        let on = !surface
            || match get(4)?.to_ascii_lowercase().as_str() {
                "true" | "1" => true,
                "false" | "0" => false,
                s => {
                    return Err(invalid(format!(
                        "line {n}: on_surf must be True or False, got '{s}'"
                    )))
                }
            };
        let valid = on && conf >= min_confidence && x.is_finite() && y.is_finite();
        rows.push(((t * 1e6).round() as i64, x, 1.0 - y, valid));
    }
    rows.sort_by_key(|r| r.0);
    let mut tr = Trace::with_capacity(rows.len());
    tr.normalised = true;
    for (t, x, y, v) in rows {
        tr.push(t, x, y, v);
    }
    Ok(tr)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ASC: &str = EXAMPLE_ASC;

    #[test]
    fn reads_eyelink_samples_blinks_and_screen() {
        let r = parse(ASC, RecordFormat::EyelinkAsc, MIN_CONFIDENCE).unwrap();
        assert_eq!(r.screen_px, Some((1920.0, 1080.0)));
        let t = &r.trace;
        assert_eq!(
            t.t_us,
            vec![1_000_000, 1_001_000, 1_002_000, 1_003_000, 1_004_000, 1_005_500]
        );
        // Both eyes averaged; one eye when the other is lost; blink and no-data samples invalid.
        assert_eq!(t.valid, vec![true, true, false, false, false, true]);
        assert_eq!((t.x[0], t.y[0]), (105.0, 205.0));
        assert_eq!((t.x[1], t.y[1]), (120.0, 220.0));
        assert!(!t.normalised);
        assert_eq!(
            RecordFormat::detect(Path::new("x.txt"), ASC),
            RecordFormat::EyelinkAsc
        );
    }

    #[test]
    fn reads_pupil_exports_flipping_y_and_dropping_low_confidence() {
        let g = "gaze_timestamp,world_index,confidence,norm_pos_x,norm_pos_y,base_data\n\
                 10.002,0,0.9,0.25,0.75,1-0\n10.001,0,0.95,0.5,0.5,0-0\n10.003,1,0.3,0.1,0.1,1-1\n";
        assert_eq!(
            RecordFormat::detect(Path::new("a.csv"), g),
            RecordFormat::PupilGaze
        );
        let r = parse(g, RecordFormat::PupilGaze, MIN_CONFIDENCE).unwrap();
        let t = &r.trace;
        assert!(t.normalised);
        assert_eq!(t.t_us, vec![10_001_000, 10_002_000, 10_003_000]);
        assert_eq!((t.x[1], t.y[1]), (0.25, 0.25));
        assert_eq!(t.valid, vec![true, true, false]);
        let s = "world_timestamp,world_index,gaze_timestamp,x_norm,y_norm,x_scaled,y_scaled,on_surf,confidence\n\
                 1.0,0,1.0,0.5,0.2,1,1,True,0.99\n1.1,0,1.001,1.5,0.2,1,1,False,0.99\n";
        assert_eq!(
            RecordFormat::detect(Path::new("a.csv"), s),
            RecordFormat::PupilSurface
        );
        let t = parse(s, RecordFormat::PupilSurface, MIN_CONFIDENCE)
            .unwrap()
            .trace;
        assert_eq!(t.valid, vec![true, false]);
        assert!((t.y[0] - 0.8).abs() < 1e-12);
    }

    /// Found by tests/fuzz_parsers.rs: a blink ending before it starts, with a sample between
    /// its end and its start, sliced `valid[from..to]` with `from > to` and panicked.
    #[test]
    fn a_blink_that_ends_before_it_starts_covers_nothing() {
        let asc = "1000 1 2 3\n1001 1 2 3\n1002 1 2 3\nEBLINK R 1002 1000 2\n";
        let t = parse(asc, RecordFormat::EyelinkAsc, MIN_CONFIDENCE)
            .unwrap()
            .trace;
        assert_eq!(t.valid, vec![true; 3]);
    }

    /// Found by tests/fuzz_parsers.rs: a screen of infinite size was accepted, and two eyes'
    /// huge coordinates averaged to an infinite valid sample.
    #[test]
    fn infinite_screens_and_means_are_not_accepted() {
        let e = parse(
            "MSG 1 DISPLAY_COORDS -inf 0 1919 1079\n1000 1 2 3\n",
            RecordFormat::EyelinkAsc,
            MIN_CONFIDENCE,
        )
        .unwrap_err();
        assert!(e.to_string().contains("infinite screen"), "{e}");
        let asc = "SAMPLES GAZE LEFT RIGHT\n1000 1e308 1 0 1e308 1 0\n1001 1 1 0 3 1 0\n";
        let t = parse(asc, RecordFormat::EyelinkAsc, MIN_CONFIDENCE)
            .unwrap()
            .trace;
        assert_eq!(t.valid, vec![false, true]);
        assert_eq!(t.x[1], 2.0);
    }

    #[test]
    fn bad_files_name_what_is_wrong() {
        let e = |s: &str, f| parse(s, f, MIN_CONFIDENCE).unwrap_err().to_string();
        assert!(e(
            "SAMPLES GAZE LEFT RIGHT\n1000 1 2\n",
            RecordFormat::EyelinkAsc
        )
        .contains("line 2"));
        assert!(e("1001 1 2 3\n1000 1 2 3\n", RecordFormat::EyelinkAsc).contains("backwards"));
        assert!(e("1000 x 2 3\n", RecordFormat::EyelinkAsc).contains("gaze coordinate"));
        assert!(e("MSG 1 START\n", RecordFormat::EyelinkAsc).contains("no gaze samples"));
        assert!(e("gaze_timestamp,x\n", RecordFormat::PupilGaze).contains("norm_pos_x"));
        let bad = "gaze_timestamp,confidence,norm_pos_x,norm_pos_y\n1,0.9,q,0\n";
        assert!(e(bad, RecordFormat::PupilGaze).contains("line 2"));
        assert!(RecordFormat::parse("edf")
            .unwrap_err()
            .to_string()
            .contains("eyelink"));
        assert_eq!(
            RecordFormat::parse("pupil-surface").unwrap(),
            RecordFormat::PupilSurface
        );
    }
}
