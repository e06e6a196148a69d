//! Adaptive refresh, the paper's future work: each cycle group's share of the frame's blocks
//! follows how wrong its stale pixels are likely to be, within RRM's own budget. A group's
//! score (shaders/reproject_gather.wgsl) sums, over its pixels last frame, how far each moved
//! and whether reprojection had to fill or trace it. Its rate, in blocks per frame, is
//! MIN_RATE plus its share of the rest in proportion to its score, so the rates add up to one
//! block per group (what plain RRM traces); a still screen gives every group rate 1, plain RRM.
//! Each group keeps a credit and walks its own cycle order: the frame traces floor(credit)
//! blocks of it. Never more blocks than groups in a frame: where the credits ask for more,
//! the groups with the most credit go first.

use super::Schedule;

/// Blocks per frame of a group whose pixels do not move: its period is at most N / MIN_RATE.
pub const MIN_RATE: f32 = 0.5;

/// The longest a block waits between two refreshes, in frames, for a cycle of `n` blocks (the
/// credit of a group never falls below MIN_RATE per frame; one frame of slack for the budget's
/// tie-break).
pub fn max_period(n: u32) -> u32 {
    (n as f32 / MIN_RATE).ceil() as u32 + 1
}

/// The blocks one frame traces outside the fovea.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AdaptivePlan {
    /// One bit per block, row-major, set for the blocks listed in `units`.
    pub bits: Vec<u32>,
    /// The blocks, bx | by << 16.
    pub units: Vec<u32>,
}

#[derive(Debug, Clone)]
pub struct Adaptive {
    credit: Vec<f32>,
    /// Each group's next phase in its cycle order.
    next: Vec<u32>,
}

impl Adaptive {
    pub fn new(s: &Schedule) -> Adaptive {
        let g = (s.groups.0 * s.groups.1) as usize;
        Adaptive {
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

    /// The next frame's blocks, from each group's score of the last frame (None: no scores
    /// yet, every group at rate 1).
    pub fn plan(&mut self, s: &Schedule, scores: Option<&[u32]>) -> AdaptivePlan {
        let groups = self.credit.len();
        let n = s.n();
        let total: f64 = scores.map_or(0.0, |v| v.iter().map(|&x| f64::from(x)).sum());
        let share = (1.0 - MIN_RATE) * groups as f32;
        for (g, c) in self.credit.iter_mut().enumerate() {
            let rate = match scores {
                Some(v) if total > 0.0 => MIN_RATE + share * (f64::from(v[g]) / total) as f32,
                _ => 1.0,
            };
            // A group cannot trace more than its whole cycle in one frame.
            *c = (*c + rate).min(n as f32);
        }
        let mut take: Vec<u32> = self.credit.iter().map(|&c| c.floor() as u32).collect();
        let asked: usize = take.iter().map(|&k| k as usize).sum();
        if asked > groups {
            // Over budget: the groups with the most credit first; the others keep theirs.
            let mut order: Vec<usize> = (0..groups).collect();
            order.sort_by(|&a, &b| self.credit[b].total_cmp(&self.credit[a]).then(a.cmp(&b)));
            let mut left = groups as u32;
            for g in order {
                take[g] = take[g].min(left);
                left -= take[g];
            }
        }
        let (gw, gh) = s.config.group;
        let words = (s.blocks.0 as usize * s.blocks.1 as usize).div_ceil(32);
        let mut plan = AdaptivePlan {
            bits: vec![0; words],
            units: Vec::with_capacity(groups),
        };
        for (g, &k) in take.iter().enumerate() {
            self.credit[g] -= k as f32;
            let (gx, gy) = (g as u32 % s.groups.0, g as u32 / s.groups.0);
            for j in 0..k {
                let (cx, cy) = s.cell_at((self.next[g] + j) % n);
                let (bx, by) = (gx * gw + cx, gy * gh + cy);
                if s.on_screen(i64::from(bx), i64::from(by)) {
                    let b = by as usize * s.blocks.0 as usize + bx as usize;
                    plan.bits[b / 32] |= 1 << (b % 32);
                    plan.units.push(bx | by << 16);
                }
            }
            self.next[g] = (self.next[g] + k) % n;
        }
        plan
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schedule::ScheduleConfig;

    fn schedule() -> Schedule {
        let c = ScheduleConfig {
            reproject: true,
            adaptive: true,
            ..ScheduleConfig::default()
        };
        Schedule::new(64, 48, c).unwrap()
    }

    #[test]
    fn never_over_budget_and_every_block_within_the_max_period() {
        let s = schedule();
        let mut a = Adaptive::new(&s);
        let groups = (s.groups.0 * s.groups.1) as usize;
        let blocks = (s.blocks.0 * s.blocks.1) as usize;
        let mut last = vec![0u32; blocks];
        let mut seed = 7u64;
        for f in 1..=500u32 {
            // Scores that jump around, with a hot corner and many zeros.
            let scores: Vec<u32> = (0..groups)
                .map(|g| {
                    seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                    let hot = if g < groups / 5 { 1000 } else { 0 };
                    hot + u32::from((seed >> 40).is_multiple_of(3)) * (seed >> 50) as u32 % 50
                })
                .collect();
            let p = a.plan(&s, Some(&scores));
            assert!(
                p.units.len() <= groups,
                "frame {f}: {} blocks",
                p.units.len()
            );
            for &u in &p.units {
                let (bx, by) = (u & 0xFFFF, u >> 16);
                let b = (by * s.blocks.0 + bx) as usize;
                assert!(p.bits[b / 32] >> (b % 32) & 1 == 1);
                last[b] = f;
            }
            if f > 2 * max_period(s.n()) {
                let oldest = last.iter().map(|&l| f - l).max().unwrap();
                assert!(
                    oldest < max_period(s.n()),
                    "frame {f}: a block waited {oldest}"
                );
            }
        }
    }

    #[test]
    fn without_motion_it_is_plain_rrm() {
        let s = schedule();
        let mut a = Adaptive::new(&s);
        let groups = (s.groups.0 * s.groups.1) as usize;
        let (gw, gh) = s.config.group;
        for k in 0..s.n() {
            let p = a.plan(&s, Some(&vec![0; groups]));
            // One block of every group, at phase k of its order (the last column of groups
            // overhangs the image: its blocks there are off screen).
            let (cx, cy) = s.cell_at(k);
            let on_screen = (0..groups as u32)
                .filter(|g| {
                    let (gx, gy) = (g % s.groups.0, g / s.groups.0);
                    s.on_screen(i64::from(gx * gw + cx), i64::from(gy * gh + cy))
                })
                .count();
            assert_eq!(p.units.len(), on_screen);
            assert!(p
                .units
                .iter()
                .all(|&u| (u & 0xFFFF) % gw == cx && (u >> 16) % gh == cy));
        }
    }

    #[test]
    fn moving_groups_get_more_blocks_than_still_ones() {
        let s = schedule();
        let mut a = Adaptive::new(&s);
        let groups = (s.groups.0 * s.groups.1) as usize;
        let scores: Vec<u32> = (0..groups).map(|g| u32::from(g == 0) * 100).collect();
        let mut count = vec![0usize; groups];
        for _ in 0..24 {
            for u in a.plan(&s, Some(&scores)).units {
                let (bx, by) = (u & 0xFFFF, u >> 16);
                let g = (by / s.config.group.1) * s.groups.0 + bx / s.config.group.0;
                count[g as usize] += 1;
            }
        }
        // Group 0 traces its whole cycle every frame; the still ones half a block per frame.
        assert_eq!(count[0], 24 * s.n() as usize);
        // (Groups of the last column overhang the image: some of their blocks are off screen.)
        let whole = |g: usize| (g as u32 % s.groups.0 + 1) * s.config.group.0 <= s.blocks.0;
        for (g, &c) in count.iter().enumerate().skip(1).filter(|&(g, _)| whole(g)) {
            assert!((11..=13).contains(&c), "group {g}: {c} blocks in 24 frames");
        }
    }
}
