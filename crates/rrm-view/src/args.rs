//! The command line of `rrm-view` (and `rrm view`, which passes its arguments through).

use crate::physics::PhysicsMode;
use rrm_core::scene::{self, registry};
use rrm_core::schedule::{Display, Rates, RefreshOrder, ScheduleConfig};
use std::fmt;
use std::path::PathBuf;

/// `--help`'s text, generated from the core's registry of scenes, modes and defaults and this
/// file's own (`{USAGE}` formats it).
pub const USAGE: Usage = Usage;

pub struct Usage;

/// Where an option's description starts, and how wide the text is.
const HELP_COLUMN: usize = 26;
const HELP_WIDTH: usize = 96;

/// One option: its flag, then its description wrapped at HELP_WIDTH under HELP_COLUMN.
fn option(f: &mut fmt::Formatter<'_>, flag: &str, text: &str) -> fmt::Result {
    let mut line = format!("  {flag:<w$}", w = HELP_COLUMN - 2);
    if line.len() > HELP_COLUMN {
        writeln!(f, "{}", line.trim_end())?;
        line = " ".repeat(HELP_COLUMN);
    }
    let mut empty = true;
    for word in text.split(' ') {
        if !empty && line.len() + 1 + word.len() > HELP_WIDTH {
            writeln!(f, "{line}")?;
            line = " ".repeat(HELP_COLUMN);
            empty = true;
        }
        if !empty {
            line.push(' ');
        }
        line.push_str(word);
        empty = false;
    }
    writeln!(f, "{line}")
}

/// "a (default), b, c" with the default marked.
fn choices<'a>(names: impl IntoIterator<Item = &'a str>, default: &str) -> String {
    names
        .into_iter()
        .map(|n| {
            if n == default {
                format!("{n} (default)")
            } else {
                n.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

impl fmt::Display for Usage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let o = Options::default();
        let pair = |(a, b): (u32, u32)| format!("{a}x{b}");
        writeln!(f, "usage: rrm-view [options]")?;
        let scenes: Vec<String> = registry::SCENES
            .iter()
            .map(|s| {
                let d = if s.name == o.scene {
                    ", the default"
                } else {
                    ""
                };
                format!("{} ({}{d})", s.name, s.about)
            })
            .collect();
        option(
            f,
            "--scene NAME|FILE",
            &format!(
                "{}, an OBJ mesh file, or a .{} file (Python: open(f, 'wb').write(scene.to_bytes()))",
                scenes.join(", "),
                scene::FILE_EXTENSION
            ),
        )?;
        let rain: Vec<&str> = registry::SCENES
            .iter()
            .filter(|s| s.rain)
            .map(|s| s.name)
            .collect();
        option(
            f,
            "--physics MODE",
            &format!(
                "off, exact or perceptual (coarse collisions outside the fovea): the scene's \
                 spheres fall onto its mesh (default: perceptual for {}, off otherwise)",
                rain.join(", ")
            ),
        )?;
        option(
            f,
            "--depth D",
            "secondary ray levels (default: the scene's)",
        )?;
        option(
            f,
            "--gaze SPEC",
            &format!(
                "{}, udp:PORT, smi:PORT, hid[:PATH], replay:FILE[@SPEED], synthetic[:SEED]",
                choices(["mouse"], &o.gaze)
            ),
        )?;
        option(
            f,
            "--tracker-size WxH",
            "the tracker's screen in its pixels (default: the render size)",
        )?;
        option(
            f,
            "--size WxH",
            &format!(
                "fixed render size, shown 1:1 and letterboxed (default: follow the window with \
                 the mouse, {} with a tracker)",
                pair(TRACKER_RENDER_SIZE)
            ),
        )?;
        option(
            f,
            "--window WxH",
            &format!(
                "initial window size in physical pixels (default {})",
                pair(DEFAULT_WINDOW)
            ),
        )?;
        option(
            f,
            "--group GWxGH",
            &format!("cycle group (default {})", pair(o.group)),
        )?;
        option(
            f,
            "--block BWxBH",
            &format!("pixel block (default {})", pair(o.block)),
        )?;
        option(f, "--order NAME", &choices(RefreshOrder::NAMES, &o.order))?;
        option(
            f,
            "--fovea-deg DEG",
            &format!("foveal radius (default {})", o.fovea_deg),
        )?;
        let modes: Vec<String> = ViewMode::ALL
            .iter()
            .map(|m| {
                let d = if *m == o.mode { ", the default" } else { "" };
                format!("{} ({}{d})", m.name(), m.about())
            })
            .collect();
        option(f, "--mode MODE", &modes.join(", "))?;
        option(
            f,
            "--rates NAME",
            &format!(
                "{}: the periphery's refresh periods, one N or graded by eccentricity at the same \
                 ray budget (RRM modes)",
                choices(Rates::NAMES, o.rates.name())
            ),
        )?;
        option(
            f,
            "--saccade-refresh",
            "the frame a saccade lands on (as the gaze source reports it) also refreshes the \
             periphery, one whole cycle (RRM modes)",
        )?;
        option(
            f,
            "--saccade-repay R",
            "with --saccade-refresh: the regular refresh then pauses for this share (0 to 1, \
             default 0) of the frames the landing brought forward; 1 traces no more rays than \
             plain RRM",
        )?;
        option(
            f,
            "--screen-size-m WxH",
            &format!(
                "physical screen size in metres (default {:.4}x{:.4})",
                o.display.width_m, o.display.height_m
            ),
        )?;
        option(
            f,
            "--viewing-distance-m D",
            &format!("eye to screen in metres (default {})", o.display.distance_m),
        )?;
        option(
            f,
            "--overlays LIST",
            &format!(
                "comma-separated: {}, none (default {})",
                Overlays::NAMES.join(", "),
                o.overlays.names().join(",")
            ),
        )?;
        option(f, "--present MODE", "vsync (default) or immediate")?;
        option(
            f,
            "--device SEL",
            &format!(
                "{}, cpu, or part of an adapter name",
                choices(["auto"], &o.device)
            ),
        )?;
        option(f, "--frames N", "exit after N presented frames")?;
        option(
            f,
            "--seconds S",
            "exit after S seconds from the first frame",
        )?;
        option(
            f,
            "--screenshot PATH",
            "write the last presented window contents as PNG (with --frames, at the end)",
        )?;
        option(
            f,
            "--stats-json PATH",
            "one JSON record per frame (JSON lines)",
        )?;
        option(
            f,
            "--summary-json PATH",
            "at the end, one JSON object: frames, seconds, the gaze source's counts (received, \
             accepted, dropped by reason), exit status and error",
        )?;
        option(
            f,
            "--bench-live PATH",
            "measure the live loop, then exit: the window and step() alone for full, rrm, \
             reproject and degraded, the gaze at the image centre; JSON to PATH (rrm bench \
             --live prints the table)",
        )?;
        option(
            f,
            "--lose-device-after N",
            "for tests: lose the GPU device after N frames, as a driver reset would",
        )?;
        option(f, "--help", "this text")?;
        writeln!(
            f,
            "keys: Space pause, N single step, F full refresh, O overlays, 1-4 each overlay, \
             S screenshot,"
        )?;
        writeln!(f, "      F11 fullscreen, Esc quit")?;
        writeln!(
            f,
            "exit status: 0 closed, 1 a run that failed, 2 a bad configuration (before any \
             window opens),"
        )?;
        write!(f, "      3 no display or Vulkan driver, or the device lost")
    }
}

/// The render size when a tracker drives the gaze and no --size is given: a tracker's
/// calibration is in fixed pixels, so the render does not follow the window.
pub const TRACKER_RENDER_SIZE: (u32, u32) = (1280, 720);
/// The window's first size when none is asked for.
pub const DEFAULT_WINDOW: (u32, u32) = (1280, 800);

/// `--mode`: the core's presets (RRM, reprojection, adaptive refresh, full refresh, the
/// degraded baseline).
pub use rrm_core::schedule::Preset as ViewMode;

/// Which overlays are drawn; each has a key and a checkbox.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Overlays {
    pub fovea: bool,
    pub cursor: bool,
    pub age: bool,
    pub phase: bool,
    /// O hides and shows all of them at once.
    pub shown: bool,
}

impl Overlays {
    /// The overlays, in key order (1-4).
    pub const NAMES: [&str; 4] = ["fovea", "cursor", "age", "phase"];

    pub fn parse(s: &str) -> Result<Self, String> {
        let mut o = Overlays {
            fovea: false,
            cursor: false,
            age: false,
            phase: false,
            shown: true,
        };
        for part in s.split(',').filter(|p| !p.is_empty()) {
            match part {
                "fovea" => o.fovea = true,
                "cursor" => o.cursor = true,
                "age" => o.age = true,
                "phase" => o.phase = true,
                "none" => {}
                _ => {
                    return Err(format!(
                        "unknown overlay '{part}'; use {} or none",
                        Overlays::NAMES.join(", ")
                    ))
                }
            }
        }
        Ok(o)
    }

    pub fn names(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        if self.shown {
            let on = [self.fovea, self.cursor, self.age, self.phase];
            for (on, n) in on.into_iter().zip(Overlays::NAMES) {
                if on {
                    v.push(n);
                }
            }
        }
        v
    }
}

#[derive(Debug, Clone)]
pub struct Options {
    pub scene: String,
    pub depth: Option<u32>,
    /// None: the scene's default (`crate::physics::default_mode`).
    pub physics: Option<PhysicsMode>,
    pub gaze: String,
    pub tracker_size: Option<(u32, u32)>,
    pub size: Option<(u32, u32)>,
    pub window: Option<(u32, u32)>,
    pub group: (u32, u32),
    pub block: (u32, u32),
    pub order: String,
    pub fovea_deg: f32,
    pub mode: ViewMode,
    pub rates: Rates,
    pub saccade_refresh: bool,
    pub saccade_repay: f32,
    pub display: Display,
    pub overlays: Overlays,
    pub immediate: bool,
    pub device: String,
    pub frames: Option<u64>,
    pub seconds: Option<f64>,
    pub screenshot: Option<PathBuf>,
    pub stats_json: Option<PathBuf>,
    pub summary_json: Option<PathBuf>,
    pub bench_live: Option<PathBuf>,
    /// For tests: lose the GPU device after this many frames, as a driver reset would.
    pub lose_device_after: Option<u64>,
}

impl Default for Options {
    /// The core's defaults (registry::WHITTED, ScheduleConfig::default(), Display::DEFAULT) and
    /// the viewer's own.
    fn default() -> Self {
        let c = ScheduleConfig::default();
        Options {
            scene: registry::WHITTED.name.into(),
            depth: None,
            physics: None,
            gaze: "mouse".into(),
            tracker_size: None,
            size: None,
            window: None,
            group: c.group,
            block: c.block,
            order: c.order.name().into(),
            fovea_deg: c.fovea_deg,
            mode: ViewMode::of(&c),
            rates: c.rates,
            saccade_refresh: c.saccade_refresh,
            saccade_repay: c.saccade_repay,
            display: c.display,
            overlays: Overlays::parse("fovea,cursor").expect("valid"),
            immediate: false,
            device: "auto".into(),
            frames: None,
            seconds: None,
            screenshot: None,
            stats_json: None,
            summary_json: None,
            bench_live: None,
            lose_device_after: None,
        }
    }
}

fn pair<T: std::str::FromStr>(flag: &str, v: &str) -> Result<(T, T), String> {
    let bad = || format!("{flag} expects AxB (for example 1280x720), got '{v}'");
    let (a, b) = v.split_once(['x', 'X']).ok_or_else(bad)?;
    Ok((
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    ))
}

fn size(flag: &str, v: &str) -> Result<(u32, u32), String> {
    let (w, h): (u32, u32) = pair(flag, v)?;
    if w == 0 || h == 0 || w > 8192 || h > 8192 {
        return Err(format!(
            "{flag} must be within 1..=8192 on each side, got '{v}'"
        ));
    }
    Ok((w, h))
}

fn number<T: std::str::FromStr>(flag: &str, v: &str) -> Result<T, String> {
    v.parse()
        .map_err(|_| format!("{flag} expects a number, got '{v}'"))
}

/// Parses the arguments after the program name. `Ok(None)` means --help was asked for.
pub fn parse(args: &[String]) -> Result<Option<Options>, String> {
    let mut o = Options::default();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        if flag == "--help" || flag == "-h" {
            return Ok(None);
        }
        let (flag, inline) = match flag.split_once('=') {
            Some((f, v)) if f.starts_with("--") => (f, Some(v.to_string())),
            _ => (flag.as_str(), None),
        };
        let mut value = || {
            inline
                .clone()
                .or_else(|| it.next().cloned())
                .ok_or_else(|| format!("{flag} needs a value"))
        };
        match flag {
            "--scene" => o.scene = value()?,
            "--depth" => o.depth = Some(number(flag, &value()?)?),
            "--physics" => o.physics = Some(PhysicsMode::parse(&value()?)?),
            "--gaze" => o.gaze = value()?,
            "--tracker-size" => o.tracker_size = Some(size(flag, &value()?)?),
            "--size" => o.size = Some(size(flag, &value()?)?),
            "--window" => o.window = Some(size(flag, &value()?)?),
            "--group" => o.group = pair(flag, &value()?)?,
            "--block" => o.block = pair(flag, &value()?)?,
            "--order" => o.order = value()?,
            "--fovea-deg" => o.fovea_deg = number(flag, &value()?)?,
            "--mode" => o.mode = ViewMode::parse(&value()?).map_err(|e| e.to_string())?,
            "--rates" => o.rates = Rates::parse(&value()?).map_err(|e| format!("--rates: {e}"))?,
            "--saccade-refresh" => o.saccade_refresh = true,
            "--saccade-repay" => o.saccade_repay = number(flag, &value()?)?,
            "--screen-size-m" => {
                let (w, h) = pair::<f32>(flag, &value()?)?;
                (o.display.width_m, o.display.height_m) = (w, h);
            }
            "--viewing-distance-m" => o.display.distance_m = number(flag, &value()?)?,
            "--overlays" => o.overlays = Overlays::parse(&value()?)?,
            "--present" => {
                o.immediate = match value()?.as_str() {
                    "vsync" => false,
                    "immediate" => true,
                    v => return Err(format!("--present is vsync or immediate, got '{v}'")),
                }
            }
            "--device" => o.device = value()?,
            "--frames" => {
                let n: u64 = number(flag, &value()?)?;
                if n == 0 {
                    return Err("--frames must be at least 1".into());
                }
                o.frames = Some(n);
            }
            "--seconds" => {
                let s: f64 = number(flag, &value()?)?;
                if !(s > 0.0 && s.is_finite()) {
                    return Err(format!("--seconds must be a positive number, got {s}"));
                }
                o.seconds = Some(s);
            }
            "--screenshot" => o.screenshot = Some(value()?.into()),
            "--stats-json" => o.stats_json = Some(value()?.into()),
            "--summary-json" => o.summary_json = Some(value()?.into()),
            "--bench-live" => o.bench_live = Some(value()?.into()),
            "--lose-device-after" => o.lose_device_after = Some(number(flag, &value()?)?),
            _ => return Err(format!("unknown option '{flag}' (see --help)")),
        }
    }
    o.display
        .validate()
        .map_err(|e| format!("--screen-size-m / --viewing-distance-m: {e}"))?;
    if o.saccade_repay > 0.0 && !o.saccade_refresh {
        return Err("--saccade-repay repays the saccade refresh: add --saccade-refresh".into());
    }
    let graded = o.rates != Rates::Uniform || o.saccade_refresh;
    if graded && matches!(o.mode, ViewMode::Full | ViewMode::Degraded) {
        return Err(format!(
            "--rates / --saccade-refresh apply to the RRM modes (rrm, reproject, adaptive), not \
             --mode {}",
            o.mode.name()
        ));
    }
    Ok(Some(o))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(a: &[&str]) -> Result<Option<Options>, String> {
        parse(&a.iter().map(|s| s.to_string()).collect::<Vec<_>>())
    }

    #[test]
    fn flags_take_values_inline_or_next() {
        let o = p(&["--size=320x240", "--group", "4x3", "--frames", "5"])
            .unwrap()
            .unwrap();
        assert_eq!(
            (o.size, o.group, o.frames),
            (Some((320, 240)), (4, 3), Some(5))
        );
    }

    #[test]
    fn bad_input_is_an_error_naming_the_flag() {
        assert!(p(&["--size", "320"]).unwrap_err().contains("--size"));
        assert!(p(&["--frames", "0"]).unwrap_err().contains("--frames"));
        for bad in ["0", "-1", "nan", "inf", "soon"] {
            assert!(
                p(&["--seconds", bad]).unwrap_err().contains("--seconds"),
                "{bad}"
            );
        }
        assert_eq!(
            p(&["--seconds", "2.5"]).unwrap().unwrap().seconds,
            Some(2.5)
        );
        assert!(p(&["--mode", "fast"]).unwrap_err().contains("fast"));
        assert!(p(&["--rates", "steep"])
            .unwrap_err()
            .contains("eccentricity"));
        let o = p(&["--rates", "eccentricity", "--saccade-refresh"])
            .unwrap()
            .unwrap();
        assert_eq!(o.rates, Rates::Eccentricity);
        assert!(o.saccade_refresh);
        assert_eq!(o.saccade_repay, 0.0, "the core's default");
        let o = p(&["--saccade-refresh", "--saccade-repay=0.5"])
            .unwrap()
            .unwrap();
        assert_eq!(o.saccade_repay, 0.5);
        assert!(p(&["--saccade-repay", "1"])
            .unwrap_err()
            .contains("add --saccade-refresh"));
        let e = p(&["--mode", "degraded", "--saccade-refresh"]).unwrap_err();
        assert!(e.contains("RRM modes"), "{e}");
        assert!(p(&["--bogus"]).unwrap_err().contains("--bogus"));
        assert!(p(&["--depth"]).unwrap_err().contains("needs a value"));
        assert!(p(&["--viewing-distance-m", "-1"]).is_err());
        assert!(p(&["--overlays", "fovea,glow"])
            .unwrap_err()
            .contains("glow"));
    }

    #[test]
    fn help_is_not_an_error() {
        assert!(p(&["--help"]).unwrap().is_none());
    }

    #[test]
    fn the_usage_text_shows_the_cores_names_and_defaults() {
        let u = USAGE.to_string();
        let c = ScheduleConfig::default();
        for s in registry::SCENES {
            assert!(u.contains(s.name), "{}: {u}", s.name);
        }
        for m in ViewMode::ALL {
            assert!(u.contains(m.name()), "{}: {u}", m.name());
        }
        let (gw, gh) = c.group;
        assert!(
            u.contains(&format!("cycle group (default {gw}x{gh})")),
            "{u}"
        );
        assert!(u.contains(&format!("{} (default)", c.order.name())), "{u}");
        assert!(
            u.contains("(default 0.5313x0.2989)") && u.contains("(default 0.6)"),
            "{u}"
        );
        assert!(u.contains("whitted (the Whitted scene"), "{u}");
        for line in u.lines() {
            assert!(line.len() <= HELP_WIDTH, "too long: '{line}'");
            assert_eq!(line, line.trim_end(), "trailing blanks: '{line}'");
        }
        // Every flag the parser takes is in the text, and no other.
        let flags: Vec<&str> = u
            .lines()
            .filter_map(|l| l.trim_start().strip_prefix("--"))
            .map(|l| l.split([' ', '=']).next().unwrap_or(""))
            .collect();
        for f in &flags {
            let flag = format!("--{f}");
            let err = p(&[flag.as_str()]);
            assert!(
                !matches!(&err, Err(e) if e.contains("unknown option")),
                "{flag}: {err:?}"
            );
        }
        assert_eq!(flags.len(), 28, "{flags:?}");
    }
}
