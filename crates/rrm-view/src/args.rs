//! The command line of `rrm-view` (and `rrm view`, which passes its arguments through).

use crate::physics::PhysicsMode;
use rrm_core::schedule::Display;
use std::path::PathBuf;

pub const USAGE: &str = "\
usage: rrm-view [options]
  --scene NAME|FILE       whitted (default), bunny, bunny-mirror, bunny-rain (50 balls falling
                          on the bunny), an OBJ mesh file, or a .rrmscene file (Python:
                          open(f, 'wb').write(scene.to_bytes()))
  --physics MODE          off, exact or perceptual (coarse collisions outside the fovea): the
                          scene's spheres fall onto its mesh (default: perceptual for
                          bunny-rain, off otherwise)
  --depth D               secondary ray levels (default: the scene's)
  --gaze SPEC             mouse (default), udp:PORT, smi:PORT, hid[:PATH], replay:CSV[@SPEED],
                          synthetic[:SEED]
  --tracker-size WxH      the tracker's screen in its pixels (default: the render size)
  --size WxH              fixed render size, shown 1:1 and letterboxed (default: follow the
                          window with the mouse, 1280x720 with a tracker)
  --window WxH            initial window size in physical pixels
  --group GWxGH           cycle group (default 3x4)
  --block BWxBH           pixel block (default 2x2)
  --order NAME            horizontal, serpentine (default), scattered
  --fovea-deg DEG         foveal radius (default 5)
  --mode MODE             rrm (default), reproject (RRM with reprojection), adaptive (and
                          adaptive refresh), full, degraded
  --screen-size-m WxH     physical screen size in metres (default 0.5313x0.2989)
  --viewing-distance-m D  eye to screen in metres (default 0.6)
  --overlays LIST         comma-separated: fovea, cursor, age, phase, none (default fovea,cursor)
  --present MODE          vsync (default) or immediate
  --device SEL            auto (default), cpu, or part of an adapter name
  --frames N              exit after N presented frames
  --screenshot PATH       write the last presented window contents as PNG (with --frames, at the end)
  --stats-json PATH       one JSON record per frame (JSON lines)
  --bench-live PATH       measure the live loop, then exit: the window and step() alone for
                          full, rrm, reproject and degraded, the gaze at the image centre; JSON
                          to PATH (rrm bench --live prints the table)
  --help                  this text
keys: Space pause, N single step, F full refresh, O overlays, 1-4 each overlay, S screenshot,
      F11 fullscreen, Esc quit";

/// The render size when a tracker drives the gaze and no --size is given: a tracker's
/// calibration is in fixed pixels, so the render does not follow the window.
pub const TRACKER_RENDER_SIZE: (u32, u32) = (1280, 720);
/// The window's first size when none is asked for.
pub const DEFAULT_WINDOW: (u32, u32) = (1280, 800);

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewMode {
    Rrm,
    /// RRM with the stale pixels reprojected, and with adaptive refresh on top.
    Reproject,
    Adaptive,
    Full,
    Degraded,
}

impl ViewMode {
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "rrm" => Ok(ViewMode::Rrm),
            "reproject" => Ok(ViewMode::Reproject),
            "adaptive" => Ok(ViewMode::Adaptive),
            "full" => Ok(ViewMode::Full),
            "degraded" => Ok(ViewMode::Degraded),
            _ => Err(format!(
                "unknown mode '{s}'; use 'rrm', 'reproject', 'adaptive', 'full' or 'degraded'"
            )),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            ViewMode::Rrm => "rrm",
            ViewMode::Reproject => "reproject",
            ViewMode::Adaptive => "adaptive",
            ViewMode::Full => "full",
            ViewMode::Degraded => "degraded",
        }
    }
}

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
                        "unknown overlay '{part}'; use fovea, cursor, age, phase or none"
                    ))
                }
            }
        }
        Ok(o)
    }

    pub fn names(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        if self.shown {
            for (on, n) in [
                (self.fovea, "fovea"),
                (self.cursor, "cursor"),
                (self.age, "age"),
                (self.phase, "phase"),
            ] {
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
    pub display: Display,
    pub overlays: Overlays,
    pub immediate: bool,
    pub device: String,
    pub frames: Option<u64>,
    pub screenshot: Option<PathBuf>,
    pub stats_json: Option<PathBuf>,
    pub bench_live: Option<PathBuf>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            scene: "whitted".into(),
            depth: None,
            physics: None,
            gaze: "mouse".into(),
            tracker_size: None,
            size: None,
            window: None,
            group: (3, 4),
            block: (2, 2),
            order: "serpentine".into(),
            fovea_deg: 5.0,
            mode: ViewMode::Rrm,
            display: Display::default(),
            overlays: Overlays::parse("fovea,cursor").expect("valid"),
            immediate: false,
            device: "auto".into(),
            frames: None,
            screenshot: None,
            stats_json: None,
            bench_live: None,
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
            "--mode" => o.mode = ViewMode::parse(&value()?)?,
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
            "--screenshot" => o.screenshot = Some(value()?.into()),
            "--stats-json" => o.stats_json = Some(value()?.into()),
            "--bench-live" => o.bench_live = Some(value()?.into()),
            _ => return Err(format!("unknown option '{flag}' (see --help)")),
        }
    }
    o.display
        .validate()
        .map_err(|e| format!("display geometry: {e}"))?;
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
        assert!(p(&["--mode", "fast"]).unwrap_err().contains("fast"));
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
}
