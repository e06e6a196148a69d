//! When the side panel is drawn anew. egui's UI pass and tessellation run only when what the
//! panel shows may have changed: an input event for egui, a change in the viewer's own state (a
//! rebuild, a mode, a screenshot), a repaint egui asked for (an animation, a tooltip) and, for
//! the live stats, at most every `STATS_INTERVAL`. Between UI passes the window draws the last
//! tessellation again (painter.rs), which costs the panel's pixels and no CPU.
//! Pointer motion over the image is the gaze, not the panel's business: it wakes the UI only
//! when it enters or leaves the panel, or drags.

use std::time::{Duration, Instant};

/// The live stats' refresh: 4 times a second.
pub const STATS_INTERVAL: Duration = Duration::from_millis(250);

#[derive(Debug, Default)]
pub struct PanelClock {
    due: bool,
    /// When egui asked to run again, or the stats are next due.
    next: Option<Instant>,
    pointer_in_panel: bool,
}

impl PanelClock {
    /// A window event egui says needs a UI pass (other than pointer motion, see `pointer`).
    pub fn event(&mut self, repaint: bool) {
        self.due |= repaint;
    }

    /// The pointer moved, over the panel or not, with a button held or not.
    pub fn pointer(&mut self, over_panel: bool, dragging: bool) {
        self.due |= over_panel || self.pointer_in_panel || dragging;
        self.pointer_in_panel = over_panel;
    }

    /// Whether the UI runs this frame; `wanted` is the viewer's own request.
    pub fn due(&self, now: Instant, wanted: bool) -> bool {
        self.due || wanted || self.next.is_none_or(|t| now >= t)
    }

    /// The UI ran at `now`; egui wants to run again after `repaint` (Duration::MAX: not).
    pub fn ran(&mut self, now: Instant, repaint: Duration) {
        self.due = repaint.is_zero();
        self.next = Some(now + repaint.min(STATS_INTERVAL));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ui_runs_first_then_on_events_and_at_the_stats_rate() {
        let t0 = Instant::now();
        let mut c = PanelClock::default();
        assert!(c.due(t0, false), "the first frame lays the window out");
        c.ran(t0, Duration::MAX);
        assert!(!c.due(t0 + Duration::from_millis(10), false));
        assert!(
            c.due(t0 + Duration::from_millis(10), true),
            "the viewer asked"
        );
        assert!(c.due(t0 + STATS_INTERVAL, false), "the live stats");
        c.event(true);
        assert!(
            c.due(t0 + Duration::from_millis(10), false),
            "an input event"
        );
        c.ran(t0, Duration::ZERO);
        assert!(c.due(t0, false), "egui asked for the next frame");
        c.ran(t0, Duration::from_millis(50));
        assert!(!c.due(t0 + Duration::from_millis(40), false));
        assert!(
            c.due(t0 + Duration::from_millis(50), false),
            "egui's own delay"
        );
    }

    #[test]
    fn pointer_motion_over_the_image_does_not_wake_the_ui() {
        let t0 = Instant::now();
        let mut c = PanelClock::default();
        c.ran(t0, Duration::MAX);
        c.pointer(false, false);
        assert!(!c.due(t0, false));
        c.pointer(true, false);
        assert!(c.due(t0, false), "entering the panel");
        c.ran(t0, Duration::MAX);
        c.pointer(false, false);
        assert!(c.due(t0, false), "leaving it (hover ends)");
        c.ran(t0, Duration::MAX);
        c.pointer(false, true);
        assert!(c.due(t0, false), "a drag");
    }
}
