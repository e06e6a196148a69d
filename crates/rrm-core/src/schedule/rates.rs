//! Per-group refresh rates, the paper's single period N made a rate per cycle group: blocks per
//! frame, 1 for plain RRM. Three things set them, each optional and all at RRM's ray budget:
//! - **eccentricity** (`Rates::Eccentricity`): a stale pixel shows as a displacement (its
//!   surface moved since it was traced), and a displacement is seen once it exceeds the acuity
//!   limit where it lies: MAR(e) = 1/48 deg + 0.022 e (crate::acuity, Guenter et al. 2012). Equal
//!   visibility everywhere asks for a period proportional to MAR, so each group's rate is
//!   c / MAR(e) at the eccentricity of its centre (at least the fovea's radius), c chosen so the
//!   frame traces as many peripheral blocks as plain RRM would, and the rate kept within
//!   [ECCENTRIC_MIN_RATE, N];
//! - **motion** (adaptive refresh, adaptive.rs): the group's share follows its motion score;
//! - **a saccade** (`saccade_refresh`): vision is suppressed while the eye moves, so the frames
//!   encoded then trace up to `saccade_cap` of a whole cycle of every group more, the oldest
//!   blocks first, spread over SACCADE_SPREAD_FRAMES frames, and the eye lands on a fresh
//!   periphery.
//!
//! `Credits` turns rates into blocks: each group keeps a credit and walks its own cycle order,
//! and the frame traces floor(credit) blocks of it, the oldest first.

use super::{FramePlan, Schedule};
use crate::acuity::mar_deg;
use crate::error::{invalid, Result};

/// How the periphery's cycle groups share the frame's blocks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Rates {
    /// Every group one block per frame: the paper's period N everywhere.
    #[default]
    Uniform,
    /// Each group's rate from the acuity limit at its eccentricity (the module's model).
    Eccentricity,
}

impl Rates {
    pub const NAMES: [&'static str; 2] = ["uniform", "eccentricity"];

    pub fn parse(s: &str) -> Result<Rates> {
        match s {
            "uniform" => Ok(Rates::Uniform),
            "eccentricity" => Ok(Rates::Eccentricity),
            _ => Err(invalid(format!(
                "unknown rates '{s}'; use 'uniform' or 'eccentricity'"
            ))),
        }
    }

    pub fn name(self) -> &'static str {
        Rates::NAMES[self as usize]
    }
}

/// The lowest rate the eccentricity model gives a group, in blocks per frame: its period is at
/// most N / ECCENTRIC_MIN_RATE frames (the screen's corners with the gaze in the opposite one).
pub const ECCENTRIC_MIN_RATE: f32 = 0.25;

/// Frames a saccade's extra refresh is spread over: a saccade lasts 20 to 80 ms, 2 to 5 frames
/// at 60 Hz, so the refresh is done inside it, as late as that allows.
pub const SACCADE_SPREAD_FRAMES: u32 = 2;

/// The default share of a whole cycle a saccade may refresh (`saccade_cap`): all of it.
pub const DEFAULT_SACCADE_CAP: f32 = 1.0;

/// The longest a block waits between two refreshes, in frames, for a cycle of `n` blocks whose
/// groups' rates never fall below `min_rate` (one frame of slack for the budget's tie-break).
pub fn max_period(n: u32, min_rate: f32) -> u32 {
    (n as f32 / min_rate).ceil() as u32 + 1
}

/// Each group's eccentricity rate for the frame's gaze and fovea (row-major groups). They
/// average to one block per frame over the blocks outside the fovea, as plain RRM traces.
pub fn eccentric(s: &Schedule, plan: &FramePlan, gaze: (f32, f32)) -> Vec<f32> {
    let (gw, gh) = s.config.group;
    let (bw, bh) = s.config.block;
    let n = s.n() as f32;
    let (cols, rows) = s.groups;
    let (mut weights, mut outside) = (Vec::new(), Vec::new());
    weights.reserve((cols * rows) as usize);
    outside.reserve((cols * rows) as usize);
    // The length of [a0, a1) inside [b0, b1).
    let overlap = |a0: i64, a1: i64, b0: i64, b1: i64| (a1.min(b1) - a0.max(b0)).max(0);
    let (fx, fy) = (
        i64::from(plan.fovea_origin.0),
        i64::from(plan.fovea_origin.1),
    );
    let (fw, fh) = (i64::from(s.fovea_blocks.0), i64::from(s.fovea_blocks.1));
    let (bx, by) = (i64::from(s.blocks.0), i64::from(s.blocks.1));
    for gy in 0..rows {
        for gx in 0..cols {
            let (x0, y0) = (i64::from(gx * gw), i64::from(gy * gh));
            // The group's blocks on screen, less those inside the foveal rectangle.
            let on_x = overlap(x0, x0 + i64::from(gw), 0, bx);
            let on_y = overlap(y0, y0 + i64::from(gh), 0, by);
            let in_x = overlap(x0, x0 + on_x, fx, fx + fw);
            let in_y = overlap(y0, y0 + on_y, fy, fy + fh);
            outside.push((on_x * on_y - in_x * in_y) as f32 / n);
            let centre = (
                ((x0 as f32 + on_x as f32 * 0.5) * bw as f32).min(s.width as f32),
                ((y0 as f32 + on_y as f32 * 0.5) * bh as f32).min(s.height as f32),
            );
            let e = s.config.display.angle_deg(s.width, s.height, centre, gaze);
            weights.push(1.0 / mar_deg(e.max(s.config.fovea_deg)));
        }
    }
    scale_to_budget(&weights, &outside, ECCENTRIC_MIN_RATE, n)
}

/// c * w clamped to [lo, hi], with c such that the rates weighted by `a` (each group's share of
/// blocks outside the fovea) sum to the sum of `a`: the blocks plain RRM traces.
fn scale_to_budget(w: &[f32], a: &[f32], lo: f32, hi: f32) -> Vec<f32> {
    let budget: f64 = a.iter().map(|&x| f64::from(x)).sum();
    let free: f64 = w.iter().zip(a).map(|(&w, &a)| f64::from(w * a)).sum();
    if budget <= 0.0 || free <= 0.0 {
        return vec![1.0; w.len()];
    }
    let mut c = budget / free;
    // The clamped groups are fixed at lo or hi; c is solved again over the others. The set
    // changes monotonically, so a few rounds settle it.
    for _ in 0..8 {
        let (mut fixed, mut free) = (0.0f64, 0.0f64);
        for (&w, &a) in w.iter().zip(a) {
            let r = c * f64::from(w);
            if r <= f64::from(lo) {
                fixed += f64::from(a * lo);
            } else if r >= f64::from(hi) {
                fixed += f64::from(a * hi);
            } else {
                free += f64::from(w * a);
            }
        }
        if free <= 0.0 {
            break;
        }
        let next = ((budget - fixed) / free).max(0.0);
        let settled = (next - c).abs() <= 1e-6 * c;
        c = next;
        if settled {
            break;
        }
    }
    w.iter().map(|&w| (c as f32 * w).clamp(lo, hi)).collect()
}

/// The blocks one frame traces outside the fovea.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BlockPlan {
    /// One bit per block, row-major, set for the blocks listed in `units`.
    pub bits: Vec<u32>,
    /// The blocks, bx | by << 16.
    pub units: Vec<u32>,
    /// Pixels of the listed blocks outside the fovea and on screen: the rays they trace.
    pub pixels: u64,
    /// Of those, the pixels of the blocks the saccade refresh added.
    pub extra_pixels: u64,
}

#[derive(Debug, Clone)]
pub struct Credits {
    credit: Vec<f32>,
    /// Each group's next phase in its cycle order.
    next: Vec<u32>,
}

impl Credits {
    pub fn new(s: &Schedule) -> Credits {
        let g = (s.groups.0 * s.groups.1) as usize;
        Credits {
            // Staggered (the golden ratio's fractions), so groups at the same rate do not all
            // ask for a block in the same frame.
            credit: (0..g).map(|i| (i as f32 * 0.618_034).fract()).collect(),
            next: vec![0; g],
        }
    }

    /// Whether this state fits `s` (the same groups).
    pub fn fits(&self, s: &Schedule) -> bool {
        self.credit.len() == (s.groups.0 * s.groups.1) as usize
    }

    /// The frame's blocks from each group's rate, plus `extra` blocks of every group (a
    /// saccade's refresh). The rates' blocks are capped at the larger of one per group and
    /// their sum (rounded): where the credits ask for more, the groups with the most credit
    /// go first and the others keep theirs. No group traces more than its cycle in a frame.
    pub fn plan(&mut self, s: &Schedule, fp: &FramePlan, rates: &[f32], extra: u32) -> BlockPlan {
        let groups = self.credit.len();
        let n = s.n();
        let sum: f64 = rates.iter().map(|&r| f64::from(r)).sum();
        for (c, &r) in self.credit.iter_mut().zip(rates) {
            *c = (*c + r).min(n as f32);
        }
        let mut take: Vec<u32> = self.credit.iter().map(|&c| c.floor() as u32).collect();
        let cap = (sum.round() as usize).max(groups);
        if take.iter().map(|&k| k as usize).sum::<usize>() > cap {
            let mut order: Vec<usize> = (0..groups).collect();
            order.sort_by(|&a, &b| self.credit[b].total_cmp(&self.credit[a]).then(a.cmp(&b)));
            let mut left = cap as u32;
            for g in order {
                take[g] = take[g].min(left);
                left -= take[g];
            }
        }
        let (gw, gh) = s.config.group;
        let words = (s.blocks.0 as usize * s.blocks.1 as usize).div_ceil(32);
        let mut plan = BlockPlan {
            bits: vec![0; words],
            units: Vec::with_capacity(groups),
            ..BlockPlan::default()
        };
        for (g, &k) in take.iter().enumerate() {
            self.credit[g] -= k as f32;
            let more = extra.min(n - k);
            let (gx, gy) = (g as u32 % s.groups.0, g as u32 / s.groups.0);
            for j in 0..k + more {
                let (cx, cy) = s.cell_at((self.next[g] + j) % n);
                let (bx, by) = (gx * gw + cx, gy * gh + cy);
                let (x, y) = (i64::from(bx), i64::from(by));
                if s.on_screen(x, y) {
                    let b = by as usize * s.blocks.0 as usize + bx as usize;
                    plan.bits[b / 32] |= 1 << (b % 32);
                    plan.units.push(bx | by << 16);
                    if !s.in_fovea(fp, x, y) {
                        let px = s.block_pixels(x, y);
                        plan.pixels += px;
                        if j >= k {
                            plan.extra_pixels += px;
                        }
                    }
                }
            }
            self.next[g] = (self.next[g] + k + more) % n;
        }
        plan
    }
}

/// A saccade's extra refresh, frame by frame: `cap` of a cycle of every group, spread over
/// SACCADE_SPREAD_FRAMES frames from the first one the renderer learns of.
#[derive(Debug, Clone, Default)]
pub struct SaccadeRefresh {
    /// Blocks per group the current saccade may still add.
    left: f32,
    /// Fractional blocks carried to the next frame.
    carry: f32,
    during: bool,
}

impl SaccadeRefresh {
    /// Blocks of every group this frame adds (0 outside a saccade).
    pub fn extra(&mut self, s: &Schedule, saccade: bool) -> u32 {
        if !saccade {
            *self = SaccadeRefresh::default();
            return 0;
        }
        let whole = s.config.saccade_cap * s.n() as f32;
        if !self.during {
            (self.during, self.left) = (true, whole);
        }
        let want = (whole / SACCADE_SPREAD_FRAMES as f32).min(self.left);
        self.left -= want;
        let step = want + self.carry;
        let k = step.floor();
        self.carry = step - k;
        k as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schedule::ScheduleConfig;

    fn schedule(rates: Rates) -> Schedule {
        let c = ScheduleConfig {
            rates,
            ..ScheduleConfig::default()
        };
        Schedule::new(640, 360, c).unwrap()
    }

    #[test]
    fn eccentric_rates_fall_with_eccentricity_at_plain_rrms_budget() {
        let s = schedule(Rates::Eccentricity);
        for gaze in [
            (320.0, 180.0),
            (20.0, 20.0),
            (600.0, 300.0),
            (-400.0, 900.0),
        ] {
            let fp = s.plan(gaze, 0);
            let r = eccentric(&s, &fp, gaze);
            assert_eq!(r.len(), (s.groups.0 * s.groups.1) as usize);
            assert!(r
                .iter()
                .all(|&x| (ECCENTRIC_MIN_RATE..=s.n() as f32).contains(&x)));
            // The expected peripheral blocks per frame equal plain RRM's (one per group,
            // less the fovea's), within f32 rounding.
            let mut credits = Credits::new(&s);
            let frames = 4 * max_period(s.n(), ECCENTRIC_MIN_RATE);
            let (mut graded, mut plain) = (0u64, 0u64);
            let ones = vec![1.0; r.len()];
            let mut uniform = Credits::new(&s);
            for _ in 0..frames {
                graded += credits.plan(&s, &fp, &r, 0).pixels;
                plain += uniform.plan(&s, &fp, &ones, 0).pixels;
            }
            let ratio = graded as f64 / plain as f64;
            assert!((ratio - 1.0).abs() < 0.02, "gaze {gaze:?}: {ratio}");
        }
        // Nearer the gaze, faster.
        let gaze = (320.0, 180.0);
        let r = eccentric(&s, &s.plan(gaze, 0), gaze);
        let at = |x: u32, y: u32| r[(y * s.groups.0 + x) as usize];
        let (cx, cy) = (s.groups.0 / 2, s.groups.1 / 2);
        let (near, far) = (cx + s.groups.0 / 6, cx + s.groups.0 / 3);
        assert!(
            at(near, cy) > at(far, cy),
            "{} {}",
            at(near, cy),
            at(far, cy)
        );
        assert!(at(far, cy) > at(s.groups.0 - 1, 0));
    }

    #[test]
    fn every_block_within_the_max_period() {
        let s = schedule(Rates::Eccentricity);
        let blocks = (s.blocks.0 * s.blocks.1) as usize;
        let mut last = vec![0u32; blocks];
        let mut credits = Credits::new(&s);
        let bound = s.config.max_period();
        for f in 1..=6 * bound {
            // The gaze sweeps the screen and beyond.
            let gaze = (
                (f as f32 * 37.0) % 900.0 - 130.0,
                (f as f32 * 13.0) % 500.0 - 70.0,
            );
            let fp = s.plan(gaze, u64::from(f));
            let r = eccentric(&s, &fp, gaze);
            for u in credits.plan(&s, &fp, &r, 0).units {
                last[((u >> 16) * s.blocks.0 + (u & 0xFFFF)) as usize] = f;
            }
            if f > bound {
                let oldest = last.iter().map(|&l| f - l).max().unwrap();
                assert!(oldest < bound, "frame {f}: a block waited {oldest}");
            }
        }
    }

    #[test]
    fn a_saccade_refreshes_a_whole_cycle_over_its_first_frames() {
        let s = schedule(Rates::Uniform);
        let mut sr = SaccadeRefresh::default();
        let n = s.n();
        let k: Vec<u32> = (0..5).map(|_| sr.extra(&s, true)).collect();
        assert_eq!(k.iter().sum::<u32>(), n, "{k:?}");
        assert_eq!(&k[SACCADE_SPREAD_FRAMES as usize..], &[0; 3]);
        assert_eq!(sr.extra(&s, false), 0);
        // A new saccade starts afresh; a cap of a quarter adds a quarter of the cycle.
        let mut c = s.config.clone();
        c.saccade_cap = 0.25;
        let q = Schedule::new(s.width, s.height, c).unwrap();
        let k: u32 = (0..5).map(|_| sr.extra(&q, true)).sum();
        assert_eq!(k, n / 4);
        // The extra blocks are every group's oldest: with a whole cycle added, every block on
        // screen is traced.
        let fp = s.plan((-1e4, -1e4), 0);
        let ones = vec![1.0; (s.groups.0 * s.groups.1) as usize];
        let p = Credits::new(&s).plan(&s, &fp, &ones, n);
        assert_eq!(p.units.len(), (s.blocks.0 * s.blocks.1) as usize);
        assert_eq!(p.pixels, u64::from(s.width * s.height));
        assert!(p.extra_pixels > 0 && p.extra_pixels < p.pixels);
    }

    #[test]
    fn names_round_trip_and_unknown_ones_are_refused() {
        for n in Rates::NAMES {
            assert_eq!(Rates::parse(n).unwrap().name(), n);
        }
        assert!(Rates::parse("fast").is_err());
    }
}
