//! Recorded gaze files of real trackers, besides rrm's own CSV (`replay.rs`): an EyeLink ASC
//! file (edf2asc's text: `asc.rs`), Pupil Player's exports (`gaze_positions.csv`, and
//! `gaze_positions_on_surface_NAME.csv` of the surface tracker) and Tobii Pro Lab's data
//! export (`tobii.rs`). Each becomes a [`Trace`] with its blinks and lost samples invalid, and,
//! where the file has them, the tracker's own events; the format is named or detected.
//!
//! - **EyeLink ASC**: the samples of the file's recording blocks (one, by index, or all, with
//!   an invalid sample at each block's END marking the gap to the next) in screen pixels, two
//!   eyes averaged; fixations, saccades and blinks per eye; the screen from `GAZE_COORDS` or
//!   `DISPLAY_COORDS`. HREF and PUPIL samples are refused. See `asc.rs` for every line.
//! - **Pupil Player**: `gaze_timestamp` (s, Pupil time), `norm_pos_x`/`norm_pos_y` (or
//!   `x_norm`/`y_norm`, with `on_surf`, on a surface) normalised with the origin bottom-left,
//!   and `confidence`. Coordinates become fractions of the screen with y down; a sample below
//!   the confidence threshold or off its surface is invalid. Rows are sorted by time (Pupil
//!   merges its two eyes' streams, which can interleave by a sample).
//! - **Tobii Pro Lab**: `Recording timestamp`, `Gaze point X`/`Y` in display pixels, validity
//!   per eye, the screen from `Recording resolution width`/`height`.

mod asc;
mod tobii;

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
    /// Tobii Pro Lab's tab-separated data export.
    TobiiProLab,
}

/// Every format, in the order `detect` tries them.
pub const FORMATS: [RecordFormat; 5] = [
    RecordFormat::Csv,
    RecordFormat::EyelinkAsc,
    RecordFormat::PupilGaze,
    RecordFormat::PupilSurface,
    RecordFormat::TobiiProLab,
];

impl RecordFormat {
    pub fn name(self) -> &'static str {
        match self {
            RecordFormat::Csv => "csv",
            RecordFormat::EyelinkAsc => "eyelink",
            RecordFormat::PupilGaze => "pupil",
            RecordFormat::PupilSurface => "pupil-surface",
            RecordFormat::TobiiProLab => "tobii",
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
        } else if tobii::is_header(first) {
            RecordFormat::TobiiProLab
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

/// What an eye-movement event of the tracker's own is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    Fixation,
    Saccade,
    Blink,
}

impl EventKind {
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Fixation => "fixation",
            EventKind::Saccade => "saccade",
            EventKind::Blink => "blink",
        }
    }
}

/// The eye an event is of (`as usize`: 0 left, 1 right); Pupil's are of both eyes' gaze.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Eye {
    Left = 0,
    Right = 1,
    Both = 2,
}

impl Eye {
    pub fn name(self) -> &'static str {
        match self {
            Eye::Left => "left",
            Eye::Right => "right",
            Eye::Both => "both",
        }
    }
}

/// A fixation, saccade or blink as the tracker detected it: its first and last sample's time
/// (microseconds, the trace's clock) and the recording block it is in (0 outside ASC files).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Event {
    pub kind: EventKind,
    pub eye: Eye,
    pub start_us: i64,
    pub end_us: i64,
    pub block: usize,
}

/// Lines (or rows) a reader passed over as none of the file's samples: how many, and the first
/// few line numbers, to find them by.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Skipped {
    pub count: usize,
    pub first_lines: Vec<usize>,
}

/// How many skipped line numbers are kept.
const SKIPPED_LINES_KEPT: usize = 5;

impl Skipped {
    fn add(&mut self, line: usize) {
        self.count += 1;
        if self.first_lines.len() < SKIPPED_LINES_KEPT {
            self.first_lines.push(line);
        }
    }

    /// "; N lines skipped (first at lines ...)", or nothing.
    fn note(&self) -> String {
        if self.count == 0 {
            return String::new();
        }
        let at: Vec<String> = self.first_lines.iter().map(|l| l.to_string()).collect();
        format!(
            "; {} line(s) skipped (first at line {})",
            self.count,
            at.join(", ")
        )
    }
}

/// How a file is read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Pupil's samples below this confidence are invalid.
    pub min_confidence: f64,
    /// An ASC file's recording block to read, from 0 (None: all of them).
    pub block: Option<usize>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            min_confidence: MIN_CONFIDENCE,
            block: None,
        }
    }
}

/// A recorded file, read.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    pub trace: Trace,
    pub format: RecordFormat,
    /// The screen in the file's pixels, where the file says (ASC's GAZE_COORDS or
    /// DISPLAY_COORDS, Tobii's recording resolution).
    pub screen_px: Option<(f64, f64)>,
    /// The tracker's own events, sorted by start, where the file has them (ASC's; Pupil
    /// Player's `fixations.csv` and `blinks.csv` beside its gaze export); None where it has none.
    pub events: Option<Vec<Event>>,
    /// The file's recording blocks (ASC's START ... END; 1 for other formats).
    pub blocks: usize,
    /// Lines passed over as no samples of the file's.
    pub skipped: Skipped,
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
    EFIX L 1004 1005.5 2\t 160.0\t 260.0\t 900\n\
    END\t1006 \tSAMPLES\tEVENTS\tRES\t 38.0\t 38.0\n";

/// The confidence below which Pupil's samples are invalid (Pupil's own default for its views).
pub const MIN_CONFIDENCE: f64 = 0.6;

/// Reads a recorded gaze file of `format` (None: detected); `min_confidence` applies to Pupil's
/// exports. Errors name the file and the line.
pub fn load(path: &Path, format: Option<RecordFormat>, min_confidence: f64) -> Result<Recording> {
    let opts = Options {
        min_confidence,
        ..Options::default()
    };
    load_with(path, format, &opts)
}

/// `load` with every option.
pub fn load_with(path: &Path, format: Option<RecordFormat>, opts: &Options) -> Result<Recording> {
    if !(0.0..=1.0).contains(&opts.min_confidence) {
        return Err(invalid(format!(
            "min_confidence must be in [0, 1], got {}",
            opts.min_confidence
        )));
    }
    let text = read_text(path)?;
    let format = format.unwrap_or_else(|| RecordFormat::detect(path, &text));
    let mut rec =
        parse_with(&text, format, opts).map_err(|e| invalid(format!("{}: {e}", path.display())))?;
    if matches!(format, RecordFormat::PupilGaze | RecordFormat::PupilSurface) {
        let dir = path.parent().unwrap_or(Path::new("."));
        let side = |name: &str| -> Result<Option<(std::path::PathBuf, String)>> {
            let p = dir.join(name);
            Ok(if p.is_file() {
                let t = read_text(&p)?;
                Some((p, t))
            } else {
                None
            })
        };
        let (fix, blink) = (side(PUPIL_FIXATIONS)?, side(PUPIL_BLINKS)?);
        if fix.is_some() || blink.is_some() {
            let mut events = Vec::new();
            for (file, kind) in [(fix, EventKind::Fixation), (blink, EventKind::Blink)] {
                if let Some((p, t)) = file {
                    let ev = pupil_events(&t, kind)
                        .map_err(|e| invalid(format!("{}: {e}", p.display())))?;
                    events.extend(ev);
                }
            }
            for e in events.iter().filter(|e| e.kind == EventKind::Blink) {
                invalidate(&mut rec.trace, e.start_us, e.end_us);
            }
            events.sort_by_key(|e| e.start_us);
            rec.events = Some(events);
        }
    }
    Ok(rec)
}

/// Pupil Player's event exports, read from the gaze file's folder.
const PUPIL_FIXATIONS: &str = "fixations.csv";
const PUPIL_BLINKS: &str = "blinks.csv";

/// Samples from `s` to `e` (us, inclusive) invalid; nothing when `e < s`.
fn invalidate(tr: &mut Trace, s: i64, e: i64) {
    let from = tr.t_us.partition_point(|&t| t < s);
    let to = tr.t_us.partition_point(|&t| t <= e);
    for v in &mut tr.valid[from..to.max(from)] {
        *v = false;
    }
}

/// Pupil Player's `fixations.csv` (`start_timestamp` in s of Pupil time, `duration` in ms) or
/// `blinks.csv` (`start_timestamp`, `end_timestamp`, s): events of both eyes' gaze.
fn pupil_events(text: &str, kind: EventKind) -> Result<Vec<Event>> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Ok(Vec::new());
    };
    let cols: Vec<&str> = header
        .trim_start_matches('\u{feff}')
        .split(',')
        .map(str::trim)
        .collect();
    let end_col = if kind == EventKind::Fixation {
        "duration"
    } else {
        "end_timestamp"
    };
    let idx = |w: &str| {
        cols.iter().position(|c| *c == w).ok_or_else(|| {
            invalid(format!(
                "Pupil's {} export needs a column '{w}'; the header is '{header}'",
                kind.name()
            ))
        })
    };
    let (is, ie) = (idx("start_timestamp")?, idx(end_col)?);
    let mut out = Vec::new();
    for (i, line) in lines {
        let n = i + 1;
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let num = |k: usize, what: &str| -> Result<f64> {
            let s = f.get(k).copied().unwrap_or("");
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && v.abs() < 9.0e9)
                .ok_or_else(|| invalid(format!("line {n}: {what} '{s}' is not a plausible number")))
        };
        let s = num(is, "start_timestamp")?;
        let e = if kind == EventKind::Fixation {
            let d = num(ie, "duration")?;
            if d < 0.0 {
                return Err(invalid(format!("line {n}: duration {d} ms is negative")));
            }
            s + d / 1e3
        } else {
            num(ie, "end_timestamp")?
        };
        if e < s {
            return Err(invalid(format!(
                "line {n}: the {} ends at {e} s before it starts at {s} s",
                kind.name()
            )));
        }
        out.push(Event {
            kind,
            eye: Eye::Both,
            start_us: (s * 1e6).round() as i64,
            end_us: (e * 1e6).round() as i64,
            block: 0,
        });
    }
    Ok(out)
}

/// `load` of a file's text.
pub fn parse(text: &str, format: RecordFormat, min_confidence: f64) -> Result<Recording> {
    let opts = Options {
        min_confidence,
        ..Options::default()
    };
    parse_with(text, format, &opts)
}

/// `load_with` of a file's text.
pub fn parse_with(text: &str, format: RecordFormat, opts: &Options) -> Result<Recording> {
    if opts.block.is_some() && format != RecordFormat::EyelinkAsc {
        return Err(invalid(format!(
            "a recording block can be chosen in an eyelink file, not a {} one",
            format.name()
        )));
    }
    let mut rec = Recording {
        trace: Trace::default(),
        format,
        screen_px: None,
        events: None,
        blocks: 1,
        skipped: Skipped::default(),
    };
    match format {
        RecordFormat::Csv => rec.trace = Trace::parse_csv(text)?,
        RecordFormat::EyelinkAsc => {
            let a = asc::parse(text, opts)?;
            (rec.trace, rec.screen_px, rec.blocks, rec.skipped) =
                (a.trace, a.screen_px, a.blocks, a.skipped);
            rec.events = Some(a.events);
        }
        RecordFormat::PupilGaze | RecordFormat::PupilSurface => {
            rec.trace = parse_pupil(text, format, opts.min_confidence)?
        }
        RecordFormat::TobiiProLab => {
            let t = tobii::parse(text)?;
            (rec.trace, rec.screen_px, rec.skipped) = (t.trace, t.screen_px, t.skipped);
        }
    }
    if rec.trace.is_empty() {
        return Err(invalid(format!(
            "no gaze samples in this {} file{}",
            format.name(),
            rec.skipped.note()
        )));
    }
    Ok(rec)
}

/// A delimited export (Pupil Player's CSV, Tobii Pro Lab's TSV): its header line, the header's
/// columns (a byte-order mark dropped, each trimmed), and the numbered non-blank lines after it.
pub(super) fn delimited(
    text: &str,
    sep: char,
) -> Result<(&str, Vec<&str>, impl Iterator<Item = (usize, &str)>)> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or_else(|| invalid("empty file"))?;
    let cols = header
        .trim_start_matches('\u{feff}')
        .split(sep)
        .map(str::trim)
        .collect();
    Ok((header, cols, lines))
}

fn parse_pupil(text: &str, format: RecordFormat, min_confidence: f64) -> Result<Trace> {
    let (header, cols, lines) = delimited(text, ',')?;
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
    fn reads_eyelink_samples_blinks_events_and_screen() {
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
        let ev = |kind, eye, s, e| Event {
            kind,
            eye,
            start_us: s,
            end_us: e,
            block: 0,
        };
        assert_eq!(
            r.events,
            Some(vec![
                ev(EventKind::Blink, Eye::Right, 1_002_000, 1_003_000),
                ev(EventKind::Fixation, Eye::Left, 1_004_000, 1_005_500),
            ])
        );
        assert_eq!((r.blocks, r.skipped.count), (1, 0));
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
        assert_eq!(r.events, None);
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

    #[test]
    fn pupil_players_fixations_and_blinks_beside_its_gaze_file() {
        let dir = std::env::temp_dir().join(format!("rrm-pupil-events-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let gaze = "gaze_timestamp,world_index,confidence,norm_pos_x,norm_pos_y\n\
                    10.000,0,0.9,0.5,0.5\n10.004,0,0.9,0.5,0.5\n10.008,0,0.9,0.5,0.5\n\
                    10.012,0,0.9,0.5,0.5\n";
        std::fs::write(dir.join("gaze_positions.csv"), gaze).unwrap();
        let path = dir.join("gaze_positions.csv");
        assert_eq!(load(&path, None, MIN_CONFIDENCE).unwrap().events, None);
        std::fs::write(
            dir.join(PUPIL_FIXATIONS),
            "id,start_timestamp,duration,start_frame_index,end_frame_index,norm_pos_x,\
             norm_pos_y,dispersion,confidence,method\n0,10.000,6.0,0,0,0.5,0.5,0.1,0.9,3d gaze\n",
        )
        .unwrap();
        std::fs::write(
            dir.join(PUPIL_BLINKS),
            "id,start_timestamp,duration,end_timestamp,start_frame_index,index,\
             end_frame_index,confidence,filter_response,base_data\n\
             1,10.008,0.004,10.012,0,0,0,0.8,0.5,x\n",
        )
        .unwrap();
        let r = load(&path, None, MIN_CONFIDENCE).unwrap();
        let ev = |kind, s, e| Event {
            kind,
            eye: Eye::Both,
            start_us: s,
            end_us: e,
            block: 0,
        };
        assert_eq!(
            r.events,
            Some(vec![
                ev(EventKind::Fixation, 10_000_000, 10_006_000),
                ev(EventKind::Blink, 10_008_000, 10_012_000),
            ])
        );
        // The blink's samples are invalid, as an ASC file's are.
        assert_eq!(r.trace.valid, vec![true, true, false, false]);
        std::fs::write(
            dir.join(PUPIL_BLINKS),
            "start_timestamp,end_timestamp\n5,4\n",
        )
        .unwrap();
        let e = load(&path, None, MIN_CONFIDENCE).unwrap_err().to_string();
        assert!(
            e.contains("blinks.csv: line 2: the blink ends at 4 s"),
            "{e}"
        );
        std::fs::write(dir.join(PUPIL_BLINKS), "start_timestamp,duration\n5,4\n").unwrap();
        let e = load(&path, None, MIN_CONFIDENCE).unwrap_err().to_string();
        assert!(e.contains("needs a column 'end_timestamp'"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_files_name_what_is_wrong() {
        let e = |s: &str, f| parse(s, f, MIN_CONFIDENCE).unwrap_err().to_string();
        assert!(e("MSG 1 START\n", RecordFormat::EyelinkAsc).contains("no gaze samples"));
        assert!(e("gaze_timestamp,x\n", RecordFormat::PupilGaze).contains("norm_pos_x"));
        let bad = "gaze_timestamp,confidence,norm_pos_x,norm_pos_y\n1,0.9,q,0\n";
        assert!(e(bad, RecordFormat::PupilGaze).contains("line 2"));
        assert!(RecordFormat::parse("edf")
            .unwrap_err()
            .to_string()
            .contains("eyelink, pupil, pupil-surface, tobii"));
        assert_eq!(
            RecordFormat::parse("pupil-surface").unwrap(),
            RecordFormat::PupilSurface
        );
        assert_eq!(
            RecordFormat::parse("tobii").unwrap(),
            RecordFormat::TobiiProLab
        );
        // Blocks are an ASC file's.
        let opts = Options {
            block: Some(0),
            ..Options::default()
        };
        let e = parse_with("t_ms,x,y\n0,1,2\n", RecordFormat::Csv, &opts).unwrap_err();
        assert!(e.to_string().contains("not a csv one"), "{e}");
    }
}
