//! A seeded generator of fixations and saccades with realistic statistics, for demos,
//! evaluation and tests.
//!
//! - Fixation durations are log-normal (median 250 ms, log-sd 0.3, clamped to 100-800 ms), so
//!   most fall between 200 and 400 ms.
//! - Saccade amplitudes are log-normal (median 5 degrees, log-sd 0.5, clamped to 1.5-15 degrees)
//!   in a uniformly random direction that keeps the target on screen.
//! - Saccades follow the main sequence: duration 2.2 ms/deg x A + 21 ms (Carpenter 1988) with a
//!   raised-cosine velocity profile, so the peak velocity is 2 A / D: about 300 deg/s at 5 deg
//!   and 470 deg/s at 10 deg, as measured for human saccades.
//! - During a fixation the eye drifts (an Ornstein-Uhlenbeck process, sd 0.1 degrees, time
//!   constant 0.4 s) and the tracker adds white noise (sd 0.02 degrees).

use super::map::Screen;
use super::replay::Trace;
use crate::error::{invalid, Result};

pub use crate::rng::Rng;

/// The generator's statistics; `Default` gives the values in the module comment.
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    pub fixation_median_ms: f64,
    pub fixation_log_sd: f64,
    pub fixation_range_ms: (f64, f64),
    pub amplitude_median_deg: f64,
    pub amplitude_log_sd: f64,
    pub amplitude_range_deg: (f64, f64),
    pub drift_sd_deg: f64,
    pub drift_tau_s: f64,
    pub noise_sd_deg: f64,
    /// Blinks per minute (0: none). A blink marks 100-250 ms of samples invalid.
    pub blinks_per_min: f64,
    /// Targets stay within this fraction of the screen's half-extent.
    pub margin: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            fixation_median_ms: 250.0,
            fixation_log_sd: 0.3,
            fixation_range_ms: (100.0, 800.0),
            amplitude_median_deg: 5.0,
            amplitude_log_sd: 0.5,
            amplitude_range_deg: (1.5, 15.0),
            drift_sd_deg: 0.1,
            drift_tau_s: 0.4,
            noise_sd_deg: 0.02,
            blinks_per_min: 0.0,
            margin: 0.85,
        }
    }
}

/// Main-sequence saccade duration in seconds for an amplitude in degrees (Carpenter 1988).
pub fn saccade_duration_s(amplitude_deg: f64) -> f64 {
    (2.2 * amplitude_deg + 21.0) * 1e-3
}

/// Fraction of the amplitude covered at fraction `s` of the duration: a raised-cosine velocity
/// profile, whose peak velocity is twice the mean.
fn profile(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s - (std::f64::consts::TAU * s).sin() / std::f64::consts::TAU
}

enum Phase {
    Fixation {
        until: f64,
    },
    Saccade {
        start: f64,
        dur: f64,
        from: (f64, f64),
        to: (f64, f64),
    },
}

/// A trace of `duration_s` seconds at `rate_hz` on `screen`, in its pixels, starting at the
/// centre. Also returns, per sample, whether the eye was in a saccade.
pub fn generate(
    screen: &Screen,
    duration_s: f64,
    rate_hz: f64,
    params: &Params,
    seed: u64,
) -> Result<(Trace, Vec<bool>)> {
    if !(duration_s.is_finite() && (0.0..=86_400.0).contains(&duration_s)) {
        return Err(invalid(format!(
            "duration_s must be in [0, 86400], got {duration_s}"
        )));
    }
    if !(params.blinks_per_min.is_finite() && (0.0..=120.0).contains(&params.blinks_per_min)) {
        return Err(invalid(format!(
            "blinks_per_min must be in [0, 120], got {}",
            params.blinks_per_min
        )));
    }
    if !(rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 100_000.0) {
        return Err(invalid(format!(
            "rate_hz must be in (0, 100000], got {rate_hz}"
        )));
    }
    let n = (duration_s * rate_hz).floor() as usize;
    if n > 100_000_000 {
        return Err(invalid(format!(
            "{n} samples is too many (at most 1e8: shorten duration_s or lower rate_hz)"
        )));
    }
    let p = params;
    let mut rng = Rng::new(seed);
    let (hx, hy) = screen.half_extent_deg();
    let (lim_x, lim_y) = (hx * p.margin, hy * p.margin);
    let fixation = |rng: &mut Rng| {
        let ms = rng
            .lognormal(p.fixation_median_ms, p.fixation_log_sd)
            .clamp(p.fixation_range_ms.0, p.fixation_range_ms.1);
        ms * 1e-3
    };
    let mut trace = Trace::with_capacity(n);
    let mut saccade = Vec::with_capacity(n);
    let mut centre = (0.0, 0.0);
    let mut drift = (0.0f64, 0.0f64);
    let mut phase = Phase::Fixation {
        until: fixation(&mut rng),
    };
    let mut blink_until = -1.0;
    let dt = 1.0 / rate_hz;
    // OU update: x += -x dt/tau + sd sqrt(2 dt/tau) N, stationary sd = drift_sd_deg.
    let ou_a = (-dt / p.drift_tau_s).exp();
    let ou_b = p.drift_sd_deg * (1.0 - ou_a * ou_a).sqrt();
    for i in 0..n {
        let t = i as f64 / rate_hz;
        // Advance the phase machine to time t.
        loop {
            match phase {
                Phase::Fixation { until } if t >= until => {
                    let amp = rng
                        .lognormal(p.amplitude_median_deg, p.amplitude_log_sd)
                        .clamp(p.amplitude_range_deg.0, p.amplitude_range_deg.1);
                    let from = (centre.0 + drift.0, centre.1 + drift.1);
                    let mut to = None;
                    for _ in 0..32 {
                        let a = rng.uniform() * std::f64::consts::TAU;
                        let c = (from.0 + amp * a.cos(), from.1 + amp * a.sin());
                        if c.0.abs() <= lim_x && c.1.abs() <= lim_y {
                            to = Some(c);
                            break;
                        }
                    }
                    // No direction fits (near a corner): go towards the centre instead.
                    let to = to.unwrap_or_else(|| {
                        let r = from.0.hypot(from.1).max(1e-9);
                        let k = (amp / r).min(1.0);
                        (from.0 * (1.0 - k), from.1 * (1.0 - k))
                    });
                    let dur = saccade_duration_s(amp);
                    phase = Phase::Saccade {
                        start: until,
                        dur,
                        from,
                        to,
                    };
                }
                Phase::Saccade { start, dur, to, .. } if t >= start + dur => {
                    centre = to;
                    drift = (0.0, 0.0);
                    let until = start + dur + fixation(&mut rng);
                    if p.blinks_per_min > 0.0
                        && rng.uniform() < p.blinks_per_min / 60.0 * (until - start - dur)
                    {
                        // Within the fixation, so two blinks never merge.
                        blink_until = (start + dur + 0.1 + 0.15 * rng.uniform()).min(until);
                    }
                    phase = Phase::Fixation { until };
                }
                _ => break,
            }
        }
        let (gx, gy, in_saccade) = match phase {
            Phase::Fixation { .. } => {
                drift.0 = ou_a * drift.0 + ou_b * rng.normal();
                drift.1 = ou_a * drift.1 + ou_b * rng.normal();
                (centre.0 + drift.0, centre.1 + drift.1, false)
            }
            Phase::Saccade {
                start,
                dur,
                from,
                to,
            } => {
                let f = profile((t - start) / dur);
                (
                    from.0 + (to.0 - from.0) * f,
                    from.1 + (to.1 - from.1) * f,
                    true,
                )
            }
        };
        let ax = gx + p.noise_sd_deg * rng.normal();
        let ay = gy + p.noise_sd_deg * rng.normal();
        let (x, y) = screen.from_deg(ax, ay);
        trace.push((t * 1e6).round() as i64, x, y, t >= blink_until);
        saccade.push(in_saccade);
    }
    Ok((trace, saccade))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schedule::Display;

    fn screen() -> Screen {
        Screen::new((1920.0, 1080.0), Display::default()).unwrap()
    }

    /// (start, end) sample indices of runs where `flag` is true.
    fn runs(flag: &[bool], want: bool) -> Vec<(usize, usize)> {
        let mut out = vec![];
        let mut start = None;
        for (i, &f) in flag.iter().chain(std::iter::once(&!want)).enumerate() {
            match (f == want, start) {
                (true, None) => start = Some(i),
                (false, Some(s)) => {
                    out.push((s, i));
                    start = None;
                }
                _ => {}
            }
        }
        out
    }

    #[test]
    fn statistics_are_realistic() {
        let s = screen();
        let (tr, sac) = generate(&s, 120.0, 1000.0, &Params::default(), 7).unwrap();
        assert_eq!(tr.len(), 120_000);
        assert!(tr.valid.iter().all(|&v| v));
        // Fixation durations: median within 200-320 ms (interior runs only).
        let fix = runs(&sac, false);
        let mut d: Vec<usize> = fix[1..fix.len() - 1].iter().map(|(a, b)| b - a).collect();
        d.sort();
        let med = d[d.len() / 2];
        assert!((200..=320).contains(&med), "fixation median {med} ms");
        assert!(d.len() > 300, "{} fixations in 120 s", d.len());
        // Saccades: amplitude from the samples either side, peak speed on the main sequence.
        let mut amps = vec![];
        for &(a, b) in &runs(&sac, true)[..] {
            if a == 0 || b >= tr.len() {
                continue;
            }
            let amp = s.separation_deg((tr.x[a - 1], tr.y[a - 1]), (tr.x[b], tr.y[b]));
            let mut peak: f64 = 0.0;
            // Velocity over 4 ms, which averages out most of the white noise.
            for i in a.max(2)..b.min(tr.len() - 2) {
                let v = s.separation_deg((tr.x[i - 2], tr.y[i - 2]), (tr.x[i + 2], tr.y[i + 2]));
                peak = peak.max(v * 250.0);
            }
            let dur = (b - a) as f64;
            let expect_dur = 2.2 * amp + 21.0;
            assert!(
                (dur - expect_dur).abs() < 4.0,
                "A {amp} D {dur} expected {expect_dur}"
            );
            // 2A/D; the noise left over 4 ms is ~7 deg/s per axis, and drift adds a little.
            let expect_peak = 2.0 * amp / (expect_dur * 1e-3);
            assert!(
                (peak - expect_peak).abs() < 0.1 * expect_peak + 30.0,
                "A {amp} peak {peak}"
            );
            amps.push(amp);
        }
        amps.sort_by(f64::total_cmp);
        let med = amps[amps.len() / 2];
        assert!((3.5..7.0).contains(&med), "amplitude median {med}");
        assert!(amps[amps.len() - 1] < 16.0 && amps[0] > 1.0);
        // Everything stays on screen.
        assert!(tr.x.iter().all(|&x| (0.0..1920.0).contains(&x)));
        assert!(tr.y.iter().all(|&y| (0.0..1080.0).contains(&y)));
    }

    #[test]
    fn seeded_and_reproducible() {
        let s = screen();
        let a = generate(&s, 2.0, 500.0, &Params::default(), 1).unwrap().0;
        let b = generate(&s, 2.0, 500.0, &Params::default(), 1).unwrap().0;
        let c = generate(&s, 2.0, 500.0, &Params::default(), 2).unwrap().0;
        assert_eq!(a, b);
        assert_ne!(a.x, c.x);
        assert_eq!(a.t_us[1], 2000);
    }

    #[test]
    fn blinks_mark_samples_invalid() {
        let p = Params {
            blinks_per_min: 30.0,
            ..Params::default()
        };
        let (tr, _) = generate(&screen(), 60.0, 250.0, &p, 3).unwrap();
        let bl: Vec<_> = runs(&tr.valid, false)
            .into_iter()
            .filter(|r| r.1 < tr.len())
            .collect();
        assert!(bl.len() > 5, "{} blinks", bl.len());
        assert!(
            bl.iter().all(|(a, b)| (25..=63).contains(&(b - a))),
            "{bl:?}"
        );
    }

    #[test]
    fn bad_arguments() {
        let s = screen();
        let p = Params::default();
        assert!(generate(&s, -1.0, 1000.0, &p, 0).is_err());
        assert!(generate(&s, 1.0, 0.0, &p, 0).is_err());
        assert!(generate(&s, f64::NAN, 1000.0, &p, 0).is_err());
        assert_eq!(generate(&s, 0.0, 1000.0, &p, 0).unwrap().0.len(), 0);
    }
}
