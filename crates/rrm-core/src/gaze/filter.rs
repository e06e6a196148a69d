//! The filter stage between a source and the renderer: the One Euro filter (Casiez, Roussel and
//! Vogel, CHI 2012) against jitter, and velocity-threshold saccade detection.
//!
//! Both work in degrees of visual angle (per-axis angles from the screen centre, `map.rs`), so
//! their parameters do not depend on the screen's resolution: `beta` is per deg/s and the
//! saccade threshold is in deg/s.

use crate::error::{invalid, Result};

/// Filter parameters; `Default` suits 60-1000 Hz trackers at desktop viewing distances.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterConfig {
    /// Off: samples pass through unfiltered (saccades are still detected).
    pub enabled: bool,
    /// One Euro: cutoff frequency at rest, Hz. Lower removes more jitter during fixations.
    pub min_cutoff: f64,
    /// One Euro: cutoff increase per deg/s of speed. Higher lags less during movement.
    pub beta: f64,
    /// One Euro: cutoff for the speed estimate, Hz.
    pub d_cutoff: f64,
    /// Saccade threshold on the smoothed gaze speed, deg/s; 0 disables detection.
    pub saccade_deg_s: f64,
    /// Low-pass cutoff of the speed used for saccade detection, Hz.
    pub velocity_cutoff_hz: f64,
    /// During a saccade the output follows the raw gaze (and the One Euro filter restarts from
    /// it), so the fovea lands with the eye instead of gliding after it.
    pub saccade_passthrough: bool,
    /// A gap longer than this between valid samples (ms) restarts the filter.
    pub reset_gap_ms: f64,
}

impl Default for FilterConfig {
    fn default() -> Self {
        FilterConfig {
            enabled: true,
            min_cutoff: 1.0,
            beta: 0.3,
            d_cutoff: 1.0,
            saccade_deg_s: 100.0,
            velocity_cutoff_hz: 40.0,
            saccade_passthrough: true,
            reset_gap_ms: 100.0,
        }
    }
}

impl FilterConfig {
    pub fn validate(&self) -> Result<()> {
        let pos = |what: &str, v: f64, max: f64| {
            if v.is_finite() && v > 0.0 && v <= max {
                Ok(())
            } else {
                Err(invalid(format!("{what} must be in (0, {max}], got {v}")))
            }
        };
        pos("min_cutoff", self.min_cutoff, 1e4)?;
        pos("d_cutoff", self.d_cutoff, 1e4)?;
        pos("velocity_cutoff_hz", self.velocity_cutoff_hz, 1e4)?;
        pos("reset_gap_ms", self.reset_gap_ms, 3.6e6)?;
        if !(self.beta.is_finite() && (0.0..=1e4).contains(&self.beta)) {
            return Err(invalid(format!(
                "beta must be in [0, 10000], got {}",
                self.beta
            )));
        }
        if !(self.saccade_deg_s.is_finite() && (0.0..=1e5).contains(&self.saccade_deg_s)) {
            return Err(invalid(format!(
                "saccade_deg_s must be in [0, 100000] (0 disables), got {}",
                self.saccade_deg_s
            )));
        }
        Ok(())
    }
}

/// Smoothing factor of a first-order low-pass at `cutoff` Hz for a step of `dt` seconds.
fn alpha(cutoff: f64, dt: f64) -> f64 {
    let tau = 1.0 / (std::f64::consts::TAU * cutoff);
    1.0 / (1.0 + tau / dt)
}

/// The One Euro filter for one coordinate.
#[derive(Debug, Clone, PartialEq)]
pub struct OneEuro {
    pub min_cutoff: f64,
    pub beta: f64,
    pub d_cutoff: f64,
    prev: Option<(f64, f64)>, // (t, x_hat)
    dx_hat: f64,
}

impl OneEuro {
    pub fn new(min_cutoff: f64, beta: f64, d_cutoff: f64) -> Self {
        OneEuro {
            min_cutoff,
            beta,
            d_cutoff,
            prev: None,
            dx_hat: 0.0,
        }
    }

    /// Filters `x` at time `t` seconds. A time that does not advance keeps the last dt's worth
    /// of smoothing rather than dividing by zero.
    pub fn filter(&mut self, t: f64, x: f64) -> f64 {
        let Some((tp, xp)) = self.prev else {
            self.prev = Some((t, x));
            self.dx_hat = 0.0;
            return x;
        };
        let dt = if t > tp { t - tp } else { 1e-3 };
        let dx = (x - xp) / dt;
        self.dx_hat += alpha(self.d_cutoff, dt) * (dx - self.dx_hat);
        let cutoff = self.min_cutoff + self.beta * self.dx_hat.abs();
        let x_hat = xp + alpha(cutoff, dt) * (x - xp);
        self.prev = Some((t.max(tp), x_hat));
        x_hat
    }

    /// Restarts the filter at `x` (time `t`), with zero speed.
    pub fn reset(&mut self, t: f64, x: f64) {
        self.prev = Some((t, x));
        self.dx_hat = 0.0;
    }

    pub fn clear(&mut self) {
        self.prev = None;
        self.dx_hat = 0.0;
    }
}

/// One filtered gaze sample, degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Filtered {
    pub x_deg: f64,
    pub y_deg: f64,
    /// Smoothed speed, deg/s.
    pub speed_deg_s: f64,
    pub saccade: bool,
    /// This sample starts a saccade.
    pub onset: bool,
}

/// One Euro on both axes plus the saccade detector, over valid samples only.
#[derive(Debug, Clone)]
pub struct GazeFilter {
    cfg: FilterConfig,
    x: OneEuro,
    y: OneEuro,
    last: Option<(u64, f64, f64)>,
    vel: (f64, f64),
    saccade: bool,
}

impl GazeFilter {
    pub fn new(cfg: FilterConfig) -> Self {
        let e = || OneEuro::new(cfg.min_cutoff, cfg.beta, cfg.d_cutoff);
        GazeFilter {
            x: e(),
            y: e(),
            cfg,
            last: None,
            vel: (0.0, 0.0),
            saccade: false,
        }
    }

    /// A valid sample at tracker time `t_us` (per-axis degrees).
    pub fn update(&mut self, t_us: u64, ax: f64, ay: f64) -> Filtered {
        let t = t_us as f64 * 1e-6;
        let gap = self
            .last
            .map(|(tl, _, _)| t_us.saturating_sub(tl) as f64 * 1e-3);
        if gap.is_none_or(|g| g > self.cfg.reset_gap_ms) {
            self.x.reset(t, ax);
            self.y.reset(t, ay);
            self.vel = (0.0, 0.0);
            self.saccade = false;
            self.last = Some((t_us, ax, ay));
            return Filtered {
                x_deg: ax,
                y_deg: ay,
                speed_deg_s: 0.0,
                saccade: false,
                onset: false,
            };
        }
        let (tl, lx, ly) = self.last.unwrap_or((t_us, ax, ay));
        if t_us > tl {
            let dt = (t_us - tl) as f64 * 1e-6;
            let a = alpha(self.cfg.velocity_cutoff_hz, dt);
            self.vel.0 += a * ((ax - lx) / dt - self.vel.0);
            self.vel.1 += a * ((ay - ly) / dt - self.vel.1);
        }
        self.last = Some((t_us, ax, ay));
        let speed = self.vel.0.hypot(self.vel.1);
        let was = self.saccade;
        // Hysteresis: a saccade ends when the speed falls below half the threshold.
        self.saccade = self.cfg.saccade_deg_s > 0.0
            && if was {
                speed > 0.5 * self.cfg.saccade_deg_s
            } else {
                speed > self.cfg.saccade_deg_s
            };
        let onset = self.saccade && !was;
        let (x, y) = if !self.cfg.enabled || (self.saccade && self.cfg.saccade_passthrough) {
            self.x.reset(t, ax);
            self.y.reset(t, ay);
            (ax, ay)
        } else {
            (self.x.filter(t, ax), self.y.filter(t, ay))
        };
        Filtered {
            x_deg: x,
            y_deg: y,
            speed_deg_s: speed,
            saccade: self.saccade,
            onset,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn sd(v: &[f64]) -> f64 {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
    }

    #[test]
    fn one_euro_removes_jitter_at_rest() {
        let mut rng = Rng::new(1);
        let mut f = OneEuro::new(1.0, 0.3, 1.0);
        let (mut raw, mut out) = (vec![], vec![]);
        for i in 0..5000 {
            let x = 0.05 * rng.normal();
            raw.push(x);
            out.push(f.filter(i as f64 * 1e-3, x));
        }
        let (a, b) = (sd(&raw[1000..]), sd(&out[1000..]));
        // A 1 Hz low-pass on white noise at 1 kHz keeps about sqrt(pi * 1 / 1000) of its sd.
        assert!(b < 0.15 * a, "sd {a} -> {b}");
    }

    #[test]
    fn one_euro_follows_fast_motion_with_little_lag() {
        // A 50 deg/s ramp: beta raises the cutoff so the lag stays small; without beta it is large.
        let run = |beta: f64| {
            let mut f = OneEuro::new(1.0, beta, 1.0);
            let mut lag = 0.0;
            for i in 0..1000 {
                let t = i as f64 * 1e-3;
                lag = 50.0 * t - f.filter(t, 50.0 * t);
            }
            lag
        };
        let (fast, slow) = (run(0.3), run(0.0));
        assert!(
            fast < 0.8 && slow > 5.0,
            "lag with beta {fast} deg, without {slow} deg"
        );
    }

    #[test]
    fn one_euro_survives_repeated_and_backward_time() {
        let mut f = OneEuro::new(1.0, 0.3, 1.0);
        f.filter(1.0, 1.0);
        for x in [
            f.filter(1.0, 2.0),
            f.filter(0.5, 3.0),
            f.filter(0.5, f64::MAX / 4.0),
        ] {
            assert!(x.is_finite());
        }
    }

    #[test]
    fn saccades_are_detected_and_pass_through() {
        let mut g = GazeFilter::new(FilterConfig::default());
        let mut onset = None;
        // Fixate at 0, then a 10 degree saccade over 43 ms starting at t = 200 ms.
        for i in 0..400u64 {
            let t = i as f64;
            let s = ((t - 200.0) / 43.0).clamp(0.0, 1.0);
            let p = 10.0 * (s - (std::f64::consts::TAU * s).sin() / std::f64::consts::TAU);
            let f = g.update(i * 1000, p, 0.0);
            if f.onset {
                onset = Some(i);
            }
            if i < 200 {
                assert!(!f.saccade);
            }
            if f.saccade {
                assert_eq!(f.x_deg, p, "passes through during the saccade");
            }
            if i == 399 {
                assert!(!f.saccade && (f.x_deg - 10.0).abs() < 0.05, "{f:?}");
            }
        }
        let o = onset.expect("no saccade detected");
        assert!((203..=215).contains(&o), "onset at {o} ms");
    }

    #[test]
    fn config_validation() {
        assert!(FilterConfig::default().validate().is_ok());
        for c in [
            FilterConfig {
                min_cutoff: 0.0,
                ..Default::default()
            },
            FilterConfig {
                beta: f64::NAN,
                ..Default::default()
            },
            FilterConfig {
                d_cutoff: -1.0,
                ..Default::default()
            },
            FilterConfig {
                saccade_deg_s: f64::INFINITY,
                ..Default::default()
            },
        ] {
            assert!(c.validate().is_err(), "{c:?}");
        }
    }
}
