//! Where the viewer's gaze comes from: the pointer, or a tracker through one of the core's
//! sources. Every kind ends in a core `Feed`, attached to the renderer, so filtering,
//! staleness and the drop counts are the same as in Python.

use rrm_core::gaze::{
    clock_ns, recorded, synthetic, Config, Feed, FilterConfig, Format, Mapping, PushSource,
    ReplaySource, Screen, Source, UdpSource,
};
use rrm_core::schedule::Display;
use std::net::{Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::sync::Arc;

/// A parsed `--gaze` value.
#[derive(Debug, Clone, PartialEq)]
pub enum GazeSpec {
    Mouse,
    Udp(u16),
    Smi(u16),
    Hid(Option<PathBuf>),
    Replay(PathBuf, f64),
    Synthetic(u64),
}

/// Rate and length of the synthetic trace, looped.
const SYNTHETIC_HZ: f64 = 250.0;
const SYNTHETIC_S: f64 = 60.0;

impl GazeSpec {
    pub fn parse(s: &str) -> Result<Self, String> {
        let (kind, arg) = match s.split_once(':') {
            Some((k, a)) => (k, Some(a)),
            None => (s, None),
        };
        let port = |a: Option<&str>| -> Result<u16, String> {
            a.and_then(|p| p.parse().ok())
                .ok_or_else(|| format!("--gaze {kind}:PORT needs a port in 0..=65535, got '{s}'"))
        };
        match kind {
            "mouse" if arg.is_none() => Ok(GazeSpec::Mouse),
            "udp" => Ok(GazeSpec::Udp(port(arg)?)),
            "smi" => Ok(GazeSpec::Smi(port(arg)?)),
            "hid" => Ok(GazeSpec::Hid(arg.map(PathBuf::from))),
            "replay" => {
                let a = arg
                    .filter(|a| !a.is_empty())
                    .ok_or_else(|| "--gaze replay:FILE[@SPEED] needs a gaze file (CSV, EyeLink ASC, Pupil export)".to_string())?;
                let (path, speed) = match a.rsplit_once('@') {
                    Some((p, sp)) => (
                        p,
                        sp.parse()
                            .map_err(|_| format!("replay speed must be a number, got '{sp}'"))?,
                    ),
                    None => (a, 1.0),
                };
                Ok(GazeSpec::Replay(path.into(), speed))
            }
            "synthetic" => Ok(GazeSpec::Synthetic(match arg {
                None => 0,
                Some(a) => a
                    .parse()
                    .map_err(|_| format!("synthetic:SEED needs an integer seed, got '{a}'"))?,
            })),
            _ => Err(format!(
                "unknown gaze source '{s}'; use mouse, udp:PORT, smi:PORT, hid[:PATH], \
                 replay:FILE[@SPEED] or synthetic[:SEED]"
            )),
        }
    }

    pub fn is_mouse(&self) -> bool {
        matches!(self, GazeSpec::Mouse)
    }
}

/// A running source: its feed, and whatever keeps its receiver alive.
pub struct GazeInput {
    pub feed: Arc<Feed>,
    pub name: String,
    /// The receiver; dropping it stops its thread.
    source: Option<Box<dyn Source>>,
    /// The pointer's source, which the app pushes into.
    mouse: Option<Arc<PushSource>>,
}

fn config(mapping: Mapping, display: Display, filter: FilterConfig) -> Config {
    Config {
        mapping,
        display,
        filter,
        ..Config::default()
    }
}

/// Tracker pixels to render pixels: the tracker's screen is the image (the window shows it
/// 1:1), scaled when the tracker reports in another resolution.
fn tracker_mapping(tracker: (u32, u32), render: (u32, u32)) -> Mapping {
    let t = (f64::from(tracker.0), f64::from(tracker.1));
    Mapping {
        tracker_size: t,
        window_offset: (0.0, 0.0),
        window_size: t,
        render_size: (f64::from(render.0), f64::from(render.1)),
    }
}

impl GazeInput {
    /// The pointer as a gaze source: the app pushes its position every frame. Unfiltered,
    /// since a pointer has no tracker noise.
    pub fn mouse(render: (u32, u32), display: Display) -> Result<Self, String> {
        let filter = FilterConfig {
            enabled: false,
            ..FilterConfig::default()
        };
        let cfg = config(tracker_mapping(render, render), display, filter);
        let push = Arc::new(PushSource::new(cfg, None, true).map_err(|e| e.to_string())?);
        Ok(GazeInput {
            feed: push.feed().clone(),
            name: "mouse".into(),
            source: None,
            mouse: Some(push),
        })
    }

    pub fn start(
        spec: &GazeSpec,
        tracker: (u32, u32),
        render: (u32, u32),
        display: Display,
    ) -> Result<Self, String> {
        let cfg = config(
            tracker_mapping(tracker, render),
            display,
            FilterConfig::default(),
        );
        let mut name = describe(spec);
        let keep: Box<dyn Source> = match spec {
            GazeSpec::Mouse => return GazeInput::mouse(render, display),
            GazeSpec::Udp(p) | GazeSpec::Smi(p) => {
                let fmt = if matches!(spec, GazeSpec::Udp(_)) {
                    Format::Native
                } else {
                    Format::Smi
                };
                let bind = SocketAddr::new(Ipv4Addr::UNSPECIFIED.into(), *p);
                let src = UdpSource::start(bind, fmt, None, cfg).map_err(|e| e.to_string())?;
                // Port 0 picks a free port: say which one.
                name = format!("{}:{}", fmt.name(), src.local_addr().port());
                Box::new(src)
            }
            GazeSpec::Replay(path, speed) => {
                // Any recorded format (CSV, EyeLink ASC, Pupil Player's exports), detected.
                let rec = recorded::load(path, None, recorded::MIN_CONFIDENCE)
                    .map_err(|e| e.to_string())?;
                Box::new(
                    ReplaySource::start(rec.trace, *speed, false, cfg)
                        .map_err(|e| e.to_string())?,
                )
            }
            GazeSpec::Synthetic(seed) => {
                let t = (f64::from(tracker.0), f64::from(tracker.1));
                let screen = Screen::new(t, display).map_err(|e| e.to_string())?;
                let params = synthetic::Params::default();
                let (trace, _) =
                    synthetic::generate(&screen, SYNTHETIC_S, SYNTHETIC_HZ, &params, *seed)
                        .map_err(|e| e.to_string())?;
                Box::new(ReplaySource::start(trace, 1.0, true, cfg).map_err(|e| e.to_string())?)
            }
            GazeSpec::Hid(path) => {
                Box::new(crate::hidraw::HidrawSource::open(path.as_deref(), cfg)?)
            }
        };
        Ok(GazeInput {
            feed: keep.feed().clone(),
            name,
            source: Some(keep),
            mouse: None,
        })
    }

    /// With the mouse, one sample at the pointer (render pixels), stamped now.
    pub fn push_pointer(&self, x: f64, y: f64) {
        if let Some(p) = &self.mouse {
            p.push(clock_ns() / 1000, x, y, true, None, false);
        }
    }

    pub fn is_mouse(&self) -> bool {
        self.mouse.is_some()
    }

    /// The source's own counters beside the feed's (a UDP source's socket errors).
    pub fn counters(&self) -> Vec<(&'static str, u64)> {
        self.source.as_ref().map_or_else(Vec::new, |k| k.counters())
    }
}

fn describe(spec: &GazeSpec) -> String {
    match spec {
        GazeSpec::Mouse => "mouse".into(),
        GazeSpec::Udp(p) => format!("udp:{p}"),
        GazeSpec::Smi(p) => format!("smi:{p}"),
        GazeSpec::Hid(p) => match p {
            Some(p) => format!("hid:{}", p.display()),
            None => "hid".into(),
        },
        GazeSpec::Replay(p, s) => format!("replay:{}@{s}", p.display()),
        GazeSpec::Synthetic(s) => format!("synthetic:{s}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn specs_parse_and_bad_ones_say_what_is_allowed() {
        assert_eq!(GazeSpec::parse("mouse").unwrap(), GazeSpec::Mouse);
        assert_eq!(GazeSpec::parse("udp:5555").unwrap(), GazeSpec::Udp(5555));
        assert_eq!(GazeSpec::parse("smi:4444").unwrap(), GazeSpec::Smi(4444));
        assert_eq!(GazeSpec::parse("hid").unwrap(), GazeSpec::Hid(None));
        assert_eq!(
            GazeSpec::parse("replay:a.csv@2.5").unwrap(),
            GazeSpec::Replay("a.csv".into(), 2.5)
        );
        assert_eq!(
            GazeSpec::parse("synthetic:7").unwrap(),
            GazeSpec::Synthetic(7)
        );
        assert!(GazeSpec::parse("udp:99999").unwrap_err().contains("port"));
        assert!(GazeSpec::parse("tobii")
            .unwrap_err()
            .contains("unknown gaze source"));
        assert!(GazeSpec::parse("replay:").is_err());
    }

    #[test]
    fn a_port_in_use_is_a_clear_error() {
        let held = std::net::UdpSocket::bind("0.0.0.0:0").unwrap();
        let port = held.local_addr().unwrap().port();
        let e = GazeInput::start(&GazeSpec::Udp(port), (64, 64), (64, 64), Display::default())
            .err()
            .unwrap();
        assert!(e.contains("cannot bind"), "{e}");
    }
}
