//! The per-frame log (`--stats-json`): one JSON object per line, written as frames are shown,
//! so what an experiment keeps is what the person saw.

use serde::Serialize;
use std::io::{self, Write};
use std::path::Path;
use std::time::Instant;

/// One presented frame, a JSON object in field order.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Record {
    pub frame: u64,
    /// Gaze as used for the frame, image pixels.
    pub gaze: (f32, f32),
    /// Traced foveal rectangle [x0, y0, x1, y1), image pixels.
    pub fovea: Option<[u32; 4]>,
    /// Renderer CPU time (schedule, encode, submit).
    pub cpu_ms: f64,
    /// Sum of the renderer's GPU pass times (timestamps), or its submit-to-done wall time.
    pub gpu_ms: f64,
    /// From the end of the frame's step to the start of the next: the window's paint (the
    /// image's copy, the marks, the panel) and present.
    pub present_ms: f64,
    /// Start of this frame's UI to the start of the next.
    pub frame_ms: f64,
    pub gaze_age_ms: Option<f64>,
    pub gaze_stale: bool,
    pub gaze_drops: u64,
    pub mode: &'static str,
    pub overlays: Vec<&'static str>,
    pub paused: bool,
    /// The image on the window, physical pixels [x, y, width, height].
    pub image: [u32; 4],
    pub rays: u64,
    /// The physics step before this frame (wall time), and its balls on a coarse cut; None
    /// without `--physics`.
    pub physics_ms: Option<f64>,
    pub coarse_bodies: Option<u32>,
    /// How the image reaches the screen: "copy" (copies into the frame buffer and the
    /// surface) or "draw" (a fragment pass: the surface takes no copies).
    pub blit: &'static str,
    /// Frames per peripheral refresh cycle (1 in full refresh).
    pub n: u32,
    /// When the frame's present returned, microseconds on CLOCK_MONOTONIC: the clock of LSL's
    /// `local_clock()` on Linux, so `rrm view --lsl-markers` stamps the frame with it; None on
    /// other systems.
    pub present_clock_us: Option<u64>,
    // Added after present_clock_us, so that older keys keep their place in the line.
    /// The schedule's rates ("uniform" or "eccentricity").
    pub rates: &'static str,
    /// Whether the gaze source reported a saccade, and the primary rays the saccade refresh
    /// added (FrameStats::saccade, saccade_rays).
    pub saccade: bool,
    pub saccade_rays: u64,
}

/// `at` on CLOCK_MONOTONIC, microseconds (Instant's clock on Linux, which Instant does not
/// expose: read now with clock_gettime, less the time since `at`).
pub fn monotonic_us(at: Instant) -> Option<u64> {
    #[cfg(target_os = "linux")]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime only writes the timespec it is given.
        if unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) } != 0 {
            return None;
        }
        let now_us = ts.tv_sec as u64 * 1_000_000 + ts.tv_nsec as u64 / 1_000;
        Some(now_us.saturating_sub(at.elapsed().as_micros() as u64))
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = at;
        None
    }
}

/// The log's JSON style, which its readers (tests/view_helpers.py, rrm.view_bench) and the
/// experiments' scripts have seen from the start: ", " and ": " between items, every float
/// with 4 decimals (serde_json writes a non-finite one as null).
struct Style;

impl serde_json::ser::Formatter for Style {
    fn begin_array_value<W: ?Sized + Write>(&mut self, w: &mut W, first: bool) -> io::Result<()> {
        if first {
            Ok(())
        } else {
            w.write_all(b", ")
        }
    }

    fn begin_object_key<W: ?Sized + Write>(&mut self, w: &mut W, first: bool) -> io::Result<()> {
        self.begin_array_value(w, first)
    }

    fn begin_object_value<W: ?Sized + Write>(&mut self, w: &mut W) -> io::Result<()> {
        w.write_all(b": ")
    }

    fn write_f32<W: ?Sized + Write>(&mut self, w: &mut W, v: f32) -> io::Result<()> {
        self.write_f64(w, f64::from(v))
    }

    fn write_f64<W: ?Sized + Write>(&mut self, w: &mut W, v: f64) -> io::Result<()> {
        write!(w, "{v:.4}")
    }
}

impl Record {
    pub fn json(&self) -> String {
        let mut out = Vec::new();
        let mut ser = serde_json::Serializer::with_formatter(&mut out, Style);
        self.serialize(&mut ser)
            .expect("a record of numbers and strings always serialises");
        String::from_utf8(out).expect("serde_json writes UTF-8")
    }
}

pub struct StatsLog {
    out: std::io::BufWriter<std::fs::File>,
}

impl StatsLog {
    pub fn create(path: &Path) -> Result<Self, String> {
        let f = std::fs::File::create(path)
            .map_err(|e| format!("cannot write the stats log {}: {e}", path.display()))?;
        Ok(StatsLog {
            out: std::io::BufWriter::new(f),
        })
    }

    /// Appends one record and flushes it, so a reader polling the file sees whole lines.
    pub fn write(&mut self, r: &Record) -> Result<(), String> {
        writeln!(self.out, "{}", r.json())
            .and_then(|_| self.out.flush())
            .map_err(|e| format!("writing the stats log: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_is_one_line_of_json_with_nulls_for_missing_values() {
        let r = Record {
            frame: 3,
            gaze: (1.5, 2.0),
            fovea: Some([0, 1, 2, 3]),
            gpu_ms: f64::NAN,
            mode: "rrm",
            overlays: vec!["fovea"],
            ..Record::default()
        };
        let j = r.json();
        assert!(!j.contains('\n'));
        assert!(j.contains("\"fovea\": [0, 1, 2, 3]"), "{j}");
        assert!(
            j.contains("\"gpu_ms\": null") && j.contains("\"gaze_age_ms\": null"),
            "{j}"
        );
        assert!(j.contains("\"overlays\": [\"fovea\"]"), "{j}");
    }

    #[test]
    fn present_times_are_on_the_monotonic_clock() {
        // Linux: CLOCK_MONOTONIC read twice brackets an Instant taken between the reads.
        let before = monotonic_us(Instant::now());
        let at = Instant::now();
        let t = monotonic_us(at);
        if cfg!(target_os = "linux") {
            let (b, t) = (before.unwrap(), t.unwrap());
            // Each reading rounds down to the microsecond: allow the two roundings.
            assert!(t + 2 >= b && t < b + 1_000_000, "{b} {t}");
        } else {
            assert!(t.is_none());
        }
    }

    #[test]
    fn a_record_reads_byte_for_byte_as_the_log_always_has() {
        let r = Record {
            frame: 12,
            gaze: (480.25, 270.0),
            fovea: None,
            cpu_ms: 0.123_456,
            gpu_ms: 3.0,
            present_ms: f64::INFINITY,
            frame_ms: 16.666_666,
            gaze_age_ms: Some(1.5),
            gaze_stale: true,
            gaze_drops: 7,
            mode: "reproject",
            overlays: vec!["fovea", "cursor"],
            paused: false,
            image: [300, 0, 960, 540],
            rays: 123_456,
            physics_ms: None,
            coarse_bodies: Some(3),
            blit: "copy",
            n: 12,
            present_clock_us: Some(1_234_567_890_123),
            rates: "eccentricity",
            saccade: true,
            saccade_rays: 96,
        };
        assert_eq!(
            r.json(),
            "{\"frame\": 12, \"gaze\": [480.2500, 270.0000], \"fovea\": null, \"cpu_ms\": 0.1235, \
             \"gpu_ms\": 3.0000, \"present_ms\": null, \"frame_ms\": 16.6667, \"gaze_age_ms\": \
             1.5000, \"gaze_stale\": true, \"gaze_drops\": 7, \"mode\": \"reproject\", \"overlays\": \
             [\"fovea\", \"cursor\"], \"paused\": false, \"image\": [300, 0, 960, 540], \"rays\": \
             123456, \"physics_ms\": null, \"coarse_bodies\": 3, \"blit\": \"copy\", \"n\": 12, \
             \"present_clock_us\": 1234567890123, \"rates\": \"eccentricity\", \"saccade\": true, \
             \"saccade_rays\": 96}"
        );
        let empty = Record {
            overlays: vec![],
            ..Record::default()
        };
        assert!(
            empty.json().contains("\"overlays\": [], "),
            "{}",
            empty.json()
        );
    }
}
