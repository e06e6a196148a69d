//! Adaptive refresh, the paper's future work: each cycle group's share of the frame's blocks
//! follows how wrong its stale pixels are likely to be, within RRM's own budget. A group's
//! score (shaders/reproject_gather.wgsl) sums, over its pixels last frame, how far each moved
//! and whether reprojection had to fill or trace it. Its rate, in blocks per frame, is
//! MIN_RATE of its base rate (1, or its eccentricity rate: rates.rs) plus its share of the rest
//! in proportion to its score times its base rate, so the rates add up to what the base rates
//! trace; a still screen gives every group its base rate. `rates::Credits` turns the rates into
//! blocks.

/// The share of its base rate a group whose pixels do not move keeps: its period is at most
/// N / (MIN_RATE * the lowest base rate).
pub const MIN_RATE: f32 = 0.5;

/// Each group's rate from its score of the last frame (None: no scores yet, the base rates).
pub fn rates(base: &[f32], scores: Option<&[u32]>) -> Vec<f32> {
    let Some(scores) = scores else {
        return base.to_vec();
    };
    let weighted: f64 = scores
        .iter()
        .zip(base)
        .map(|(&s, &b)| f64::from(s) * f64::from(b))
        .sum();
    if weighted <= 0.0 {
        return base.to_vec();
    }
    let share = f64::from(1.0 - MIN_RATE) * base.iter().map(|&b| f64::from(b)).sum::<f64>();
    scores
        .iter()
        .zip(base)
        .map(|(&s, &b)| MIN_RATE * b + (share * f64::from(s) * f64::from(b) / weighted) as f32)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schedule::rates::Credits;
    use crate::schedule::{FramePlan, Schedule, ScheduleConfig};

    /// The frame's blocks for these scores, on plain RRM's base rates, the fovea off screen.
    fn plan(
        a: &mut Credits,
        s: &Schedule,
        scores: Option<&[u32]>,
    ) -> super::super::rates::BlockPlan {
        let fp: FramePlan = s.plan((-1e4, -1e4), 0);
        let base = vec![1.0; (s.groups.0 * s.groups.1) as usize];
        a.plan(s, &fp, &rates(&base, scores), 0)
    }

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
        let mut a = Credits::new(&s);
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
            let p = plan(&mut a, &s, Some(&scores));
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
            if f > 2 * s.config.max_period() {
                let oldest = last.iter().map(|&l| f - l).max().unwrap();
                assert!(
                    oldest < s.config.max_period(),
                    "frame {f}: a block waited {oldest}"
                );
            }
        }
    }

    #[test]
    fn without_motion_it_is_plain_rrm() {
        let s = schedule();
        let mut a = Credits::new(&s);
        let groups = (s.groups.0 * s.groups.1) as usize;
        let (gw, gh) = s.config.group;
        for k in 0..s.n() {
            let p = plan(&mut a, &s, Some(&vec![0; groups]));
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
        let mut a = Credits::new(&s);
        let groups = (s.groups.0 * s.groups.1) as usize;
        let scores: Vec<u32> = (0..groups).map(|g| u32::from(g == 0) * 100).collect();
        let mut count = vec![0usize; groups];
        for _ in 0..24 {
            for u in plan(&mut a, &s, Some(&scores)).units {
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
