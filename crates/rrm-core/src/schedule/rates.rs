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
//! - **a saccade** (`saccade_refresh`): vision is suppressed from shortly before a saccade to
//!   about 50 ms after it ends (post-saccadic suppression: Diamond, Ross and Morrone 2000), so
//!   the frame encoded as the eye lands, the first one the gaze source no longer reports in the
//!   saccade, traces up to `saccade_cap` of a whole cycle of every group more, the oldest blocks
//!   first: the eye lands on a fresh periphery. Spent as late as that, the refresh is as fresh
//!   as it can be in the frames after the landing, where RRM's stale periphery is seen. With
//!   `saccade_repay`, the regular refresh then pauses for that share of the frames whose
//!   blocks the landing brought forward (1: no more rays than plain RRM over a run).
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

/// The default share of a whole cycle a saccade may refresh (`saccade_cap`): all of it.
pub const DEFAULT_SACCADE_CAP: f32 = 1.0;

/// The longest a block waits between two refreshes, in frames, for a cycle of `n` blocks whose
/// groups' rates never fall below `min_rate` (one frame of slack for the budget's tie-break).
pub fn max_period(n: u32, min_rate: f32) -> u32 {
    (n as f32 / min_rate).ceil() as u32 + 1
}

/// The eccentricity model's geometry for one schedule, computed once: each group's centre as a
/// unit ray from the eye, and its blocks on screen. A frame's rates then cost a chord and an
/// arcsine per group (1080p has 43,200 groups, and the gaze moves every frame).
#[derive(Debug, Clone)]
pub struct Eccentric {
    dirs: Vec<glam::Vec3>,
    /// Each group's blocks on screen.
    on: Vec<u32>,
}

impl Eccentric {
    pub fn new(s: &Schedule) -> Eccentric {
        let (gw, gh) = s.config.group;
        let (bw, bh) = s.config.block;
        let (cols, rows) = s.groups;
        let (mut dirs, mut on) = (Vec::new(), Vec::new());
        for gy in 0..rows {
            for gx in 0..cols {
                let (x0, y0) = (gx * gw, gy * gh);
                let on_x = (x0 + gw).min(s.blocks.0) - x0;
                let on_y = (y0 + gh).min(s.blocks.1) - y0;
                on.push(on_x * on_y);
                let centre = (
                    ((x0 as f32 + on_x as f32 * 0.5) * bw as f32).min(s.width as f32),
                    ((y0 as f32 + on_y as f32 * 0.5) * bh as f32).min(s.height as f32),
                );
                let ray = s.config.display.eye_ray(s.width, s.height, centre);
                dirs.push(ray.normalize());
            }
        }
        Eccentric { dirs, on }
    }

    /// Each group's rate for the frame's gaze and fovea (row-major groups). They average to
    /// one block per frame over the blocks outside the fovea, as plain RRM traces.
    pub fn rates(&self, s: &Schedule, plan: &FramePlan, gaze: (f32, f32)) -> Vec<f32> {
        let g = s
            .config
            .display
            .eye_ray(s.width, s.height, gaze)
            .normalize();
        let fovea = s.config.fovea_deg;
        let weights: Vec<f32> = self
            .dirs
            .iter()
            // The angle from the chord between unit rays: exact near zero, unlike an arccosine.
            .map(|d| {
                let e = (2.0 * asin((0.5 * (*d - g).length()).min(1.0))).to_degrees();
                1.0 / mar_deg(e.max(fovea))
            })
            .collect();
        let mut outside = self.on.clone();
        // Less the blocks inside the foveal rectangle, in the few groups it overlaps.
        let (gw, gh) = (i64::from(s.config.group.0), i64::from(s.config.group.1));
        let (fx, fy) = (
            i64::from(plan.fovea_origin.0).max(0),
            i64::from(plan.fovea_origin.1).max(0),
        );
        let fx1 = (i64::from(plan.fovea_origin.0) + i64::from(s.fovea_blocks.0))
            .min(i64::from(s.blocks.0));
        let fy1 = (i64::from(plan.fovea_origin.1) + i64::from(s.fovea_blocks.1))
            .min(i64::from(s.blocks.1));
        let n = s.n() as f32;
        if fx < fx1 && fy < fy1 {
            for gy in fy / gh..=(fy1 - 1) / gh {
                for gx in fx / gw..=(fx1 - 1) / gw {
                    let ix = (fx1.min((gx + 1) * gw) - fx.max(gx * gw)).max(0);
                    let iy = (fy1.min((gy + 1) * gh) - fy.max(gy * gh)).max(0);
                    outside[(gy * i64::from(s.groups.0) + gx) as usize] -= (ix * iy) as u32;
                }
            }
        }
        let outside: Vec<f32> = outside.iter().map(|&b| b as f32 / n).collect();
        scale_to_budget(&weights, &outside, ECCENTRIC_MIN_RATE, n)
    }
}

/// The arcsine of x in [0, 1] within 2e-8 radians (Abramowitz and Stegun 4.4.46), inlined and
/// vectorised where libm's asinf is a call per group.
fn asin(x: f32) -> f32 {
    // a0 = 1.5707963050 is pi / 2 in f32.
    const A: [f32; 8] = [
        std::f32::consts::FRAC_PI_2,
        -0.214_598_8,
        0.088_978_99,
        -0.050_174_303,
        0.030_891_88,
        -0.017_088_126,
        0.006_670_09,
        -0.001_262_491_1,
    ];
    let p = A.iter().rev().fold(0.0, |p, &a| p * x + a);
    std::f32::consts::FRAC_PI_2 - (1.0 - x).sqrt() * p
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
    /// The cycle order's cells, (column, row) in the group, by phase.
    cells: Vec<(u32, u32)>,
    /// Each group's blocks in the frame being planned (kept to spare an allocation a frame).
    take: Vec<u32>,
}

/// Credit buckets of the cap's ranking (`Credits::cap`): only the groups of the bucket the cap
/// falls in are sorted.
const CAP_BUCKETS: usize = 1024;

impl Credits {
    pub fn new(s: &Schedule) -> Credits {
        let g = (s.groups.0 * s.groups.1) as usize;
        Credits {
            // Staggered (the golden ratio's fractions), so groups at the same rate do not all
            // ask for a block in the same frame.
            credit: (0..g).map(|i| (i as f32 * 0.618_034).fract()).collect(),
            next: vec![0; g],
            cells: (0..s.n()).map(|k| s.cell_at(k)).collect(),
            take: Vec::with_capacity(g),
        }
    }

    /// The frame's blocks from each group's rate, plus `extra` blocks of every group (a
    /// saccade's refresh). The rates' blocks are capped at the larger of one per group and
    /// their sum (rounded): where the credits ask for more, the groups with the most credit
    /// go first and the others keep theirs. No group traces more than its cycle in a frame.
    pub fn plan(&mut self, s: &Schedule, fp: &FramePlan, rates: &[f32], extra: u32) -> BlockPlan {
        let groups = self.credit.len();
        let n = s.n();
        let sum: f64 = rates.iter().map(|&r| f64::from(r)).sum();
        self.take.clear();
        let mut asked = 0usize;
        for (c, &r) in self.credit.iter_mut().zip(rates) {
            *c = (*c + r).min(n as f32);
            // Credits are never negative, so the cast is the floor (and no call to libm's floorf).
            let k = *c as u32;
            asked += k as usize;
            self.take.push(k);
        }
        let cap = (sum.round() as usize).max(groups);
        if asked > cap {
            self.cap(n, cap);
        }
        let (gw, gh) = s.config.group;
        let (bw, bh) = s.config.block;
        let words = (s.blocks.0 as usize * s.blocks.1 as usize).div_ceil(32);
        let mut plan = BlockPlan {
            bits: vec![0; words],
            units: Vec::with_capacity(groups),
            ..BlockPlan::default()
        };
        // Blocks left of and above these are whole (no pixel off the image's edge).
        let whole = (s.width / bw, s.height / bh);
        let block_px = u64::from(bw * bh);
        let (fx, fy) = fp.fovea_origin;
        let (fx1, fy1) = (fx + s.fovea_blocks.0 as i32, fy + s.fovea_blocks.1 as i32);
        // Groups row by row (a division per group costs as much as the rest of its work).
        let (cols, rows) = s.groups;
        let all = (0..rows).flat_map(|gy| (0..cols).map(move |gx| (gx * gw, gy * gh)));
        for (g, (x0, y0)) in all.enumerate() {
            let k = self.take[g];
            self.credit[g] -= k as f32;
            let more = extra.min(n - k);
            if k + more == 0 {
                continue;
            }
            // Most groups lie whole on the image and clear of the fovea: their blocks need no
            // test.
            let clear = x0 + gw <= whole.0
                && y0 + gh <= whole.1
                && ((x0 + gw) as i32 <= fx
                    || x0 as i32 >= fx1
                    || (y0 + gh) as i32 <= fy
                    || y0 as i32 >= fy1);
            let mut phase = self.next[g];
            for j in 0..k + more {
                let (cx, cy) = self.cells[phase as usize];
                phase = if phase + 1 == n { 0 } else { phase + 1 };
                let (bx, by) = (x0 + cx, y0 + cy);
                let (x, y) = (i64::from(bx), i64::from(by));
                let px = match clear {
                    true => block_px,
                    false if !s.on_screen(x, y) => continue,
                    false if s.in_fovea(fp, x, y) => 0,
                    false => s.block_pixels(x, y),
                };
                let b = by as usize * s.blocks.0 as usize + bx as usize;
                plan.bits[b / 32] |= 1 << (b % 32);
                plan.units.push(bx | by << 16);
                plan.pixels += px;
                if j >= k {
                    plan.extra_pixels += px;
                }
            }
            self.next[g] = phase;
        }
        plan
    }

    /// Caps the frame's blocks at `cap`, the groups with the most credit first (the lower
    /// index on a tie), as a sort of every group by credit would; the credits are bucketed
    /// and only the bucket the cap falls in is sorted.
    fn cap(&mut self, n: u32, cap: usize) {
        // A group that asks for a block has a credit in [1, n].
        let span = (n.max(2) - 1) as f32;
        let bucket =
            |c: f32| (((c - 1.0) / span * CAP_BUCKETS as f32) as usize).min(CAP_BUCKETS - 1);
        let mut asked = [0usize; CAP_BUCKETS];
        for (&c, &k) in self.credit.iter().zip(&self.take) {
            if k > 0 {
                asked[bucket(c)] += k as usize;
            }
        }
        let mut left = cap;
        let mut edge = 0;
        for b in (0..CAP_BUCKETS).rev() {
            if asked[b] > left {
                edge = b;
                break;
            }
            left -= asked[b];
        }
        let mut tied = Vec::new();
        for (g, (&c, k)) in self.credit.iter().zip(self.take.iter_mut()).enumerate() {
            if *k > 0 {
                match bucket(c).cmp(&edge) {
                    std::cmp::Ordering::Less => *k = 0,
                    std::cmp::Ordering::Equal => tied.push(g),
                    std::cmp::Ordering::Greater => {}
                }
            }
        }
        tied.sort_by(|&a, &b| self.credit[b].total_cmp(&self.credit[a]).then(a.cmp(&b)));
        for g in tied {
            let k = (self.take[g] as usize).min(left);
            self.take[g] = k as u32;
            left -= k;
        }
    }
}

/// A saccade's extra refresh, frame by frame: nothing while the gaze source reports the
/// saccade, then `saccade_blocks` of every group on the landing frame, and with
/// `saccade_repay` a pause of the regular refresh after it.
#[derive(Debug, Clone, Default)]
pub struct SaccadeRefresh {
    /// Whether the last frame was in a saccade.
    during: bool,
    /// Frames of the pause left.
    pause: u32,
}

/// What a frame of the saccade refresh does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SaccadeFrame {
    /// Blocks of every group it adds (the landing frame's).
    pub extra: u32,
    /// Whether the periphery's regular refresh pauses (the repaid frames after a landing).
    pub paused: bool,
}

impl SaccadeRefresh {
    pub fn frame(&mut self, s: &Schedule, saccade: bool) -> SaccadeFrame {
        let landing = self.during && !saccade;
        self.during = saccade;
        if landing {
            self.pause = s.config.saccade_pause();
            return SaccadeFrame {
                extra: s.config.saccade_blocks(),
                paused: false,
            };
        }
        let paused = self.pause > 0;
        self.pause = self.pause.saturating_sub(1);
        SaccadeFrame { extra: 0, paused }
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
            let r = Eccentric::new(&s).rates(&s, &fp, gaze);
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
        let r = Eccentric::new(&s).rates(&s, &s.plan(gaze, 0), gaze);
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

    /// The rates as the model states them, group by group: the oracle of `Eccentric`'s
    /// precomputed rays and fovea overlap.
    fn eccentric_oracle(s: &Schedule, plan: &FramePlan, gaze: (f32, f32)) -> Vec<f32> {
        let (gw, gh) = s.config.group;
        let (bw, bh) = s.config.block;
        let n = s.n() as f32;
        let overlap = |a0: i64, a1: i64, b0: i64, b1: i64| (a1.min(b1) - a0.max(b0)).max(0);
        let (fx, fy) = (
            i64::from(plan.fovea_origin.0),
            i64::from(plan.fovea_origin.1),
        );
        let (fw, fh) = (i64::from(s.fovea_blocks.0), i64::from(s.fovea_blocks.1));
        let (mut w, mut a) = (Vec::new(), Vec::new());
        for gy in 0..s.groups.1 {
            for gx in 0..s.groups.0 {
                let (x0, y0) = (i64::from(gx * gw), i64::from(gy * gh));
                let on_x = overlap(x0, x0 + i64::from(gw), 0, i64::from(s.blocks.0));
                let on_y = overlap(y0, y0 + i64::from(gh), 0, i64::from(s.blocks.1));
                let in_x = overlap(x0, x0 + on_x, fx, fx + fw);
                let in_y = overlap(y0, y0 + on_y, fy, fy + fh);
                a.push((on_x * on_y - in_x * in_y) as f32 / n);
                let centre = (
                    ((x0 as f32 + on_x as f32 * 0.5) * bw as f32).min(s.width as f32),
                    ((y0 as f32 + on_y as f32 * 0.5) * bh as f32).min(s.height as f32),
                );
                let e = s.config.display.angle_deg(s.width, s.height, centre, gaze);
                w.push(1.0 / mar_deg(e.max(s.config.fovea_deg)));
            }
        }
        scale_to_budget(&w, &a, ECCENTRIC_MIN_RATE, n)
    }

    #[test]
    fn the_fast_rates_are_the_models_at_every_group() {
        // An image whose blocks and groups overhang its edges, and gazes inside, on an edge,
        // in a corner and off the image; one with no fovea.
        for fovea_deg in [5.0, 0.0] {
            let c = ScheduleConfig {
                rates: Rates::Eccentricity,
                fovea_deg,
                ..ScheduleConfig::default()
            };
            let s = Schedule::new(643, 361, c).unwrap();
            let e = Eccentric::new(&s);
            for gaze in [
                (321.0, 180.5),
                (0.0, 200.0),
                (642.0, 360.0),
                (-300.0, 900.0),
            ] {
                let fp = s.plan(gaze, 0);
                let (fast, slow) = (e.rates(&s, &fp, gaze), eccentric_oracle(&s, &fp, gaze));
                for (g, (a, b)) in fast.iter().zip(&slow).enumerate() {
                    // f32 rounding of two formulas for one angle: chord and arcsine against
                    // atan2 of the cross and dot products.
                    assert!(
                        (a - b).abs() <= 1e-4 * b,
                        "fovea {fovea_deg}, gaze {gaze:?}, group {g}: {a} {b}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_arcsine_is_libms_within_f32_rounding() {
        for i in 0..=10_000 {
            let x = i as f32 / 10_000.0;
            assert!(
                (asin(x) - x.asin()).abs() < 4e-7,
                "{x}: {} {}",
                asin(x),
                x.asin()
            );
        }
    }

    #[test]
    fn the_cap_keeps_the_groups_with_the_most_credit() {
        // Against a sort of every group by credit, on credits that tie and spread.
        let s = schedule(Rates::Eccentricity);
        let n = s.n();
        let mut seed = 11u64;
        for round in 0..200 {
            let mut c = Credits::new(&s);
            for credit in c.credit.iter_mut() {
                seed = seed
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let r = (seed >> 40) as f32 / (1u64 << 24) as f32;
                // A third on a few shared values, the rest spread over [0, n].
                *credit = match round % 3 {
                    0 => (r * 4.0).floor() * 2.0 + 1.0,
                    _ => r * n as f32,
                }
                .min(n as f32);
            }
            c.take = c.credit.iter().map(|&x| x.floor() as u32).collect();
            let asked: usize = c.take.iter().map(|&k| k as usize).sum();
            let cap = asked * (round % 7 + 1) / 8;
            let mut want = c.take.clone();
            let mut order: Vec<usize> = (0..want.len()).collect();
            order.sort_by(|&a, &b| c.credit[b].total_cmp(&c.credit[a]).then(a.cmp(&b)));
            let mut left = cap as u32;
            for g in order {
                want[g] = want[g].min(left);
                left -= want[g];
            }
            c.cap(n, cap);
            assert_eq!(c.take, want, "round {round}");
        }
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
            let r = Eccentric::new(&s).rates(&s, &fp, gaze);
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
    fn a_saccade_refreshes_a_whole_cycle_on_its_landing_frame() {
        let s = schedule(Rates::Uniform);
        let mut sr = SaccadeRefresh::default();
        let n = s.n();
        // Fixation, a saccade of three frames, the landing, fixation again.
        let marks = [false, true, true, true, false, false, false];
        let f: Vec<SaccadeFrame> = marks.iter().map(|&m| sr.frame(&s, m)).collect();
        assert_eq!(
            f.iter().map(|f| f.extra).collect::<Vec<_>>(),
            [0, 0, 0, 0, n, 0, 0]
        );
        assert!(f.iter().all(|f| !f.paused), "no pause without repay");
        // A saccade of one frame gets its whole refresh too; a cap of a half adds half of the
        // cycle, and repaying half of that pauses the regular refresh for a quarter of the
        // cycle's frames after the landing.
        let mut c = s.config.clone();
        (c.saccade_refresh, c.saccade_cap, c.saccade_repay) = (true, 0.5, 0.5);
        let q = Schedule::new(s.width, s.height, c).unwrap();
        let marks = [true, false, false, false, false, false, false];
        let f: Vec<SaccadeFrame> = marks.iter().map(|&m| sr.frame(&q, m)).collect();
        assert_eq!(
            f.iter().map(|f| f.extra).collect::<Vec<_>>(),
            [0, n / 2, 0, 0, 0, 0, 0]
        );
        let pause = (n / 4) as usize;
        let paused: Vec<bool> = f.iter().map(|f| f.paused).collect();
        assert_eq!(paused[2..2 + pause], vec![true; pause][..]);
        assert!(!paused[..2].iter().chain(&paused[2 + pause..]).any(|&p| p));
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
