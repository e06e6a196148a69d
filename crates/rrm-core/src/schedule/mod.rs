//! The refresh schedule: the foveal rectangle from the gaze and the display geometry, the cycle
//! groups of the periphery, and the refresh order inside a group.

use crate::error::{invalid, Result};
use crate::gpu::types::WG;

pub mod adaptive;
mod degraded;
mod presets;
pub mod rates;
pub use degraded::{Mode, Upsample};
pub use presets::Preset;
pub use rates::Rates;

/// Physical display the image is shown on, full screen. Pixels per degree follow from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Display {
    pub width_m: f32,
    pub height_m: f32,
    pub distance_m: f32,
}

impl Display {
    /// A 16:9 screen of the given diagonal, viewed from `distance_m`.
    pub fn from_diagonal(diagonal_in: f32, distance_m: f32) -> Self {
        let d = diagonal_in * 0.0254 / (16.0f32.hypot(9.0));
        Display {
            width_m: 16.0 * d,
            height_m: 9.0 * d,
            distance_m,
        }
    }

    /// Visual angle in degrees between two image points (pixels, top-left origin) of a
    /// `width` x `height` image shown full screen, the eye on the screen's central axis.
    pub fn angle_deg(&self, width: u32, height: u32, a: (f32, f32), b: (f32, f32)) -> f32 {
        let (a, b) = (
            self.eye_ray(width, height, a),
            self.eye_ray(width, height, b),
        );
        // atan2 of |a x b| and a.b: exact for tiny angles, where acos of a cosine near 1 is not.
        a.cross(b).length().atan2(a.dot(b)).to_degrees()
    }

    /// The ray from the eye to image point `p` (pixels, top-left origin) of a `width` x
    /// `height` image shown full screen, in metres (not normalised).
    pub fn eye_ray(&self, width: u32, height: u32, p: (f32, f32)) -> glam::Vec3 {
        glam::Vec3::new(
            (p.0 / width as f32 - 0.5) * self.width_m,
            (p.1 / height as f32 - 0.5) * self.height_m,
            self.distance_m,
        )
    }

    /// The visual angle in degrees between each pixel centre of a `width` x `height` image and
    /// `gaze` (image pixels), in rows: the eccentricity map.
    pub fn eccentricity_deg(&self, width: u32, height: u32, gaze: (f32, f32)) -> Vec<f32> {
        (0..height)
            .flat_map(|y| (0..width).map(move |x| (x as f32 + 0.5, y as f32 + 0.5)))
            .map(|p| self.angle_deg(width, height, p, gaze))
            .collect()
    }

    pub fn validate(&self) -> Result<()> {
        for (what, v) in [
            ("screen width", self.width_m),
            ("screen height", self.height_m),
            ("viewing distance", self.distance_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(format!("{what} must be finite and > 0 m, got {v}")));
            }
        }
        Ok(())
    }
}

impl Display {
    /// The paper's setup: a 24-inch 16:9 monitor viewed from 0.6 m; the one default of every
    /// API that takes a display (`from_diagonal(24.0, 0.6)`, which a test checks).
    pub const DEFAULT: Display = Display {
        width_m: 0.531_312_47,
        height_m: 0.298_863_26,
        distance_m: 0.6,
    };
}

impl Default for Display {
    fn default() -> Self {
        Display::DEFAULT
    }
}

/// The order in which the blocks of a cycle group are refreshed, one per frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RefreshOrder {
    /// Row by row, left to right.
    Horizontal,
    /// Row by row, alternating direction, so consecutive blocks are neighbours.
    Serpentine,
    /// A fixed pseudo-random permutation.
    Scattered,
    /// A user permutation of `0..N` (cell index = row * group width + column).
    Custom(Vec<u32>),
}

impl RefreshOrder {
    /// The named orders, as `parse` takes them.
    pub const NAMES: [&'static str; 3] = ["horizontal", "serpentine", "scattered"];

    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "horizontal" => Ok(RefreshOrder::Horizontal),
            "serpentine" => Ok(RefreshOrder::Serpentine),
            "scattered" => Ok(RefreshOrder::Scattered),
            _ => Err(invalid(format!(
                "unknown refresh order '{s}'; use 'horizontal', 'serpentine', 'scattered' or a permutation"
            ))),
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            RefreshOrder::Horizontal => "horizontal",
            RefreshOrder::Serpentine => "serpentine",
            RefreshOrder::Scattered => "scattered",
            RefreshOrder::Custom(_) => "custom",
        }
    }

    /// Cell index traced at each phase k = 0..gw*gh.
    fn cells(&self, gw: u32, gh: u32) -> Result<Vec<u32>> {
        let n = gw * gh;
        Ok(match self {
            RefreshOrder::Horizontal => (0..n).collect(),
            RefreshOrder::Serpentine => (0..n)
                .map(|k| {
                    let (row, col) = (k / gw, k % gw);
                    row * gw + if row % 2 == 0 { col } else { gw - 1 - col }
                })
                .collect(),
            RefreshOrder::Scattered => {
                // Fisher-Yates with a fixed LCG: the same permutation on every run and device.
                let mut p: Vec<u32> = (0..n).collect();
                let mut state: u64 = 0x9E37_79B9_7F4A_7C15 ^ u64::from(n);
                for i in (1..p.len()).rev() {
                    state = state
                        .wrapping_mul(6_364_136_223_846_793_005)
                        .wrapping_add(1_442_695_040_888_963_407);
                    let j = ((state >> 33) % (i as u64 + 1)) as usize;
                    p.swap(i, j);
                }
                p
            }
            RefreshOrder::Custom(p) => {
                let mut seen = vec![false; n as usize];
                if p.len() != n as usize
                    || !p
                        .iter()
                        .all(|&c| c < n && !std::mem::replace(&mut seen[c as usize], true))
                {
                    return Err(invalid(format!(
                        "a custom order must be a permutation of 0..{n} (the group has {gw} x {gh} blocks), got {p:?}"
                    )));
                }
                p.clone()
            }
        })
    }
}

/// Everything `configure()` can change between frames.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduleConfig {
    /// Pixel block (work unit) in pixels: the unit the schedule refreshes.
    pub block: (u32, u32),
    /// Cycle group in blocks; N = gw * gh. (1, 1) is full refresh.
    pub group: (u32, u32),
    pub order: RefreshOrder,
    /// Foveal radius in degrees of visual angle; 0 for no fovea.
    pub fovea_deg: f32,
    pub display: Display,
    /// RRM, or the spatial-degradation baseline with the same ray budget (degraded.rs).
    pub mode: Mode,
    pub upsample: Upsample,
    /// Move the stale pixels to where their surface is now, and trace the pixels nothing lands
    /// on (RRM only: the baseline keeps no stale pixels).
    pub reproject: bool,
    /// Adaptive refresh (adaptive.rs): each group's share of the blocks follows how much its
    /// pixels move, at RRM's ray budget; needs `reproject`, whose pass measures the motion.
    pub adaptive: bool,
    /// Each group's rate from its eccentricity, at RRM's ray budget (rates.rs; RRM only).
    pub rates: Rates,
    /// The frame encoded as a saccade lands (the first one out of it) also traces up to
    /// `saccade_cap` of a whole cycle of every group, the oldest blocks first (rates.rs; RRM
    /// only).
    pub saccade_refresh: bool,
    /// The share of a whole cycle one saccade may add, in (0, 1].
    pub saccade_cap: f32,
    /// The share of a saccade's refresh repaid from the frames after the landing, in [0, 1]:
    /// the periphery's regular refresh pauses for that share of the blocks it added (per
    /// group), since it would re-trace blocks the landing frame traced. 1 spends no more rays
    /// than plain RRM over a run; 0 (the default) adds them all.
    pub saccade_repay: f32,
}

impl Default for ScheduleConfig {
    fn default() -> Self {
        ScheduleConfig {
            block: (2, 2),
            group: (3, 4),
            order: RefreshOrder::Serpentine,
            fovea_deg: 5.0,
            display: Display::default(),
            mode: Mode::Rrm,
            upsample: Upsample::Nearest,
            reproject: false,
            adaptive: false,
            rates: Rates::Uniform,
            saccade_refresh: false,
            saccade_cap: rates::DEFAULT_SACCADE_CAP,
            saccade_repay: 0.0,
        }
    }
}

impl ScheduleConfig {
    /// Frames per peripheral refresh cycle.
    pub fn n(&self) -> u32 {
        self.group.0 * self.group.1
    }

    /// The most frames between two traces of a pixel outside the fovea: N, or the longest
    /// period the graded rates allow (eccentricity, adaptive refresh, or both), plus the pause
    /// a saccade's repaid refresh may add.
    pub fn max_period(&self) -> u32 {
        let mut lowest = 1.0;
        if self.rates == Rates::Eccentricity {
            lowest = rates::ECCENTRIC_MIN_RATE;
        }
        if self.adaptive {
            lowest *= adaptive::MIN_RATE;
        }
        let graded = match lowest < 1.0 {
            true => rates::max_period(self.n(), lowest),
            false => self.n(),
        };
        graded + self.saccade_pause()
    }

    /// Blocks of every group a saccade's landing frame adds: `saccade_cap` of a cycle, at
    /// least one (with `saccade_refresh`).
    pub fn saccade_blocks(&self) -> u32 {
        (self.saccade_cap * self.n() as f32).round().max(1.0) as u32
    }

    /// Frames the periphery's regular refresh pauses after a landing (`saccade_repay`): at one
    /// block per group a frame, the frames whose blocks the landing frame brought forward.
    pub fn saccade_pause(&self) -> u32 {
        match self.saccade_refresh {
            true => (self.saccade_repay * self.saccade_blocks() as f32).round() as u32,
            false => 0,
        }
    }

    /// Whether the frame's peripheral blocks are planned per group on the host and listed for
    /// the GPU (rates.rs), rather than one fixed cell of every group.
    pub fn listed(&self) -> bool {
        self.adaptive || self.rates != Rates::Uniform || self.saccade_refresh
    }

    /// Full refresh: every block every frame, no fovea. The same pipeline as RRM.
    pub fn full(block: (u32, u32)) -> Self {
        ScheduleConfig {
            block,
            group: (1, 1),
            order: RefreshOrder::Horizontal,
            fovea_deg: 0.0,
            display: Display::default(),
            mode: Mode::Rrm,
            upsample: Upsample::Nearest,
            reproject: false,
            adaptive: false,
            rates: Rates::Uniform,
            saccade_refresh: false,
            saccade_cap: rates::DEFAULT_SACCADE_CAP,
            saccade_repay: 0.0,
        }
    }
}

/// A validated configuration for one image size, with everything derived from it.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    pub width: u32,
    pub height: u32,
    pub config: ScheduleConfig,
    pub blocks: (u32, u32),
    pub groups: (u32, u32),
    /// Foveal rectangle size in blocks.
    pub fovea_blocks: (u32, u32),
    /// Foveal half extent in pixels (x, y).
    pub fovea_radius_px: (f32, f32),
    cells: Vec<u32>,
}

/// Where the schedule puts one frame's work.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FramePlan {
    pub fovea_origin: (i32, i32),
    pub cell: (u32, u32),
}

impl Schedule {
    pub fn new(width: u32, height: u32, config: ScheduleConfig) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(invalid(format!(
                "width and height must be > 0, got {width} x {height}"
            )));
        }
        // The GPU schedule divides invocation indices in f32 (schedule.wgsl, div_u): exact below 2^24.
        if u64::from(width) * u64::from(height) > 1 << 24 {
            return Err(invalid(format!(
                "at most 16,777,216 pixels (4096 x 4096) per image, got {width} x {height}"
            )));
        }
        let (bw, bh) = config.block;
        let (gw, gh) = config.group;
        if bw == 0 || bh == 0 || bw * bh > 64 {
            return Err(invalid(format!(
                "block must be at least 1 x 1 and at most 64 pixels, got {bw} x {bh}"
            )));
        }
        if gw == 0 || gh == 0 {
            return Err(invalid(format!(
                "group must be at least 1 x 1 blocks (N = gw * gh >= 1), got {gw} x {gh}"
            )));
        }
        if gw * gh > 4096 {
            return Err(invalid(format!(
                "N = gw * gh must be <= 4096, got {}",
                gw * gh
            )));
        }
        if !(config.fovea_deg.is_finite() && (0.0..60.0).contains(&config.fovea_deg)) {
            return Err(invalid(format!(
                "fovea_deg must be in [0, 60), got {}",
                config.fovea_deg
            )));
        }
        config.display.validate()?;
        if config.reproject && config.mode != Mode::Rrm {
            return Err(invalid(
                "reproject applies to mode 'rrm': the degraded baseline keeps no stale pixels",
            ));
        }
        if config.adaptive && !config.reproject {
            return Err(invalid(
                "adaptive refresh needs reproject=True: the reprojection pass measures the motion",
            ));
        }
        if config.mode != Mode::Rrm && (config.rates != Rates::Uniform || config.saccade_refresh) {
            return Err(invalid(
                "rates and saccade_refresh apply to mode 'rrm': the degraded baseline keeps no \
                 stale pixels",
            ));
        }
        if !(0.0..=1.0).contains(&config.saccade_repay) {
            return Err(invalid(format!(
                "saccade_repay is the share of a saccade's refresh repaid after it, in [0, 1]; \
                 got {}",
                config.saccade_repay
            )));
        }
        if !(config.saccade_cap > 0.0 && config.saccade_cap <= 1.0) {
            return Err(invalid(format!(
                "saccade_cap is the share of a whole cycle a saccade may add, in (0, 1]; got {}",
                config.saccade_cap
            )));
        }
        let cells = config.order.cells(gw, gh)?;
        let blocks = (width.div_ceil(bw), height.div_ceil(bh));
        let groups = (blocks.0.div_ceil(gw), blocks.1.div_ceil(gh));
        let d = &config.display;
        let extent = d.distance_m * config.fovea_deg.to_radians().tan();
        let radius = (
            extent * width as f32 / d.width_m,
            extent * height as f32 / d.height_m,
        );
        // One block more than the diameter, so the rectangle covers the radius around any gaze
        // position whatever its alignment to the block grid.
        let fovea_blocks = if config.fovea_deg > 0.0 {
            (
                (2.0 * radius.0 / bw as f32).ceil() as u32 + 1,
                (2.0 * radius.1 / bh as f32).ceil() as u32 + 1,
            )
        } else {
            (0, 0)
        };
        Ok(Schedule {
            width,
            height,
            config,
            blocks,
            groups,
            fovea_blocks,
            fovea_radius_px: radius,
            cells,
        })
    }

    /// Frames per peripheral refresh cycle.
    pub fn n(&self) -> u32 {
        self.config.n()
    }

    /// Invocations of the primary and resolve dispatches, one per work unit: the foveal
    /// blocks, then one block per cycle group; in degraded mode, from the next whole workgroup
    /// on, one per block_pixels() cells (shaders/common/schedule.wgsl, `scheduled_unit`).
    pub fn invocations(&self) -> u64 {
        let fovea = u64::from(self.fovea_blocks.0) * u64::from(self.fovea_blocks.1);
        match self.config.mode {
            Mode::Rrm => fovea + u64::from(self.groups.0) * u64::from(self.groups.1),
            Mode::Degraded => fovea.next_multiple_of(u64::from(WG)) + self.degraded_units(),
        }
    }

    /// `invocations` of a frame whose peripheral blocks are listed (`ScheduleConfig::listed`):
    /// the foveal blocks, then the `units` listed ones.
    pub fn listed_invocations(&self, units: u32) -> u64 {
        u64::from(self.fovea_blocks.0) * u64::from(self.fovea_blocks.1) + u64::from(units)
    }

    /// The most invocations a frame of this schedule dispatches (a listed frame may list every
    /// block of the image: a saccade's refresh).
    pub fn max_invocations(&self) -> u64 {
        match self.config.listed() {
            true => self.listed_invocations(self.blocks.0 * self.blocks.1),
            false => self.invocations(),
        }
    }

    pub fn plan(&self, gaze: (f32, f32), frame: u64) -> FramePlan {
        let (bw, bh) = self.config.block;
        let (fw, fh) = self.fovea_blocks;
        // Clamped so a gaze far off screen cannot overflow; the fovea then lies off screen.
        let ox = ((gaze.0 - self.fovea_radius_px.0) / bw as f32).floor();
        let oy = ((gaze.1 - self.fovea_radius_px.1) / bh as f32).floor();
        let ox = ox.clamp(-(fw as f32) - 1.0, self.blocks.0 as f32 + 1.0) as i32;
        let oy = oy.clamp(-(fh as f32) - 1.0, self.blocks.1 as f32 + 1.0) as i32;
        let c = self.cells[(frame % u64::from(self.n())) as usize];
        let gw = self.config.group.0;
        FramePlan {
            fovea_origin: (ox, oy),
            cell: match self.config.mode {
                Mode::Rrm => (c % gw, c / gw),
                // The phase never advances; `cell` is the traced pixel's offset in its cell.
                Mode::Degraded => self.degraded_phase(),
            },
        }
    }

    /// Whether block (bx, by) is inside the frame's foveal rectangle.
    pub fn in_fovea(&self, plan: &FramePlan, bx: i64, by: i64) -> bool {
        let rx = bx - i64::from(plan.fovea_origin.0);
        let ry = by - i64::from(plan.fovea_origin.1);
        rx >= 0
            && ry >= 0
            && rx < i64::from(self.fovea_blocks.0)
            && ry < i64::from(self.fovea_blocks.1)
    }

    /// Pixels of block (bx, by) inside the image (0 for a block off screen).
    pub fn block_pixels(&self, bx: i64, by: i64) -> u64 {
        let (bw, bh) = self.config.block;
        if !self.on_screen(bx, by) {
            return 0;
        }
        let w = (i64::from(self.width) - bx * i64::from(bw)).clamp(0, i64::from(bw));
        let h = (i64::from(self.height) - by * i64::from(bh)).clamp(0, i64::from(bh));
        (w * h) as u64
    }

    pub fn on_screen(&self, bx: i64, by: i64) -> bool {
        bx >= 0 && by >= 0 && bx < i64::from(self.blocks.0) && by < i64::from(self.blocks.1)
    }

    /// The on-screen pixels of the frame's foveal rectangle.
    pub fn fovea_pixels(&self, plan: &FramePlan) -> u64 {
        let mut total = 0;
        for fy in 0..i64::from(self.fovea_blocks.1) {
            for fx in 0..i64::from(self.fovea_blocks.0) {
                let bx = i64::from(plan.fovea_origin.0) + fx;
                let by = i64::from(plan.fovea_origin.1) + fy;
                total += self.block_pixels(bx, by);
            }
        }
        total
    }

    /// Pixels the frame traces: the on-screen foveal pixels plus this frame's block of every
    /// group outside the fovea. Used for ray counts in the stats.
    pub fn traced_pixels(&self, plan: &FramePlan) -> u64 {
        if self.config.mode == Mode::Degraded {
            return self.degraded_traced_pixels(plan);
        }
        let (gw, gh) = self.config.group;
        let mut total = self.fovea_pixels(plan);
        for gy in 0..i64::from(self.groups.1) {
            for gx in 0..i64::from(self.groups.0) {
                let bx = gx * i64::from(gw) + i64::from(plan.cell.0);
                let by = gy * i64::from(gh) + i64::from(plan.cell.1);
                if !self.in_fovea(plan, bx, by) {
                    total += self.block_pixels(bx, by);
                }
            }
        }
        total
    }

    /// The block of a cycle group traced at phase k of its order (0 <= k < N), relative to the
    /// group's first block.
    pub fn cell_at(&self, k: u32) -> (u32, u32) {
        let c = self.cells[k as usize];
        (c % self.config.group.0, c / self.config.group.0)
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn the_default_display_is_the_papers_24_inch_monitor() {
        assert_eq!(
            super::Display::DEFAULT,
            super::Display::from_diagonal(24.0, 0.6)
        );
    }

    use super::*;

    #[test]
    fn every_order_is_a_permutation() {
        for order in [
            RefreshOrder::Horizontal,
            RefreshOrder::Serpentine,
            RefreshOrder::Scattered,
        ] {
            for (gw, gh) in [(1, 1), (3, 4), (11, 12), (7, 1)] {
                let mut c = order.cells(gw, gh).unwrap();
                c.sort();
                assert_eq!(c, (0..gw * gh).collect::<Vec<_>>(), "{order:?} {gw}x{gh}");
            }
        }
    }

    #[test]
    fn serpentine_steps_to_neighbours() {
        let c = RefreshOrder::Serpentine.cells(3, 4).unwrap();
        for k in 1..c.len() {
            let (a, b) = (c[k - 1], c[k]);
            let d = (a as i32 % 3 - b as i32 % 3).abs() + (a as i32 / 3 - b as i32 / 3).abs();
            assert_eq!(d, 1, "{c:?}");
        }
    }

    #[test]
    fn custom_order_must_be_a_permutation() {
        assert!(RefreshOrder::Custom(vec![0, 1, 1]).cells(3, 1).is_err());
        assert!(RefreshOrder::Custom(vec![0, 1]).cells(3, 1).is_err());
        assert_eq!(
            RefreshOrder::Custom(vec![2, 0, 1]).cells(3, 1).unwrap(),
            vec![2, 0, 1]
        );
    }

    #[test]
    fn default_fovea_is_five_degrees_on_a_24_inch_screen() {
        let s = Schedule::new(1920, 1080, ScheduleConfig::default()).unwrap();
        // 0.6 m * tan(5 deg) = 52.5 mm; a 24" 16:9 screen is 531 mm wide over 1920 pixels.
        assert!(
            (s.fovea_radius_px.0 - 189.7).abs() < 0.5,
            "{:?}",
            s.fovea_radius_px
        );
        assert!(
            (s.fovea_radius_px.1 - 189.7).abs() < 0.5,
            "{:?}",
            s.fovea_radius_px
        );
    }

    #[test]
    fn the_eccentricity_map_is_the_angle_to_each_pixel_centre() {
        let d = Display::DEFAULT;
        let (w, h) = (8, 6);
        let gaze = (2.25, 4.5);
        let m = d.eccentricity_deg(w, h, gaze);
        assert_eq!(m.len(), (w * h) as usize);
        let at = |x: u32, y: u32| m[(y * w + x) as usize];
        assert_eq!(at(5, 1), d.angle_deg(w, h, (5.5, 1.5), gaze));
        // The pixel whose centre is nearest the gaze is the least eccentric.
        let min = m.iter().copied().fold(f32::INFINITY, f32::min);
        assert_eq!(min, at(2, 4));
    }

    #[test]
    fn max_period_is_n_or_adaptive_refreshs_longest() {
        let mut c = ScheduleConfig {
            group: (3, 4),
            ..ScheduleConfig::default()
        };
        assert_eq!(c.max_period(), 12);
        (c.reproject, c.adaptive) = (true, true);
        assert_eq!(c.max_period(), rates::max_period(12, adaptive::MIN_RATE));
        assert!(c.max_period() > 12);
        c.rates = Rates::Eccentricity;
        let both = adaptive::MIN_RATE * rates::ECCENTRIC_MIN_RATE;
        assert_eq!(c.max_period(), rates::max_period(12, both));
        (c.reproject, c.adaptive) = (false, false);
        assert_eq!(c.max_period(), 4 * 12 + 1);
        // A repaid saccade refresh pauses the regular one for the frames it brought forward.
        (c.saccade_refresh, c.saccade_repay, c.saccade_cap) = (true, 0.5, 1.0);
        assert_eq!(c.max_period(), 4 * 12 + 1 + 6);
    }

    #[test]
    fn bad_configs_are_rejected() {
        let bad = |f: &dyn Fn(&mut ScheduleConfig)| {
            let mut c = ScheduleConfig::default();
            f(&mut c);
            Schedule::new(64, 64, c).is_err()
        };
        assert!(bad(&|c| c.group = (0, 4)));
        assert!(bad(&|c| c.block = (0, 1)));
        assert!(bad(&|c| c.fovea_deg = f32::NAN));
        assert!(bad(&|c| c.fovea_deg = -1.0));
        assert!(bad(&|c| c.display.distance_m = 0.0));
        assert!(bad(&|c| c.saccade_cap = 0.0));
        assert!(bad(&|c| c.saccade_cap = 1.5));
        assert!(bad(&|c| c.saccade_cap = f32::NAN));
        assert!(bad(&|c| c.saccade_repay = -0.1));
        assert!(bad(&|c| c.saccade_repay = 1.5));
        assert!(bad(&|c| c.saccade_repay = f32::NAN));
        assert!(bad(
            &|c| (c.mode, c.rates) = (Mode::Degraded, Rates::Eccentricity)
        ));
        assert!(bad(
            &|c| (c.mode, c.saccade_refresh) = (Mode::Degraded, true)
        ));
        assert!(Schedule::new(0, 64, ScheduleConfig::default()).is_err());
        assert!(Schedule::new(4097, 4096, ScheduleConfig::default()).is_err());
        assert!(Schedule::new(4096, 4096, ScheduleConfig::default()).is_ok());
    }
}
