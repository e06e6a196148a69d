//! Recorded gaze traces: CSV loading (other trackers' files: `recorded.rs`), and a source that replays a trace in real time (or faster
//! or slower by a speed factor) on a background thread.
//!
//! The CSV has a header naming its columns: the time as `t_ms`, `t_us` or `t_s`, then `x` and
//! `y`, and optionally `valid` (0/1 or true/false); other columns are ignored. Coordinates are in
//! the file's own units. A row whose x or y is empty or not finite is an invalid sample.

use super::feed::{Checks, Config, Feed};
use super::{clock_ns, Parsed, Raw, Source};
use crate::error::{invalid, Result};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// A gaze trace: timestamps in microseconds, positions, validity. Columns have equal lengths.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    pub t_us: Vec<i64>,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub valid: Vec<bool>,
    /// x and y are fractions of the tracker screen (Pupil's exports) rather than tracker units.
    pub normalised: bool,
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
            normalised: false,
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
        let text = read_text(path)?;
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

/// A gaze file's text, up to MAX_FILE bytes.
pub(super) fn read_text(path: &std::path::Path) -> Result<String> {
    let meta = std::fs::metadata(path)
        .map_err(|e| invalid(format!("cannot read gaze trace {}: {e}", path.display())))?;
    if meta.len() > MAX_FILE {
        return Err(invalid(format!(
            "gaze trace {} is {} bytes; at most {MAX_FILE} are read",
            path.display(),
            meta.len()
        )));
    }
    std::fs::read_to_string(path)
        .map_err(|e| invalid(format!("cannot read gaze trace {}: {e}", path.display())))
}

/// Replays a trace on a background thread at `speed` times real time, through a feed like any
/// live source. The thread waits on a condition variable between samples, so closing it is
/// immediate.
pub struct ReplaySource {
    feed: Arc<Feed>,
    stop: Arc<(Mutex<bool>, Condvar)>,
    done: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl ReplaySource {
    pub fn start(trace: Trace, speed: f64, looped: bool, config: Config) -> Result<Self> {
        if !(speed.is_finite() && speed > 0.0 && speed <= 1e6) {
            return Err(invalid(format!("speed must be in (0, 1e6], got {speed}")));
        }
        if trace.is_empty() {
            return Err(invalid("the trace has no samples to replay"));
        }
        // Replayed timestamps follow the file, not the wall clock, at any speed.
        let feed = Arc::new(Feed::new(config, Checks { clock: false })?);
        let stop = Arc::new((Mutex::new(false), Condvar::new()));
        let done = Arc::new(AtomicBool::new(false));
        let thread = {
            let (feed, stop, done) = (feed.clone(), stop.clone(), done.clone());
            std::thread::Builder::new()
                .name("rrm-gaze-replay".into())
                .spawn(move || {
                    if play(&trace, speed, looped, &feed, &stop) {
                        done.store(true, Ordering::Release);
                    }
                })
                .map_err(|e| invalid(format!("cannot start the replay thread: {e}")))?
        };
        Ok(ReplaySource {
            feed,
            stop,
            done,
            thread: Some(thread),
        })
    }

    /// The whole trace has been played (never, when looping).
    pub fn done(&self) -> bool {
        self.done.load(Ordering::Acquire)
    }

    pub fn close(&mut self) {
        let Some(t) = self.thread.take() else { return };
        let (lock, cv) = &*self.stop;
        *lock.lock().unwrap_or_else(|e| e.into_inner()) = true;
        cv.notify_all();
        let _ = t.join();
    }
}

impl Source for ReplaySource {
    fn feed(&self) -> &Arc<Feed> {
        &self.feed
    }
    fn running(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }
    fn close(&mut self) {
        ReplaySource::close(self);
    }
    fn finished(&self) -> bool {
        self.done()
    }
}

impl Drop for ReplaySource {
    fn drop(&mut self) {
        self.close();
    }
}

/// Plays the trace; false if stopped before the end.
fn play(tr: &Trace, speed: f64, looped: bool, feed: &Feed, stop: &(Mutex<bool>, Condvar)) -> bool {
    let (lock, cv) = stop;
    let t0 = tr.t_us[0];
    // One loop lasts the trace plus one median sample interval, so timestamps keep increasing.
    let step = if tr.len() > 1 {
        (tr.t_us[tr.len() - 1] - t0) / (tr.len() as i64 - 1)
    } else {
        1000
    };
    let period = tr.t_us[tr.len() - 1] - t0 + step.max(1);
    let start = Instant::now();
    for lap in 0u64.. {
        for i in 0..tr.len() {
            let rel_us = (tr.t_us[i] - t0) + lap as i64 * period;
            let due = start + Duration::from_secs_f64(rel_us as f64 * 1e-6 / speed);
            let mut stopped = lock.lock().unwrap_or_else(|e| e.into_inner());
            loop {
                if *stopped {
                    return false;
                }
                let now = Instant::now();
                if now >= due {
                    break;
                }
                stopped = cv
                    .wait_timeout(stopped, due - now)
                    .unwrap_or_else(|e| e.into_inner())
                    .0;
            }
            drop(stopped);
            let raw = Raw {
                t_us: rel_us.max(0) as u64,
                x: tr.x[i],
                y: tr.y[i],
                valid: tr.valid[i],
                normalised: tr.normalised,
                seq: None,
            };
            feed.ingest(Parsed::Sample(raw), clock_ns());
        }
        if !looped {
            return true;
        }
    }
    false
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

    #[test]
    fn replays_in_order_then_finishes() {
        let mut t = Trace::default();
        for i in 0..50 {
            t.push(1_000 * i, 100.0 + i as f64, 50.0, true);
        }
        let src = ReplaySource::start(t.clone(), 10.0, false, Config::default()).unwrap();
        let deadline = Instant::now() + Duration::from_secs(10);
        while !src.done() {
            assert!(Instant::now() < deadline, "replay did not finish");
            std::thread::yield_now();
        }
        let st = src.feed().stats();
        assert_eq!((st.received, st.accepted), (50, 50));
        let s = src.latest().unwrap();
        assert_eq!((s.t_us, s.raw_x), (49_000, 149.0));
        assert!(ReplaySource::start(t.clone(), 0.0, false, Config::default()).is_err());
        assert!(ReplaySource::start(Trace::default(), 1.0, false, Config::default()).is_err());
        // Closing a looping replay returns at once.
        let mut l = ReplaySource::start(t, 1.0, true, Config::default()).unwrap();
        l.close();
        assert!(!l.done());
    }
}
