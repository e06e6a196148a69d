//! Gaze following: a renderer takes its attached source's newest filtered sample just before a
//! frame is encoded. A stale source (or one that never delivered a position) leaves the gaze
//! alone, so the fovea holds; saccades pass through, because the filter hands saccade samples
//! on unsmoothed (`filter.rs`), and every fresh sample is used as it is.

use super::{clock_ns, Feed};
use crate::error::{invalid, Result};
use std::sync::Arc;

/// What the follower did for one frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Followed {
    /// The position the frame used, render pixels; None when the fovea held.
    pub position: Option<(f32, f32)>,
    /// Milliseconds from the newest sample's arrival to the frame's encode; None before the
    /// first sample.
    pub age_ms: Option<f64>,
    pub stale: bool,
    pub saccade: bool,
}

/// A feed attached to a renderer of a given size.
pub struct Follower {
    feed: Arc<Feed>,
}

impl Follower {
    /// Fails unless the feed maps gaze to a `size` render.
    pub fn new(feed: Arc<Feed>, size: (u32, u32)) -> Result<Self> {
        let (w, h) = size;
        let rs = feed.config().mapping.render_size;
        if rs != (f64::from(w), f64::from(h)) {
            return Err(invalid(format!(
                "the source maps gaze to a {} x {} render but this renderer is {w} x {h}; \
                 make the source with mapping=rrm.gaze.Mapping(..., render_size=({w}, {h}))",
                rs.0, rs.1
            )));
        }
        Ok(Follower { feed })
    }

    pub fn feed(&self) -> &Arc<Feed> {
        &self.feed
    }

    /// The newest sample, read now without blocking.
    pub fn take(&self) -> Followed {
        let Some(s) = self.feed.latest() else {
            return Followed {
                stale: true,
                ..Followed::default()
            };
        };
        let now = clock_ns();
        let usable = s.has_position() && !s.stale;
        Followed {
            position: usable.then_some((s.x as f32, s.y as f32)),
            age_ms: Some(now.saturating_sub(s.arrival_ns) as f64 * 1e-6),
            stale: s.stale,
            saccade: s.saccade,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gaze::{Checks, Config, Mapping, Parsed, Raw};

    fn feed(size: (f64, f64), stale_ms: f64) -> Arc<Feed> {
        let config = Config {
            mapping: Mapping::identity(size),
            stale_ms,
            ..Config::default()
        };
        Arc::new(Feed::new(config, Checks { clock: false }).unwrap())
    }

    fn push(f: &Feed, t_us: u64, x: f64, y: f64, valid: bool) {
        let raw = Raw {
            t_us,
            x,
            y,
            valid,
            normalised: false,
            seq: None,
        };
        assert!(f.ingest(Parsed::Sample(raw), clock_ns()));
    }

    #[test]
    fn a_source_of_another_size_is_refused() {
        let e = Follower::new(feed((640.0, 480.0), 100.0), (320, 240));
        assert!(e.err().unwrap().to_string().contains("640 x 480"));
    }

    #[test]
    fn nothing_yet_holds_and_reports_stale() {
        let f = Follower::new(feed((64.0, 64.0), 100.0), (64, 64)).unwrap();
        let got = f.take();
        assert_eq!((got.position, got.age_ms, got.stale), (None, None, true));
    }

    #[test]
    fn a_fresh_sample_is_used_and_its_age_is_measured() {
        let fd = feed((64.0, 64.0), 3.6e6);
        let f = Follower::new(fd.clone(), (64, 64)).unwrap();
        push(&fd, 1_000, 10.0, 20.0, true);
        let got = f.take();
        // The first sample of a One Euro filter is passed through exactly.
        assert_eq!(got.position, Some((10.0, 20.0)));
        assert!(!got.stale && got.age_ms.unwrap() >= 0.0);
    }

    #[test]
    fn a_stale_source_holds_the_fovea() {
        // A 1 ns staleness timeout makes every sample stale by the time it is read.
        let fd = feed((64.0, 64.0), 1e-6);
        let f = Follower::new(fd.clone(), (64, 64)).unwrap();
        push(&fd, 1_000, 10.0, 20.0, true);
        let got = f.take();
        assert!(got.stale);
        assert_eq!(got.position, None);
    }

    #[test]
    fn an_invalid_sample_keeps_the_last_position() {
        let fd = feed((64.0, 64.0), 3.6e6);
        let f = Follower::new(fd.clone(), (64, 64)).unwrap();
        push(&fd, 1_000, 10.0, 20.0, true);
        push(&fd, 2_000, 0.0, 0.0, false);
        assert_eq!(f.take().position, Some((10.0, 20.0)));
    }
}
