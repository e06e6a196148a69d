//! Tobii Pro Lab's data export (Analyze > Data Export, "Single standard file (.tsv)"): tab-
//! separated, one header row naming the columns, one row per sensor sample or event.
//!
//! Read: `Recording timestamp` (its unit in the header, `[μs]` or `[ms]`; Pro Lab versions
//! without one wrote milliseconds), `Gaze point X` / `Gaze point Y` (display pixels, origin
//! top-left, header suffix such as `[DACS px]` allowed), `Validity left` / `Validity right`
//! (`Valid` / `Invalid`), the screen from `Recording resolution width` / `height`, and
//! `Sensor` where exported: rows of another sensor (mouse, keyboard) or of events only (empty
//! sensor) are no gaze samples and are counted as skipped. A gaze row is valid when it has a
//! position and one eye is `Valid`. Numbers may have a decimal comma (Pro Lab's locale
//! setting).

use super::Skipped;
use crate::error::{invalid, Result};
use crate::gaze::replay::Trace;

pub(super) struct Tobii {
    pub trace: Trace,
    pub screen_px: Option<(f64, f64)>,
    pub skipped: Skipped,
}

pub(super) const TIME: &str = "Recording timestamp";
pub(super) const GAZE_X: &str = "Gaze point X";
const GAZE_Y: &str = "Gaze point Y";
const VALIDITY: [&str; 2] = ["Validity left", "Validity right"];
const RESOLUTION: [&str; 2] = ["Recording resolution width", "Recording resolution height"];
const SENSOR: &str = "Sensor";
/// The `Sensor` of gaze rows.
const EYE_TRACKER: &str = "Eye Tracker";

/// The column named `name`, alone or followed by a bracketed unit.
fn column(cols: &[&str], name: &str) -> Option<usize> {
    cols.iter().position(|c| {
        c.strip_prefix(name)
            .is_some_and(|r| r.is_empty() || r.starts_with(" ["))
    })
}

/// Whether a header row is Pro Lab's.
pub(super) fn is_header(line: &str) -> bool {
    let cols: Vec<&str> = line.split('\t').map(str::trim).collect();
    column(&cols, TIME).is_some() && column(&cols, GAZE_X).is_some()
}

fn number(s: &str, n: usize, col: &str) -> Result<f64> {
    let v = if s.contains(',') && !s.contains('.') {
        s.replace(',', ".").parse()
    } else {
        s.parse()
    };
    v.map_err(|_| invalid(format!("line {n}: '{s}' in column {col} is not a number")))
}

pub(super) fn parse(text: &str) -> Result<Tobii> {
    let (header, cols, lines) = super::delimited(text, '\t')?;
    let need = |name: &str| {
        column(&cols, name).ok_or_else(|| {
            invalid(format!(
                "a Tobii Pro Lab export needs a column '{name}'; the header is '{header}'"
            ))
        })
    };
    let (it, ix, iy) = (need(TIME)?, need(GAZE_X)?, need(GAZE_Y)?);
    let scale = match cols[it][TIME.len()..].trim() {
        "" | "[ms]" => 1e3,
        "[μs]" | "[µs]" | "[us]" => 1.0,
        u => {
            return Err(invalid(format!(
                "the column '{}' has unit {u}; expected [μs] or [ms]",
                cols[it]
            )))
        }
    };
    let validity = VALIDITY.map(|c| column(&cols, c));
    let resolution = RESOLUTION.map(|c| column(&cols, c));
    let sensor = column(&cols, SENSOR);
    let mut tr = Trace::default();
    let mut screen = None;
    let mut skipped = Skipped::default();
    let mut prev = i64::MIN;
    for (i, line) in lines {
        let n = i + 1;
        let f: Vec<&str> = line.split('\t').map(str::trim).collect();
        let get = |k: usize| -> Result<&str> {
            f.get(k).copied().ok_or_else(|| {
                invalid(format!(
                    "line {n}: {} fields, the header has {}",
                    f.len(),
                    cols.len()
                ))
            })
        };
        if let Some(k) = sensor {
            if get(k)? != EYE_TRACKER {
                skipped.add(n);
                continue;
            }
        }
        let t = number(get(it)?, n, cols[it])? * scale;
        if !(t.is_finite() && t.abs() < 9.0e15) {
            return Err(invalid(format!("line {n}: {TIME} {t} us is not plausible")));
        }
        let t = t.round() as i64;
        if t < prev {
            return Err(invalid(format!(
                "line {n}: time goes backwards ({t} us after {prev} us)"
            )));
        }
        prev = t;
        let coord = |k: usize| -> Result<f64> {
            let s = get(k)?;
            if s.is_empty() {
                Ok(f64::NAN)
            } else {
                number(s, n, cols[k])
            }
        };
        let (x, y) = (coord(ix)?, coord(iy)?);
        let mut eyes_valid = validity.iter().flatten().peekable();
        let any_valid = if eyes_valid.peek().is_none() {
            true
        } else {
            let mut any = false;
            for &k in eyes_valid {
                any |= match get(k)? {
                    "Valid" => true,
                    "Invalid" | "" => false,
                    s => {
                        return Err(invalid(format!(
                            "line {n}: {} must be Valid or Invalid, got '{s}'",
                            cols[k]
                        )))
                    }
                };
            }
            any
        };
        if screen.is_none() {
            if let [Some(w), Some(h)] = resolution {
                let (w, h) = (get(w)?, get(h)?);
                if !w.is_empty() && !h.is_empty() {
                    let (w, h) = (number(w, n, RESOLUTION[0])?, number(h, n, RESOLUTION[1])?);
                    if !(w > 0.0 && h > 0.0 && w.is_finite() && h.is_finite()) {
                        return Err(invalid(format!(
                            "line {n}: recording resolution {w} x {h} is not a screen"
                        )));
                    }
                    screen = Some((w, h));
                }
            }
        }
        tr.push(t, x, y, any_valid && x.is_finite() && y.is_finite());
    }
    Ok(Tobii {
        trace: tr,
        screen_px: screen,
        skipped,
    })
}

#[cfg(test)]
mod tests {
    use super::super::{parse, RecordFormat, MIN_CONFIDENCE};
    use std::path::Path;

    const HEADER: &str = "Recording timestamp [μs]\tComputer timestamp [μs]\tSensor\t\
        Participant name\tRecording resolution height [px]\tRecording resolution width [px]\t\
        Eye movement type\tGaze point X [DACS px]\tGaze point Y [DACS px]\tValidity left\t\
        Validity right\tEvent";

    fn read(text: &str) -> crate::error::Result<crate::gaze::Recording> {
        parse(text, RecordFormat::TobiiProLab, MIN_CONFIDENCE)
    }

    #[test]
    fn reads_pro_lab_gaze_rows_their_validity_and_the_screen() {
        let text = format!(
            "{HEADER}\n\
             1000\t9\tEye Tracker\tP1\t1080\t1920\tFixation\t960\t540\tValid\tValid\t\n\
             1500\t9\t\tP1\t1080\t1920\t\t\t\t\t\tImageStimulusStart\n\
             9333\t9\tEye Tracker\tP1\t1080\t1920\tFixation\t961,5\t541\tInvalid\tValid\t\n\
             17666\t9\tMouse\tP1\t1080\t1920\t\t\t\t\t\t\n\
             17667\t9\tEye Tracker\tP1\t1080\t1920\tEyesNotFound\t\t\tInvalid\tInvalid\t\n\
             26000\t9\tEye Tracker\tP1\t1080\t1920\tUnclassified\t900\t500\tInvalid\tInvalid\t\n"
        );
        assert_eq!(
            RecordFormat::detect(Path::new("export.tsv"), &text),
            RecordFormat::TobiiProLab
        );
        let r = read(&text).unwrap();
        let t = &r.trace;
        // The event row and the mouse row are no gaze samples.
        assert_eq!(t.t_us, vec![1000, 9333, 17667, 26000]);
        assert_eq!(
            (r.skipped.count, &r.skipped.first_lines[..]),
            (2, &[3, 5][..])
        );
        assert_eq!(t.valid, vec![true, true, false, false]);
        assert_eq!((t.x[1], t.y[1]), (961.5, 541.0));
        assert!(!t.normalised);
        assert_eq!(r.screen_px, Some((1920.0, 1080.0)));
        assert_eq!(r.events, None);
    }

    #[test]
    fn milliseconds_without_a_unit_and_bad_rows_named() {
        let t = read("Recording timestamp\tGaze point X\tGaze point Y\n12.5\t1\t2\n13\t3\t4\n")
            .unwrap()
            .trace;
        // Without validity columns a row with a position is valid.
        assert_eq!((t.t_us, t.valid), (vec![12_500, 13_000], vec![true, true]));
        let e = |s: &str| read(s).unwrap_err().to_string();
        assert!(e("Recording timestamp\tGaze point Y\n").contains("a column 'Gaze point X'"));
        let h = "Recording timestamp [s]\tGaze point X\tGaze point Y\n1\t2\t3\n";
        assert!(e(h).contains("unit [s]; expected [μs] or [ms]"));
        let h = "Recording timestamp\tGaze point X\tGaze point Y\tValidity left\n";
        assert!(e(&format!("{h}1\t2\t3\tmaybe\n")).contains("line 2: Validity left must be"));
        assert!(e(&format!("{h}1\tq\t3\tValid\n")).contains("line 2: 'q' in column Gaze point X"));
        assert!(e(&format!("{h}2\t2\t3\tValid\n1\t2\t3\tValid\n")).contains("backwards"));
        assert!(e(&format!("{h}1\t2\n")).contains("line 2: 2 fields, the header has 4"));
        assert!(e(h).contains("no gaze samples in this tobii file"));
    }
}
