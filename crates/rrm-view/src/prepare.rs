//! What the viewer makes of its options before any window opens: the scene, the schedule
//! (checked by the core, the error naming the flag at fault), the physics world, the output
//! files and the gaze source. Whatever the options name that cannot be used is reported here, as
//! a bad configuration (`Failure::Config`), not later as a display failure.

use crate::app::{options_schedule, start_gaze};
use crate::args::Options;
use crate::gaze_input::GazeInput;
use crate::physics::{self, Rain};
use crate::scenes;
use crate::stats_log::StatsLog;
use crate::summary::SummaryFile;

/// What the viewer builds from its options before the window opens, so that anything they
/// name that cannot be used is reported as that, before any window (`Failure::Config`).
pub struct Prepared {
    pub scene: rrm_core::Scene,
    pub gaze: GazeInput,
    pub rain: Option<Rain>,
    pub log: Option<StatsLog>,
    pub summary: Option<SummaryFile>,
}

/// Checks the options at the first render size and builds what needs no device: the scene,
/// the schedule (checked), the physics world, the output files' folders, the stats log and the
/// summary's file, and the gaze source last (it binds its port). Errors name the flag at fault.
pub fn prepare(opts: &Options, render: (u32, u32)) -> Result<Prepared, String> {
    let scene = scenes::build(&opts.scene, opts.depth)?;
    check_schedule(opts, render)?;
    for (flag, path) in [
        ("--screenshot", &opts.screenshot),
        ("--bench-live", &opts.bench_live),
    ] {
        if let Some(p) = path {
            let dir = p.parent().filter(|d| !d.as_os_str().is_empty());
            if dir.is_some_and(|d| !d.is_dir()) {
                return Err(format!(
                    "{flag}: the folder of {} does not exist",
                    p.display()
                ));
            }
        }
    }
    let log = opts
        .stats_json
        .as_deref()
        .map(StatsLog::create)
        .transpose()
        .map_err(|e| format!("--stats-json: {e}"))?;
    let summary = opts
        .summary_json
        .as_deref()
        .map(SummaryFile::create)
        .transpose()
        .map_err(|e| format!("--summary-json: {e}"))?;
    let rain = Rain::new(
        &scene,
        opts.physics
            .unwrap_or_else(|| physics::default_mode(&opts.scene)),
        render,
        opts.display,
        opts.fovea_deg,
    )?;
    let gaze = start_gaze(opts, render)?;
    Ok(Prepared {
        scene,
        gaze,
        rain,
        log,
        summary,
    })
}

/// The core's check of the schedule the options ask for. Its message is prefixed with the
/// flag at fault: the first whose value alone, on the defaults, the core refuses too (the
/// core's limits stay in one place, the core).
fn check_schedule(opts: &Options, render: (u32, u32)) -> Result<(), String> {
    let refused = |o: &Options, size: (u32, u32)| -> Option<String> {
        let c = match options_schedule(o) {
            Ok(c) => c,
            Err(e) => return Some(e),
        };
        rrm_core::schedule::Schedule::new(size.0, size.1, c)
            .err()
            .map(|e| e.to_string())
    };
    let Some(e) = refused(opts, render) else {
        return Ok(());
    };
    let d = Options::default;
    let alone = [
        (
            "--group",
            Options {
                group: opts.group,
                ..d()
            },
        ),
        (
            "--block",
            Options {
                block: opts.block,
                ..d()
            },
        ),
        (
            "--order",
            Options {
                order: opts.order.clone(),
                ..d()
            },
        ),
        (
            "--fovea-deg",
            Options {
                fovea_deg: opts.fovea_deg,
                ..d()
            },
        ),
        (
            "--mode",
            Options {
                mode: opts.mode,
                ..d()
            },
        ),
        (
            "--rates / --saccade-refresh / --saccade-repay",
            Options {
                mode: opts.mode,
                rates: opts.rates,
                saccade_refresh: opts.saccade_refresh,
                saccade_repay: opts.saccade_repay,
                ..d()
            },
        ),
        (
            "--screen-size-m / --viewing-distance-m",
            Options {
                display: opts.display,
                ..d()
            },
        ),
    ];
    let size_flag = if opts.size.is_some() {
        "--size"
    } else {
        "--window"
    };
    let flag = alone
        .iter()
        .find(|(_, o)| refused(o, TEST_SIZE).is_some())
        .map(|(f, _)| *f)
        .or_else(|| refused(&d(), render).map(|_| size_flag));
    Err(match flag {
        Some(f) => format!("{f}: {e}"),
        None => format!("these settings together: {e}"),
    })
}

/// A small render size every schedule setting can be checked at, alone.
const TEST_SIZE: (u32, u32) = (64, 64);

#[cfg(test)]
mod tests {
    use super::*;

    fn opts(f: impl FnOnce(&mut Options)) -> Options {
        let mut o = Options::default();
        f(&mut o);
        o
    }

    #[test]
    fn a_refused_schedule_names_the_flag_at_fault() {
        let at = (640, 360);
        assert_eq!(check_schedule(&Options::default(), at), Ok(()));
        let e = |o: Options, size| check_schedule(&o, size).unwrap_err();
        assert!(e(opts(|o| o.group = (0, 4)), at).starts_with("--group: group must"));
        assert!(e(opts(|o| o.block = (0, 1)), at).starts_with("--block: "));
        assert!(e(opts(|o| o.fovea_deg = f32::NAN), at).starts_with("--fovea-deg: "));
        assert!(e(opts(|o| o.order = "zigzag".into()), at).starts_with("--order: "));
        let repay = e(
            opts(|o| (o.saccade_refresh, o.saccade_repay) = (true, 1.5)),
            at,
        );
        assert!(
            repay.starts_with("--rates / --saccade-refresh / --saccade-repay: ")
                && repay.contains("in [0, 1]"),
            "{repay}"
        );
        // The size alone: more pixels than the schedule's index arithmetic holds.
        assert!(e(opts(|o| o.size = Some((8192, 8192))), (8192, 8192)).starts_with("--size: "));
        assert!(e(Options::default(), (8192, 8192)).starts_with("--window: "));
    }
}
