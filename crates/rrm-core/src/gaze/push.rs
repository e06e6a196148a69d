//! A source fed by its owner: samples pushed one at a time (from Python, a test, a window's
//! pointer), or raw HID input reports parsed by the device's report descriptor.

use super::hid::Descriptor;
use super::{clock_ns, Checks, Config, DropReason, Feed, Parsed, Raw, Source};
use crate::error::{Error, Result};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

pub struct PushSource {
    feed: Arc<Feed>,
    descriptor: Option<Descriptor>,
    open: AtomicBool,
}

impl PushSource {
    /// With `descriptor`, `push_report` parses HID reports by it (it must describe an eye
    /// tracker). `check_clock` holds timestamps to the wall clock, as a live tracker's are.
    pub fn new(config: Config, descriptor: Option<&[u8]>, check_clock: bool) -> Result<Self> {
        let descriptor = descriptor.map(Descriptor::eye_tracker).transpose()?;
        let feed = Arc::new(Feed::new(config, Checks { clock: check_clock })?);
        Ok(PushSource {
            feed,
            descriptor,
            open: AtomicBool::new(true),
        })
    }

    /// One sample in tracker units; whether it was accepted (a drop is counted by reason).
    pub fn push(
        &self,
        t_us: u64,
        x: f64,
        y: f64,
        valid: bool,
        seq: Option<u32>,
        normalised: bool,
    ) -> bool {
        let parsed = if valid && !(x.is_finite() && y.is_finite()) {
            Parsed::Dropped(DropReason::NonFinite)
        } else {
            Parsed::Sample(Raw {
                t_us,
                x,
                y,
                valid,
                normalised,
                seq,
            })
        };
        self.feed.ingest(parsed, clock_ns())
    }

    /// One HID input report (report-id byte first when the device uses ids).
    pub fn push_report(&self, report: &[u8]) -> Result<bool> {
        let d = self.descriptor.as_ref().ok_or_else(|| {
            Error::Unsupported(
                "push_report needs a PushSource made with a HID report descriptor".into(),
            )
        })?;
        Ok(self.feed.ingest(d.parse_sample(report), clock_ns()))
    }
}

impl Source for Arc<PushSource> {
    fn feed(&self) -> &Arc<Feed> {
        &self.feed
    }
    fn running(&self) -> bool {
        self.open.load(Ordering::Relaxed)
    }
    fn close(&mut self) {
        self.open.store(false, Ordering::Relaxed);
    }
}
