//! Gaze input: samples, sources (UDP, replay, HID reports and samples pushed from Python), the
//! wire-format parsers, the filter stage between a source and the renderer, and coordinate
//! mapping.
//!
//! Every source owns a [`Feed`]: its receiver thread parses input, checks it (`feed.rs`),
//! filters it (`filter.rs`), maps it to render pixels (`map.rs`) and publishes the newest
//! sample into a lock-free slot (`slot.rs`). The renderer reads that slot with
//! [`Feed::latest`], which never blocks and never waits for the receiver thread.

pub mod feed;
pub mod filter;
pub mod follow;
pub mod hid;
pub mod map;
pub mod native;
pub mod push;
pub mod recorded;
pub mod replay;
pub mod slot;
pub mod smi;
pub mod synthetic;
pub mod udp;

use std::sync::{Arc, OnceLock};
use std::time::Instant;

pub use feed::{Checks, Config, Feed, StatsSnapshot};
pub use filter::{FilterConfig, OneEuro};
pub use follow::{Followed, Follower};
pub use map::{Mapping, Screen};
pub use push::PushSource;
pub use recorded::{RecordFormat, Recording};
pub use replay::{ReplaySource, Trace};
pub use udp::{socket_addr, Format, UdpSource};

/// One measurement as a parser delivers it, in the tracker's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Raw {
    /// Tracker clock, microseconds.
    pub t_us: u64,
    pub x: f64,
    pub y: f64,
    pub valid: bool,
    /// x and y are fractions of the tracker screen rather than tracker units.
    pub normalised: bool,
    /// Sequence number, for formats that carry one.
    pub seq: Option<u32>,
}

/// The newest sample of a source, as the renderer sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Tracker clock of the newest accepted sample, microseconds.
    pub t_us: u64,
    /// Filtered gaze in render pixels: the newest valid position, held through invalid samples
    /// and staleness; NaN before the first valid sample.
    pub x: f64,
    pub y: f64,
    /// Unfiltered gaze of the newest valid sample, render pixels.
    pub raw_x: f64,
    pub raw_y: f64,
    /// Whether the newest accepted sample was valid (false during a blink or lost track).
    pub valid: bool,
    /// No valid sample arrived within the staleness timeout.
    pub stale: bool,
    /// The saccade detector's state at the newest valid sample.
    pub saccade: bool,
    pub seq: Option<u32>,
    /// [`clock_ns`] when the newest sample's input was read from the wire or file.
    pub arrival_ns: u64,
    /// [`clock_ns`] when it was published to the renderer.
    pub available_ns: u64,
}

impl Sample {
    /// Whether x and y hold a position (a valid sample has arrived at some point).
    pub fn has_position(&self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

/// Why an input was dropped. Every drop is counted under its reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DropReason {
    Empty,
    Truncated,
    Oversized,
    BadMagic,
    BadVersion,
    BadFlags,
    NonFinite,
    OutOfRange,
    BadTimestamp,
    Duplicate,
    OutOfOrder,
    Garbage,
}

impl DropReason {
    pub const ALL: [DropReason; 12] = [
        DropReason::Empty,
        DropReason::Truncated,
        DropReason::Oversized,
        DropReason::BadMagic,
        DropReason::BadVersion,
        DropReason::BadFlags,
        DropReason::NonFinite,
        DropReason::OutOfRange,
        DropReason::BadTimestamp,
        DropReason::Duplicate,
        DropReason::OutOfOrder,
        DropReason::Garbage,
    ];

    pub fn name(self) -> &'static str {
        match self {
            DropReason::Empty => "empty",
            DropReason::Truncated => "truncated",
            DropReason::Oversized => "oversized",
            DropReason::BadMagic => "bad_magic",
            DropReason::BadVersion => "bad_version",
            DropReason::BadFlags => "bad_flags",
            DropReason::NonFinite => "non_finite",
            DropReason::OutOfRange => "out_of_range",
            DropReason::BadTimestamp => "bad_timestamp",
            DropReason::Duplicate => "duplicate",
            DropReason::OutOfOrder => "out_of_order",
            DropReason::Garbage => "garbage",
        }
    }

    fn index(self) -> usize {
        DropReason::ALL.iter().position(|&d| d == self).unwrap_or(0)
    }
}

/// What a parser makes of one unit of input (a datagram, a text line, a HID report).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Parsed {
    Sample(Raw),
    /// Well-formed input that carries no sample (other `ET_` lines, other HID reports).
    Ignored,
    Dropped(DropReason),
}

/// Nanoseconds on a monotonic clock shared by every source in the process (and exposed to
/// Python), so arrival and availability times can be compared across threads.
pub fn clock_ns() -> u64 {
    static BASE: OnceLock<Instant> = OnceLock::new();
    BASE.get_or_init(Instant::now).elapsed().as_nanos() as u64
}

/// Anything that delivers gaze: it owns a feed the renderer can read without blocking. A source
/// starts receiving when it is made and stops on `close()` or drop.
pub trait Source: Send {
    fn feed(&self) -> &Arc<Feed>;

    fn latest(&self) -> Option<Sample> {
        self.feed().latest()
    }

    /// Whether the receiver still delivers: false once closed, or when it ended on its own (a
    /// replay at the end of its trace, a receiver thread that died).
    fn running(&self) -> bool;

    /// Stops the receiver and waits for it; idempotent. `latest()` keeps the last sample.
    fn close(&mut self);

    /// The source's own counters beside the feed's (socket errors, say), by name.
    fn counters(&self) -> Vec<(&'static str, u64)> {
        Vec::new()
    }

    /// Whether it delivered all it ever will (a replay that reached the end of its trace).
    fn finished(&self) -> bool {
        false
    }
}
