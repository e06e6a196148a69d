//! A HID eye tracker read through Linux hidraw: the report descriptor from sysfs, input reports
//! from `/dev/hidrawN` on a background thread, parsed by the core (usage page 0x12).

use rrm_core::gaze::hid::Descriptor;
use rrm_core::gaze::{clock_ns, Checks, Config, Feed, Source};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Longest input report read in one go.
const REPORT_MAX: usize = 4096;

pub struct HidrawSource {
    feed: Arc<Feed>,
    closed: Arc<AtomicBool>,
    thread: std::thread::JoinHandle<()>,
}

impl Source for HidrawSource {
    fn feed(&self) -> &Arc<Feed> {
        &self.feed
    }
    fn running(&self) -> bool {
        !self.closed.load(Ordering::Relaxed) && !self.thread.is_finished()
    }
    /// The reader stops delivering at once; its thread ends at the next report (a blocking
    /// hidraw read cannot be woken portably).
    fn close(&mut self) {
        self.closed.store(true, Ordering::Relaxed);
    }
}

fn descriptor_of(dev: &Path) -> Result<Descriptor, String> {
    let name = dev
        .file_name()
        .ok_or_else(|| format!("{} is not a hidraw device", dev.display()))?;
    let sys = Path::new("/sys/class/hidraw")
        .join(name)
        .join("device/report_descriptor");
    let bytes = std::fs::read(&sys)
        .map_err(|e| format!("cannot read the report descriptor {}: {e}", sys.display()))?;
    Descriptor::eye_tracker(&bytes).map_err(|e| format!("{}: {e}", dev.display()))
}

/// The first hidraw device whose descriptor has a Tracking Data report.
fn find() -> Result<(PathBuf, Descriptor), String> {
    let dir = std::fs::read_dir("/sys/class/hidraw")
        .map_err(|_| "no HID devices here (/sys/class/hidraw is missing)".to_string())?;
    let mut names: Vec<_> = dir.flatten().map(|e| e.file_name()).collect();
    names.sort();
    for n in names {
        let dev = Path::new("/dev").join(&n);
        if let Ok(d) = descriptor_of(&dev) {
            return Ok((dev, d));
        }
    }
    Err(
        "no HID eye tracker found (no hidraw device has usage page 0x12 Tracking Data); \
         pass hid:/dev/hidrawN"
            .into(),
    )
}

impl HidrawSource {
    pub fn open(path: Option<&Path>, mut config: Config) -> Result<Self, String> {
        let (dev, desc) = match path {
            Some(p) => (p.to_path_buf(), descriptor_of(p)?),
            None => find()?,
        };
        // HID gaze points are micrometres on the screen.
        let d = config.display;
        let um = (f64::from(d.width_m) * 1e6, f64::from(d.height_m) * 1e6);
        config.mapping.tracker_size = um;
        config.mapping.window_size = um;
        let feed = Arc::new(Feed::new(config, Checks { clock: true }).map_err(|e| e.to_string())?);
        let mut file = std::fs::File::open(&dev).map_err(|e| {
            format!(
                "cannot open {}: {e} (is it readable by you?)",
                dev.display()
            )
        })?;
        let (f, stop) = (feed.clone(), Arc::new(AtomicBool::new(false)));
        let closed = stop.clone();
        // The thread blocks in read(); after close() it ends at the next report, and holds
        // nothing but the file and the feed.
        let thread = std::thread::Builder::new()
            .name("rrm-gaze-hidraw".into())
            .spawn(move || {
                let mut buf = vec![0u8; REPORT_MAX];
                while let Ok(n) = file.read(&mut buf) {
                    if n == 0 || stop.load(Ordering::Relaxed) {
                        break;
                    }
                    f.ingest(desc.parse_sample(&buf[..n]), clock_ns());
                }
            })
            .map_err(|e| format!("cannot start the HID thread: {e}"))?;
        Ok(HidrawSource {
            feed,
            closed,
            thread,
        })
    }
}
