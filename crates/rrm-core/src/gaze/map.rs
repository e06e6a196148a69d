//! Coordinates: tracker units to render pixels, and pixels to visual angle on a physical screen.
//!
//! Every screen has its origin at the top-left corner with y growing downwards, and the eye on
//! the perpendicular through the screen centre (the same geometry `schedule::Display` gives the
//! schedule).

use crate::error::{invalid, Result};
use crate::schedule::Display;

/// A physical screen: its size in pixels (or any tracker unit) and in metres, and the eye's
/// distance from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Screen {
    pub size_px: (f64, f64),
    pub width_m: f64,
    pub height_m: f64,
    pub distance_m: f64,
}

impl Screen {
    pub fn new(size_px: (f64, f64), display: Display) -> Result<Self> {
        display.validate()?;
        let (w, h) = size_px;
        if !(w.is_finite() && h.is_finite() && w > 0.0 && h > 0.0 && w < 1e9 && h < 1e9) {
            return Err(invalid(format!(
                "screen size in pixels must be finite and in (0, 1e9), got {w} x {h}"
            )));
        }
        Ok(Screen {
            size_px,
            width_m: f64::from(display.width_m),
            height_m: f64::from(display.height_m),
            distance_m: f64::from(display.distance_m),
        })
    }

    /// Offset from the screen centre in metres.
    fn metres(&self, x: f64, y: f64) -> (f64, f64) {
        (
            (x / self.size_px.0 - 0.5) * self.width_m,
            (y / self.size_px.1 - 0.5) * self.height_m,
        )
    }

    /// Horizontal and vertical angle (degrees) of the line of sight through pixel (x, y),
    /// measured from the line through the screen centre.
    pub fn to_deg(&self, x: f64, y: f64) -> (f64, f64) {
        let (mx, my) = self.metres(x, y);
        (
            (mx / self.distance_m).atan().to_degrees(),
            (my / self.distance_m).atan().to_degrees(),
        )
    }

    /// The pixel the line of sight at angles (ax, ay) degrees meets; the inverse of `to_deg`.
    pub fn from_deg(&self, ax: f64, ay: f64) -> (f64, f64) {
        let mx = self.distance_m * ax.to_radians().tan();
        let my = self.distance_m * ay.to_radians().tan();
        (
            (mx / self.width_m + 0.5) * self.size_px.0,
            (my / self.height_m + 0.5) * self.size_px.1,
        )
    }

    /// Angle in degrees between the lines of sight through two pixels.
    pub fn separation_deg(&self, a: (f64, f64), b: (f64, f64)) -> f64 {
        let (ax, ay) = self.metres(a.0, a.1);
        let (bx, by) = self.metres(b.0, b.1);
        let d = self.distance_m;
        let dot = ax * bx + ay * by + d * d;
        let cross =
            ((ay * d - d * by).powi(2) + (d * bx - ax * d).powi(2) + (ax * by - ay * bx).powi(2))
                .sqrt();
        // atan2 of |a x b| and a . b stays accurate for tiny angles, where acos would not.
        cross.atan2(dot).to_degrees()
    }

    /// Half the screen's angular extent (degrees), horizontally and vertically.
    pub fn half_extent_deg(&self) -> (f64, f64) {
        (
            (0.5 * self.width_m / self.distance_m).atan().to_degrees(),
            (0.5 * self.height_m / self.distance_m).atan().to_degrees(),
        )
    }

    /// Pixel (x, y) of this screen re-expressed on `dst` along the same line of sight, so a
    /// trace recorded on one display lands at the same eccentricities on another.
    pub fn remap_to(&self, dst: &Screen, x: f64, y: f64) -> (f64, f64) {
        let (ax, ay) = self.to_deg(x, y);
        dst.from_deg(ax, ay)
    }
}

/// Where the render window sits on the tracker's screen, and its resolution.
///
/// Tracker coordinates are in the tracker's units over its whole screen (`tracker_size`, pixels
/// for UDP trackers, micrometres for HID ones), or normalised to [0, 1] when a datagram says so.
/// The render window covers `window_size` tracker units from `window_offset`, and is drawn at
/// `render_size` pixels. A render smaller than the screen thus still puts the fovea where the
/// eye is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mapping {
    pub tracker_size: (f64, f64),
    pub window_offset: (f64, f64),
    pub window_size: (f64, f64),
    pub render_size: (f64, f64),
}

impl Default for Mapping {
    /// A 1920x1080 tracker screen shown whole at 1920x1080.
    fn default() -> Self {
        Mapping::identity((1920.0, 1080.0))
    }
}

impl Mapping {
    /// The render covers the whole tracker screen at the tracker's own resolution.
    pub fn identity(size: (f64, f64)) -> Self {
        Mapping {
            tracker_size: size,
            window_offset: (0.0, 0.0),
            window_size: size,
            render_size: size,
        }
    }

    pub fn validate(&self) -> Result<()> {
        let pos = |what: &str, (a, b): (f64, f64)| {
            if a.is_finite() && b.is_finite() && a > 0.0 && b > 0.0 && a < 1e9 && b < 1e9 {
                Ok(())
            } else {
                Err(invalid(format!(
                    "{what} must be two finite numbers in (0, 1e9), got ({a}, {b})"
                )))
            }
        };
        pos("tracker_size", self.tracker_size)?;
        pos("window_size", self.window_size)?;
        pos("render_size", self.render_size)?;
        let (ox, oy) = self.window_offset;
        if !(ox.is_finite() && oy.is_finite() && ox.abs() < 1e9 && oy.abs() < 1e9) {
            return Err(invalid(format!(
                "window_offset must be finite, got ({ox}, {oy})"
            )));
        }
        Ok(())
    }

    /// Tracker units on the tracker's screen; `normalised` coordinates are fractions of it.
    pub fn to_tracker(&self, x: f64, y: f64, normalised: bool) -> (f64, f64) {
        if normalised {
            (x * self.tracker_size.0, y * self.tracker_size.1)
        } else {
            (x, y)
        }
    }

    /// Tracker units to render pixels.
    pub fn to_render(&self, x: f64, y: f64) -> (f64, f64) {
        (
            (x - self.window_offset.0) * self.render_size.0 / self.window_size.0,
            (y - self.window_offset.1) * self.render_size.1 / self.window_size.1,
        )
    }

    /// Render pixels back to tracker units (the inverse of `to_render`).
    pub fn to_tracker_from_render(&self, x: f64, y: f64) -> (f64, f64) {
        (
            x * self.window_size.0 / self.render_size.0 + self.window_offset.0,
            y * self.window_size.1 / self.render_size.1 + self.window_offset.1,
        )
    }

    /// Whether a tracker position is plausible: within the tracker screen widened by one
    /// screen size on every side. Positions beyond are dropped as out of range.
    pub fn in_range(&self, x: f64, y: f64) -> bool {
        let (w, h) = self.tracker_size;
        (-w..=2.0 * w).contains(&x) && (-h..=2.0 * h).contains(&y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn screen() -> Screen {
        Screen::new((1920.0, 1080.0), Display::default()).unwrap()
    }

    #[test]
    fn centre_is_zero_degrees_and_round_trips() {
        let s = screen();
        assert_eq!(s.to_deg(960.0, 540.0), (0.0, 0.0));
        for &(x, y) in &[(0.0, 0.0), (1919.0, 3.0), (100.5, 1000.25), (-50.0, 2000.0)] {
            let (ax, ay) = s.to_deg(x, y);
            let (bx, by) = s.from_deg(ax, ay);
            assert!((bx - x).abs() < 1e-9 && (by - y).abs() < 1e-9, "{x},{y}");
        }
    }

    #[test]
    fn separation_matches_known_angles() {
        let s = screen();
        // 5 degrees right of centre: 0.6 m * tan 5 deg = 52.49 mm = 189.7 px on a 531 mm screen.
        let (x5, _) = s.from_deg(5.0, 0.0);
        assert!((x5 - 960.0 - 189.7).abs() < 0.1, "{x5}");
        let sep = s.separation_deg((960.0, 540.0), (x5, 540.0));
        assert!((sep - 5.0).abs() < 1e-9, "{sep}");
        // Off-axis the same pixel distance subtends a smaller angle.
        let off = s.separation_deg((0.0, 540.0), (189.7, 540.0));
        assert!(off < 5.0 && off > 4.0, "{off}");
        assert!(s.separation_deg((3.0, 4.0), (3.0, 4.0)).abs() < 1e-12);
    }

    #[test]
    fn remap_keeps_eccentricity() {
        let a = Screen::new(
            (576.0, 304.0),
            Display {
                width_m: 0.475,
                height_m: 0.2506,
                distance_m: 0.753,
            },
        )
        .unwrap();
        let b = screen();
        for &(x, y) in &[(0.0, 0.0), (288.0, 152.0), (500.0, 20.0)] {
            let (u, v) = a.remap_to(&b, x, y);
            let (ax, ay) = a.to_deg(x, y);
            let (bx, by) = b.to_deg(u, v);
            assert!((ax - bx).abs() < 1e-9 && (ay - by).abs() < 1e-9);
        }
        assert_eq!(a.remap_to(&b, 288.0, 152.0), (960.0, 540.0));
    }

    #[test]
    fn window_mapping() {
        let m = Mapping {
            tracker_size: (1920.0, 1080.0),
            window_offset: (100.0, 50.0),
            window_size: (800.0, 600.0),
            render_size: (400.0, 300.0),
        };
        m.validate().unwrap();
        assert_eq!(m.to_render(100.0, 50.0), (0.0, 0.0));
        assert_eq!(m.to_render(900.0, 650.0), (400.0, 300.0));
        assert_eq!(m.to_tracker(0.5, 0.5, true), (960.0, 540.0));
        assert_eq!(m.to_tracker_from_render(200.0, 150.0), (500.0, 350.0));
        assert!(m.in_range(-1920.0, 2160.0) && !m.in_range(-1921.0, 0.0));
        let bad = Mapping {
            render_size: (0.0, 1.0),
            ..m
        };
        assert!(bad.validate().is_err());
    }
}
