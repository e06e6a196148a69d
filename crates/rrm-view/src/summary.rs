//! The run's summary (`--summary-json`): one JSON object written when the viewer ends, whether
//! it closed or failed: how long it ran, the frames it showed, what the gaze source received
//! and what became of it (accepted, ignored, dropped by reason, the source's own counters),
//! and the error that ended it. A soak run (`python -m rrm.soak`) reads it.

use crate::failure::Failure;
use rrm_core::gaze::StatsSnapshot;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::Write;
use std::path::Path;

#[derive(Debug, Serialize)]
pub struct Gaze {
    pub source: String,
    /// Units of input (datagrams, lines, reports, rows): each is accepted, ignored or dropped.
    pub received: u64,
    pub accepted: u64,
    pub ignored: u64,
    pub invalid: u64,
    pub lost: u64,
    pub saccades: u64,
    /// Every reason, zero or not, so a reader sees the whole list.
    pub dropped: BTreeMap<&'static str, u64>,
    /// The source's own counters (a UDP source's socket errors).
    pub counters: BTreeMap<&'static str, u64>,
}

impl Gaze {
    pub fn new(source: &str, s: &StatsSnapshot, counters: Vec<(&'static str, u64)>) -> Self {
        Gaze {
            source: source.into(),
            received: s.received,
            accepted: s.accepted,
            ignored: s.ignored,
            invalid: s.invalid,
            lost: s.lost,
            saccades: s.saccades,
            dropped: s.dropped.iter().copied().collect(),
            counters: counters.into_iter().collect(),
        }
    }
}

#[derive(Debug, Serialize)]
pub struct Summary {
    pub frames: u64,
    /// From the first frame's start to the end.
    pub seconds: f64,
    pub gaze: Gaze,
    /// The exit status (0 closed) and the error's message, as the viewer reports them.
    pub status: i32,
    pub error: Option<String>,
}

impl Summary {
    /// `outcome`: the failure that ended the run, None when it closed.
    pub fn new(frames: u64, seconds: f64, gaze: Gaze, outcome: Option<&Failure>) -> Self {
        Summary {
            frames,
            seconds,
            gaze,
            status: outcome.map_or(0, Failure::status),
            error: outcome.map(|f| f.message().to_string()),
        }
    }
}

/// The summary's file, created before the window opens (so an unusable path is a bad
/// configuration) and written at the end.
pub struct SummaryFile {
    file: File,
}

impl SummaryFile {
    pub fn create(path: &Path) -> Result<Self, String> {
        let file =
            File::create(path).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        Ok(SummaryFile { file })
    }

    pub fn write(mut self, s: &Summary) -> Result<(), String> {
        let text = serde_json::to_string(s).expect("a summary of numbers and strings serialises");
        writeln!(self.file, "{text}")
            .and_then(|()| self.file.sync_all())
            .map_err(|e| format!("--summary-json: {e}"))
    }
}
