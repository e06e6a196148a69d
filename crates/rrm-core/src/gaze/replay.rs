//! Recorded gaze traces: CSV loading, and a source that replays a trace in real time (or faster
//! or slower by a speed factor) on a background thread.
//!
//! The CSV has a header naming its columns: the time as `t_ms`, `t_us` or `t_s`, then `x` and
//! `y`, and optionally `valid` (0/1 or true/false); other columns are ignored. Coordinates are in
//! the file's own units. A row whose x or y is empty or not finite is an invalid sample.

use crate::error::{invalid, Result};

/// A gaze trace: timestamps in microseconds, positions, validity. Columns have equal lengths.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    pub t_us: Vec<i64>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub valid: Vec<bool>,
}

/// Largest trace file accepted (bytes): 10 hours at 1000 Hz is about 1 GB of CSV.
const MAX_FILE: u64 = 2 << 30;

impl Trace {
    pub fn with_capacity(n: usize) -> Self {
        Trace {
            t_us: Vec::with_capacity(n),
            x: Vec::with_capacity(n),
            y: Vec::with_capacity(n),
            valid: Vec::with_capacity(n),
        }
    }

    pub fn len(&self) -> usize {
        self.t_us.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t_us.is_empty()
    }

    pub fn push(&mut self, t_us: i64, x: f64, y: f64, valid: bool) {
        self.t_us.push(t_us);
        self.x.push(x);
        self.y.push(y);
        self.valid.push(valid);
    }

    /// Reads a CSV trace; errors name the file, line and column.
    pub fn load_csv(path: &std::path::Path) -> Result<Trace> {
        let meta = std::fs::metadata(path)
            .map_err(|e| invalid(format!("cannot read gaze trace {}: {e}", path.display())))?;
        if meta.len() > MAX_FILE {
            return Err(invalid(format!(
                "gaze trace {} is {} bytes; at most {MAX_FILE} are read",
                path.display(),
                meta.len()
            )));
        }
        let text = std::fs::read_to_string(path)
            .map_err(|e| invalid(format!("cannot read gaze trace {}: {e}", path.display())))?;
        Trace::parse_csv(&text).map_err(|e| invalid(format!("{}: {e}", path.display())))
    }

    pub fn parse_csv(text: &str) -> Result<Trace> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines
            .next()
            .ok_or_else(|| invalid("empty gaze trace: expected a header such as t_ms,x,y,valid"))?;
        let cols: Vec<String> = header
            .trim_start_matches('\u{feff}')
            .split(',')
            .map(|c| c.trim().to_ascii_lowercase())
            .collect();
        let find = |name: &str| cols.iter().position(|c| c == name);
        let (t_col, scale) = [("t_us", 1.0), ("t_ms", 1e3), ("t_s", 1e6)]
            .iter()
            .find_map(|&(n, s)| find(n).map(|i| (i, s)))
            .ok_or_else(|| {
                invalid(format!(
                    "the header must name a time column t_ms, t_us or t_s; got '{header}'"
                ))
            })?;
        let (x_col, y_col) = match (find("x"), find("y")) {
            (Some(x), Some(y)) => (x, y),
            _ => {
                return Err(invalid(format!(
                    "the header must name columns x and y; got '{header}'"
                )))
            }
        };
        let v_col = find("valid");
        let mut tr = Trace::default();
        let mut prev = i64::MIN;
        for (i, line) in lines {
            let n = i + 1;
            let f: Vec<&str> = line.split(',').map(str::trim).collect();
            let get = |c: usize| -> Result<&str> {
                f.get(c).copied().ok_or_else(|| {
                    invalid(format!(
                        "line {n}: {} fields, expected {}",
                        f.len(),
                        cols.len()
                    ))
                })
            };
            let t: f64 = get(t_col)?
                .parse()
                .map_err(|_| invalid(format!("line {n}: time '{}' is not a number", f[t_col])))?;
            let t = t * scale;
            // |t| < 2^53 us (285 years) keeps every microsecond exact in f64.
            if !(t.is_finite() && t.abs() < 9.0e15) {
                return Err(invalid(format!(
                    "line {n}: time {} is not a plausible timestamp",
                    f[t_col]
                )));
            }
            let t = t.round() as i64;
            if t < prev {
                return Err(invalid(format!(
                    "line {n}: time goes backwards ({t} us after {prev} us)"
                )));
            }
            prev = t;
            let num = |c: usize| -> Result<f64> {
                let s = get(c)?;
                if s.is_empty() {
                    return Ok(f64::NAN);
                }
                s.parse().map_err(|_| {
                    invalid(format!(
                        "line {n}: '{s}' in column {} is not a number",
                        cols[c]
                    ))
                })
            };
            let (x, y) = (num(x_col)?, num(y_col)?);
            let flag = match v_col {
                None => true,
                Some(c) => match get(c)?.to_ascii_lowercase().as_str() {
                    "1" | "true" | "t" | "yes" => true,
                    "0" | "false" | "f" | "no" | "" => false,
                    s => {
                        return Err(invalid(format!(
                            "line {n}: valid must be 0/1 or true/false, got '{s}'"
                        )))
                    }
                },
            };
            tr.push(t, x, y, flag && x.is_finite() && y.is_finite());
        }
        Ok(tr)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_units_and_validity() {
        let t =
            Trace::parse_csv("t_ms,x,y,valid\n0,1.5,2,1\n1.5,3,4,0\n2,nan,1,1\n3,,1,1\n").unwrap();
        assert_eq!(t.t_us, vec![0, 1500, 2000, 3000]);
        assert_eq!(t.valid, vec![true, false, false, false]);
        assert_eq!(t.x[0], 1.5);
        let t = Trace::parse_csv("y,x,t_s,other\n1,2,0.25,zz\n").unwrap();
        assert_eq!(
            (t.t_us[0], t.x[0], t.y[0], t.valid[0]),
            (250_000, 2.0, 1.0, true)
        );
    }

    #[test]
    fn bad_files_name_the_line() {
        let e = |s: &str| Trace::parse_csv(s).unwrap_err().to_string();
        assert!(e("").contains("empty"));
        assert!(e("x,y\n1,2\n").contains("time column"));
        assert!(e("t_ms,x\n1,2\n").contains("x and y"));
        assert!(e("t_ms,x,y\n1,2,3\n0,2,3\n").contains("line 3: time goes backwards"));
        assert!(e("t_ms,x,y\nabc,2,3\n").contains("line 2"));
        assert!(e("t_ms,x,y\n1,2\n").contains("line 2: 2 fields"));
        assert!(e("t_ms,x,y\n1,2,q\n").contains("column y"));
        assert!(e("t_ms,x,y,valid\n1,2,3,maybe\n").contains("valid must be"));
        assert!(e("t_s,x,y\n1e300,2,3\n").contains("plausible"));
    }
}
