//! The shared end of a source: checks each parsed sample, filters and maps it, publishes the
//! newest, and counts everything.
//!
//! Checks, in order, after the parser's own (format, magic, version, flags, finiteness):
//! - sequence numbers (where the format has them) must increase: equal is `duplicate`, lower
//!   (modulo 2^32) is `out_of_order`;
//! - timestamps must be below 2^63 us, must not go backwards (for formats without sequence
//!   numbers the timestamp is the sequence), and must not run ahead of the wall clock by more
//!   than a second between two samples (`bad_timestamp`);
//! - a valid position must lie within the tracker screen widened by one screen on every side
//!   (`out_of_range`).
//!
//! After the stream has been silent for the staleness timeout the next sample starts afresh
//! (a restarted tracker may reset its sequence and clock).

use super::filter::{FilterConfig, GazeFilter};
use super::map::{Mapping, Screen};
use super::slot::Slot;
use super::{clock_ns, DropReason, Parsed, Raw, Sample};
use crate::error::{invalid, Result};
use crate::schedule::Display;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// How a source's samples become render-pixel gaze.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    pub mapping: Mapping,
    /// The physical screen the tracker measures on, for degrees (filter, saccade velocity).
    pub display: Display,
    pub filter: FilterConfig,
    /// No valid sample for this long: the source is stale and the fovea holds its position.
    pub stale_ms: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            mapping: Mapping::default(),
            display: Display::default(),
            filter: FilterConfig::default(),
            stale_ms: 100.0,
        }
    }
}

impl Config {
    pub fn validate(&self) -> Result<Screen> {
        self.mapping.validate()?;
        self.filter.validate()?;
        if !(self.stale_ms.is_finite() && self.stale_ms > 0.0 && self.stale_ms <= 3.6e6) {
            return Err(invalid(format!(
                "stale_ms must be in (0, 3600000], got {}",
                self.stale_ms
            )));
        }
        Screen::new(self.mapping.tracker_size, self.display)
    }
}

/// Which stream checks apply to a source.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Checks {
    /// The tracker clock must keep pace with the wall clock (off for replay at any speed).
    pub clock: bool,
}

/// Timestamps at or above 2^63 us are absurd (and would overflow signed arithmetic).
const MAX_T_US: u64 = 1 << 63;
/// How far the tracker clock may run ahead of the wall clock between two samples.
const MAX_CLOCK_LEAD_US: u64 = 1_000_000;

#[derive(Default)]
struct Counters {
    received: AtomicU64,
    accepted: AtomicU64,
    ignored: AtomicU64,
    invalid: AtomicU64,
    lost: AtomicU64,
    saccades: AtomicU64,
    dropped: [AtomicU64; DropReason::ALL.len()],
    /// Last accepted sequence number + 1; 0 for none.
    last_seq: AtomicU64,
}

/// A copy of a feed's counters.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StatsSnapshot {
    /// Units of input: datagrams (native), text lines (SMI), reports (HID), rows (replay).
    pub received: u64,
    /// Samples that passed every check (valid or not).
    pub accepted: u64,
    /// Well-formed input without a sample (other ET_ lines, other HID reports).
    pub ignored: u64,
    /// Accepted samples flagged invalid by the tracker.
    pub invalid: u64,
    /// Sequence numbers skipped between accepted samples (lost on the way).
    pub lost: u64,
    /// Saccade onsets detected.
    pub saccades: u64,
    pub dropped: Vec<(&'static str, u64)>,
    pub last_seq: Option<u32>,
    /// The reason and detail of the latest drop.
    pub last_drop: Option<String>,
}

impl StatsSnapshot {
    pub fn dropped_total(&self) -> u64 {
        self.dropped.iter().map(|d| d.1).sum()
    }
    pub fn dropped(&self, reason: &str) -> u64 {
        self.dropped
            .iter()
            .find(|d| d.0 == reason)
            .map_or(0, |d| d.1)
    }
}

struct State {
    filter: GazeFilter,
    last_seq: Option<u32>,
    last_t: Option<u64>,
    last_arrival_ns: u64,
    /// The newest published sample, for holding the position through invalid samples.
    published: Option<Sample>,
}

/// The receiving end of a source. Writers (`ingest`) are serialised by a lock the reader never
/// takes; `latest` reads a lock-free slot.
pub struct Feed {
    config: Config,
    screen: Screen,
    checks: Checks,
    stale_ns: u64,
    state: Mutex<State>,
    slot: Slot,
    /// clock_ns of the newest valid sample's arrival + 1; 0 for none.
    last_valid_ns: AtomicU64,
    counters: Counters,
    last_drop: Mutex<Option<String>>,
}

impl Feed {
    pub fn new(config: Config, checks: Checks) -> Result<Self> {
        let screen = config.validate()?;
        Ok(Feed {
            stale_ns: (config.stale_ms * 1e6) as u64,
            state: Mutex::new(State {
                filter: GazeFilter::new(config.filter.clone()),
                last_seq: None,
                last_t: None,
                last_arrival_ns: 0,
                published: None,
            }),
            config,
            screen,
            checks,
            slot: Slot::default(),
            last_valid_ns: AtomicU64::new(0),
            counters: Counters::default(),
            last_drop: Mutex::new(None),
        })
    }

    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The newest sample, never blocking; `stale` is evaluated now.
    pub fn latest(&self) -> Option<Sample> {
        let mut s = self.slot.load()?;
        s.stale = self.is_stale_at(clock_ns());
        Some(s)
    }

    pub fn is_stale_at(&self, now_ns: u64) -> bool {
        match self.last_valid_ns.load(Ordering::Acquire) {
            0 => true,
            t => now_ns.saturating_sub(t - 1) > self.stale_ns,
        }
    }

    pub fn stats(&self) -> StatsSnapshot {
        let c = &self.counters;
        let ld = |a: &AtomicU64| a.load(Ordering::Relaxed);
        StatsSnapshot {
            received: ld(&c.received),
            accepted: ld(&c.accepted),
            ignored: ld(&c.ignored),
            invalid: ld(&c.invalid),
            lost: ld(&c.lost),
            saccades: ld(&c.saccades),
            dropped: DropReason::ALL
                .iter()
                .map(|d| (d.name(), ld(&c.dropped[d.index()])))
                .collect(),
            last_seq: match ld(&c.last_seq) {
                0 => None,
                s => Some((s - 1) as u32),
            },
            last_drop: self.last_drop.lock().map(|g| g.clone()).unwrap_or(None),
        }
    }

    fn drop_input(&self, why: DropReason, detail: impl FnOnce() -> String) {
        self.counters.dropped[why.index()].fetch_add(1, Ordering::Relaxed);
        if let Ok(mut g) = self.last_drop.lock() {
            *g = Some(format!("{}: {}", why.name(), detail()));
        }
    }

    /// Takes one parsed unit of input that was read at `arrival_ns` (`clock_ns`). Returns
    /// whether a sample was accepted.
    pub fn ingest(&self, parsed: Parsed, arrival_ns: u64) -> bool {
        self.ingest_from(parsed, arrival_ns, || "rejected by the parser".into())
    }

    /// `ingest`, with `origin` describing the input in the drop message (size, sender).
    pub fn ingest_from(
        &self,
        parsed: Parsed,
        arrival_ns: u64,
        origin: impl FnOnce() -> String,
    ) -> bool {
        self.counters.received.fetch_add(1, Ordering::Relaxed);
        let raw = match parsed {
            Parsed::Sample(r) => r,
            Parsed::Ignored => {
                self.counters.ignored.fetch_add(1, Ordering::Relaxed);
                return false;
            }
            Parsed::Dropped(why) => {
                self.drop_input(why, origin);
                return false;
            }
        };
        // A poisoned lock means a panic elsewhere; keep serving rather than propagate it.
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        match self.check(&st, &raw, arrival_ns) {
            Err((why, detail)) => {
                self.drop_input(why, || detail);
                false
            }
            Ok(()) => {
                self.accept(&mut st, raw, arrival_ns);
                true
            }
        }
    }

    fn check(
        &self,
        st: &State,
        r: &Raw,
        arrival_ns: u64,
    ) -> std::result::Result<(), (DropReason, String)> {
        if r.t_us >= MAX_T_US {
            return Err((DropReason::BadTimestamp, format!("timestamp {} us", r.t_us)));
        }
        if r.valid {
            if !(r.x.is_finite() && r.y.is_finite()) {
                return Err((
                    DropReason::NonFinite,
                    format!("position ({}, {})", r.x, r.y),
                ));
            }
            let (tx, ty) = self.config.mapping.to_tracker(r.x, r.y, r.normalised);
            if !self.config.mapping.in_range(tx, ty) {
                return Err((
                    DropReason::OutOfRange,
                    format!("position ({tx}, {ty}) in tracker units"),
                ));
            }
        }
        let gap_ns = arrival_ns.saturating_sub(st.last_arrival_ns);
        let fresh = st.last_t.is_none() || gap_ns > self.stale_ns;
        if fresh {
            return Ok(());
        }
        if let (Some(s), Some(last)) = (r.seq, st.last_seq) {
            let d = s.wrapping_sub(last) as i32;
            if d == 0 {
                return Err((DropReason::Duplicate, format!("sequence {s}")));
            }
            if d < 0 {
                return Err((DropReason::OutOfOrder, format!("sequence {s} after {last}")));
            }
        }
        let last_t = st.last_t.unwrap_or(0);
        if r.seq.is_none() && r.t_us == last_t {
            return Err((DropReason::Duplicate, format!("timestamp {} us", r.t_us)));
        }
        if r.t_us < last_t {
            let why = if r.seq.is_none() {
                DropReason::OutOfOrder
            } else {
                DropReason::BadTimestamp
            };
            return Err((why, format!("timestamp {} us after {last_t} us", r.t_us)));
        }
        if self.checks.clock && r.t_us - last_t > gap_ns / 1000 + MAX_CLOCK_LEAD_US {
            return Err((
                DropReason::BadTimestamp,
                format!(
                    "timestamp jumped {} us ahead in {} us of wall time",
                    r.t_us - last_t,
                    gap_ns / 1000
                ),
            ));
        }
        Ok(())
    }

    fn accept(&self, st: &mut State, r: Raw, arrival_ns: u64) {
        let c = &self.counters;
        c.accepted.fetch_add(1, Ordering::Relaxed);
        if let (Some(s), Some(last)) = (r.seq, st.last_seq) {
            let gap = s.wrapping_sub(last);
            if gap > 1 && gap < 1 << 31 {
                c.lost.fetch_add(u64::from(gap - 1), Ordering::Relaxed);
            }
        }
        if let Some(s) = r.seq {
            st.last_seq = Some(s);
            c.last_seq.store(u64::from(s) + 1, Ordering::Relaxed);
        }
        st.last_t = Some(r.t_us);
        st.last_arrival_ns = arrival_ns;
        let m = &self.config.mapping;
        let held = st.published;
        let mut out = Sample {
            t_us: r.t_us,
            x: held.map_or(f64::NAN, |h| h.x),
            y: held.map_or(f64::NAN, |h| h.y),
            raw_x: held.map_or(f64::NAN, |h| h.raw_x),
            raw_y: held.map_or(f64::NAN, |h| h.raw_y),
            valid: r.valid,
            stale: false,
            saccade: false,
            seq: r.seq,
            arrival_ns,
            available_ns: 0,
        };
        if r.valid {
            let (tx, ty) = m.to_tracker(r.x, r.y, r.normalised);
            let (ax, ay) = self.screen.to_deg(tx, ty);
            let f = st.filter.update(r.t_us, ax, ay);
            if f.onset {
                c.saccades.fetch_add(1, Ordering::Relaxed);
            }
            let (fx, fy) = self.screen.from_deg(f.x_deg, f.y_deg);
            (out.x, out.y) = m.to_render(fx, fy);
            (out.raw_x, out.raw_y) = m.to_render(tx, ty);
            out.saccade = f.saccade;
        } else {
            c.invalid.fetch_add(1, Ordering::Relaxed);
            out.saccade = held.is_some_and(|h| h.saccade);
        }
        out.available_ns = clock_ns();
        self.slot.store(&out);
        st.published = Some(out);
        if r.valid {
            self.last_valid_ns.store(arrival_ns + 1, Ordering::Release);
        }
    }
}
