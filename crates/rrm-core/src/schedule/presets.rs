//! The named modes a configuration can be put in: RRM, RRM with reprojection, with adaptive
//! refresh too, full refresh, and the spatial-degradation baseline. The viewer's `--mode`, the
//! bindings' `configure(preset=...)`, the benches and the eval all name them this way.

use super::{Mode, Rates, ScheduleConfig};
use crate::error::{invalid, Result};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preset {
    Rrm,
    /// RRM with the stale pixels reprojected.
    Reproject,
    /// RRM with reprojection and adaptive refresh.
    Adaptive,
    /// Every block every frame, no fovea: the reference RRM is measured against.
    Full,
    /// The spatial-degradation baseline at RRM's ray budget.
    Degraded,
}

impl Preset {
    /// Every preset, in the order lists show them.
    pub const ALL: [Preset; 5] = [
        Preset::Rrm,
        Preset::Reproject,
        Preset::Adaptive,
        Preset::Full,
        Preset::Degraded,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Preset::Rrm => "rrm",
            Preset::Reproject => "reproject",
            Preset::Adaptive => "adaptive",
            Preset::Full => "full",
            Preset::Degraded => "degraded",
        }
    }

    /// One line for usage texts.
    pub fn about(self) -> &'static str {
        match self {
            Preset::Rrm => "RRM",
            Preset::Reproject => "RRM with reprojection",
            Preset::Adaptive => "RRM with reprojection and adaptive refresh",
            Preset::Full => "full refresh",
            Preset::Degraded => "the spatial-degradation baseline",
        }
    }

    pub fn parse(s: &str) -> Result<Preset> {
        Preset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| {
                let names: Vec<String> = Preset::ALL
                    .iter()
                    .map(|p| format!("'{}'", p.name()))
                    .collect();
                invalid(format!(
                    "unknown mode '{s}'; use {} or {}",
                    names[..names.len() - 1].join(", "),
                    names[names.len() - 1]
                ))
            })
    }

    /// `base` in this mode. RRM and the baseline keep its schedule and set the mode and the
    /// motion options (the baseline has no graded rates or saccade refresh); full refresh keeps its block and display and traces everything.
    pub fn apply(self, base: ScheduleConfig) -> ScheduleConfig {
        let rrm = |reproject, adaptive| ScheduleConfig {
            mode: Mode::Rrm,
            reproject,
            adaptive,
            ..base.clone()
        };
        match self {
            Preset::Rrm => rrm(false, false),
            Preset::Reproject => rrm(true, false),
            Preset::Adaptive => rrm(true, true),
            Preset::Degraded => ScheduleConfig {
                mode: Mode::Degraded,
                reproject: false,
                adaptive: false,
                rates: Rates::Uniform,
                saccade_refresh: false,
                saccade_repay: 0.0,
                ..base.clone()
            },
            Preset::Full => ScheduleConfig {
                display: base.display,
                ..ScheduleConfig::full(base.block)
            },
        }
    }

    /// The preset `config` is in (with its other settings), the inverse of `apply`.
    pub fn of(config: &ScheduleConfig) -> Preset {
        match (config.mode, config.reproject, config.adaptive) {
            (Mode::Degraded, ..) => Preset::Degraded,
            (Mode::Rrm, true, true) => Preset::Adaptive,
            (Mode::Rrm, true, false) => Preset::Reproject,
            _ if config.group == (1, 1) && config.fovea_deg == 0.0 => Preset::Full,
            _ => Preset::Rrm,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schedule::{Display, RefreshOrder, Schedule, Upsample};

    fn base() -> ScheduleConfig {
        ScheduleConfig {
            block: (4, 2),
            group: (2, 5),
            order: RefreshOrder::Scattered,
            fovea_deg: 7.5,
            display: Display::from_diagonal(30.0, 0.8),
            upsample: Upsample::Blur,
            ..ScheduleConfig::default()
        }
    }

    #[test]
    fn names_parse_back_and_unknown_ones_list_them() {
        for p in Preset::ALL {
            assert_eq!(Preset::parse(p.name()).unwrap(), p);
        }
        let e = Preset::parse("fast").unwrap_err().to_string();
        assert!(
            e.contains("'fast'") && e.contains("'rrm', ") && e.contains(" or 'degraded'"),
            "{e}"
        );
    }

    #[test]
    fn each_preset_sets_its_mode_and_keeps_the_rest() {
        let b = base();
        for p in Preset::ALL {
            let c = p.apply(b.clone());
            Schedule::new(64, 48, c.clone()).unwrap_or_else(|e| panic!("{}: {e}", p.name()));
            assert_eq!(Preset::of(&c), p, "{}", p.name());
            assert_eq!((c.block, c.display), (b.block, b.display), "{}", p.name());
            if p != Preset::Full {
                assert_eq!(
                    (c.group, &c.order, c.fovea_deg),
                    (b.group, &b.order, b.fovea_deg)
                );
            }
        }
        let full = Preset::Full.apply(b.clone());
        assert_eq!(
            full,
            ScheduleConfig {
                display: b.display,
                ..ScheduleConfig::full(b.block)
            }
        );
        let a = Preset::Adaptive.apply(Preset::Degraded.apply(b.clone()));
        assert_eq!((a.mode, a.reproject, a.adaptive), (Mode::Rrm, true, true));
        let d = Preset::Degraded.apply(a);
        assert_eq!(
            (d.mode, d.reproject, d.adaptive),
            (Mode::Degraded, false, false)
        );
        assert_eq!(Preset::Rrm.apply(d), b);
    }
}
