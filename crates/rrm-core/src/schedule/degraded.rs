//! The spatial-degradation baseline (the paper's Fig. 8): instead of refreshing one block of every
//! cycle group per frame, the periphery is traced every frame at one ray per gw x gh pixel cell
//! into a compact target of samples and upsampled where the image is wanted. The same ray count
//! as RRM with that group: a like-for-like comparison. Its rays are packed: at each step of a
//! work unit the lanes of a workgroup trace adjacent cells.

use super::{FramePlan, Schedule};
use crate::error::{invalid, Result};
use crate::gpu::types::WG;

/// What the schedule does with the periphery.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mode {
    /// Refresh Rate Modulation: one block of each cycle group per frame, kept in the buffer.
    #[default]
    Rrm,
    /// Spatial degradation: one pixel of each gw x gh cell per frame, then an upsample pass.
    Degraded,
}

/// How the degraded periphery is filled in from its samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Upsample {
    /// Every pixel of a cell takes its cell's sample: visible blocks.
    #[default]
    Nearest,
    /// A tent (bilinear) filter between the four nearest samples: no seams, less sharpness.
    Blur,
}

impl Mode {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "rrm" => Ok(Mode::Rrm),
            "degraded" => Ok(Mode::Degraded),
            _ => Err(invalid(format!(
                "unknown mode '{s}'; use 'rrm' or 'degraded'"
            ))),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Mode::Rrm => "rrm",
            Mode::Degraded => "degraded",
        }
    }
    /// `Frame.mode` in types.wgsl.
    pub fn gpu(self) -> u32 {
        match self {
            Mode::Rrm => 0,
            Mode::Degraded => 1,
        }
    }
}

impl Upsample {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "nearest" => Ok(Upsample::Nearest),
            "blur" => Ok(Upsample::Blur),
            _ => Err(invalid(format!(
                "unknown upsample '{s}'; use 'nearest' or 'blur'"
            ))),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Upsample::Nearest => "nearest",
            Upsample::Blur => "blur",
        }
    }
    /// `Frame.upsample` in types.wgsl.
    pub fn gpu(self) -> u32 {
        match self {
            Upsample::Nearest => 0,
            Upsample::Blur => 1,
        }
    }
}

/// Count of `c` in `0..cells` whose sample `min(c * g + phase, size - 1)` lies in `[lo, hi)`.
fn samples_in(cells: u32, g: u32, phase: u32, size: u32, lo: i64, hi: i64) -> u64 {
    (0..cells)
        .filter(|&c| {
            let s = i64::from((c * g + phase).min(size - 1));
            s >= lo && s < hi
        })
        .count() as u64
}

impl Schedule {
    /// The pixel of each gw x gh cell the baseline traces, as an offset in the cell: its centre.
    /// Fixed every frame (the phase of the baseline never advances).
    pub fn degraded_phase(&self) -> (u32, u32) {
        (self.config.group.0 / 2, self.config.group.1 / 2)
    }

    /// Cells across and down the image in degraded mode (gw x gh pixels each).
    pub fn degraded_cells(&self) -> (u32, u32) {
        (
            self.width.div_ceil(self.config.group.0),
            self.height.div_ceil(self.config.group.1),
        )
    }

    /// Invocations tracing the periphery's cells: whole workgroups, each WG * block_pixels()
    /// cells, an invocation's cells WG apart.
    pub(super) fn degraded_units(&self) -> u64 {
        let (ncx, ncy) = self.degraded_cells();
        let per_group = u64::from(WG) * u64::from(self.config.block.0 * self.config.block.1);
        (u64::from(ncx) * u64::from(ncy)).div_ceil(per_group) * u64::from(WG)
    }

    /// Pixels traced by a degraded frame: the on-screen foveal pixels, plus one sample per cell
    /// whose sample pixel lies outside the fovea (those inside are traced by the fovea anyway).
    pub(super) fn degraded_traced_pixels(&self, plan: &FramePlan) -> u64 {
        let (bw, bh) = (
            i64::from(self.config.block.0),
            i64::from(self.config.block.1),
        );
        let (gw, gh) = self.config.group;
        let (px, py) = self.degraded_phase();
        let (ncx, ncy) = self.degraded_cells();
        let x0 = i64::from(plan.fovea_origin.0) * bw;
        let y0 = i64::from(plan.fovea_origin.1) * bh;
        let x1 = x0 + i64::from(self.fovea_blocks.0) * bw;
        let y1 = y0 + i64::from(self.fovea_blocks.1) * bh;
        let clip =
            |lo: i64, hi: i64, size: u32| (hi.min(i64::from(size)) - lo.max(0)).max(0) as u64;
        let fovea = clip(x0, x1, self.width) * clip(y0, y1, self.height);
        let inside = samples_in(ncx, gw, px, self.width, x0, x1)
            * samples_in(ncy, gh, py, self.height, y0, y1);
        fovea + u64::from(ncx) * u64::from(ncy) - inside
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schedule::ScheduleConfig;

    fn degraded(w: u32, h: u32, group: (u32, u32), fovea_deg: f32) -> Schedule {
        let c = ScheduleConfig {
            group,
            fovea_deg,
            mode: Mode::Degraded,
            ..ScheduleConfig::default()
        };
        Schedule::new(w, h, c).unwrap()
    }

    /// Brute force over every cell, against the separable count.
    #[test]
    fn traced_pixels_match_brute_force() {
        for (group, gaze, fovea) in [
            ((3, 4), (50.0, 40.0), 5.0),
            ((11, 12), (0.0, 0.0), 2.5),
            ((1, 1), (100.0, 10.0), 5.0),
            ((6, 8), (-500.0, 40.0), 10.0),
            ((2, 3), (80.0, 48.0), 0.0),
        ] {
            let s = degraded(161, 97, group, fovea);
            let plan = s.plan(gaze, 7);
            let (bw, bh) = s.config.block;
            let (ph, pv) = s.degraded_phase();
            let (ncx, ncy) = s.degraded_cells();
            let mut want = 0u64;
            for y in 0..s.height {
                for x in 0..s.width {
                    let in_fovea = s.in_fovea(&plan, i64::from(x / bw), i64::from(y / bh));
                    let sample = x == (x / group.0 * group.0 + ph).min(s.width - 1)
                        && y == (y / group.1 * group.1 + pv).min(s.height - 1);
                    want += u64::from(in_fovea || sample);
                }
            }
            assert!(ncx * group.0 >= s.width && ncy * group.1 >= s.height);
            assert_eq!(s.traced_pixels(&plan), want, "{group:?} {gaze:?} {fovea}");
        }
    }

    #[test]
    fn names_round_trip_and_bad_names_fail() {
        for m in [Mode::Rrm, Mode::Degraded] {
            assert_eq!(Mode::parse(m.name()).unwrap(), m);
        }
        for u in [Upsample::Nearest, Upsample::Blur] {
            assert_eq!(Upsample::parse(u.name()).unwrap(), u);
        }
        assert!(Mode::parse("fast").is_err());
        assert!(Upsample::parse("cubic").is_err());
    }
}
