//! The per-frame log (`--stats-json`): one JSON object per line, written as frames are shown,
//! so what an experiment keeps is what the person saw.

use std::io::Write;
use std::path::Path;

/// One presented frame.
#[derive(Debug, Clone, Default)]
pub struct Record {
    pub frame: u64,
    /// Gaze as used for the frame, image pixels.
    pub gaze: (f32, f32),
    /// Traced foveal rectangle [x0, y0, x1, y1), image pixels.
    pub fovea: Option<[u32; 4]>,
    /// Renderer CPU time (schedule, encode, submit).
    pub cpu_ms: f64,
    /// Sum of the renderer's GPU pass times (timestamps), or its submit-to-done wall time.
    pub gpu_ms: f64,
    /// From the end of the frame's step to the start of the next: the window's paint (the
    /// image's copy, the marks, the panel) and present.
    pub present_ms: f64,
    /// Start of this frame's UI to the start of the next.
    pub frame_ms: f64,
    pub gaze_age_ms: Option<f64>,
    pub gaze_stale: bool,
    pub gaze_drops: u64,
    pub mode: &'static str,
    pub overlays: Vec<&'static str>,
    pub paused: bool,
    /// The image on the window, physical pixels [x, y, width, height].
    pub image: [u32; 4],
    pub rays: u64,
    /// The physics step before this frame (wall time), and its balls on a coarse cut; None
    /// without `--physics`.
    pub physics_ms: Option<f64>,
    pub coarse_bodies: Option<u32>,
    /// How the image reaches the screen: "copy" (copies into the frame buffer and the
    /// surface) or "draw" (a fragment pass: the surface takes no copies).
    pub blit: &'static str,
}

fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else {
        "null".into()
    }
}

impl Record {
    pub fn json(&self) -> String {
        let fovea = match self.fovea {
            Some(f) => format!("[{}, {}, {}, {}]", f[0], f[1], f[2], f[3]),
            None => "null".into(),
        };
        let overlays: Vec<String> = self.overlays.iter().map(|o| format!("\"{o}\"")).collect();
        format!(
            "{{\"frame\": {}, \"gaze\": [{}, {}], \"fovea\": {fovea}, \"cpu_ms\": {}, \
             \"gpu_ms\": {}, \"present_ms\": {}, \"frame_ms\": {}, \"gaze_age_ms\": {}, \
             \"gaze_stale\": {}, \"gaze_drops\": {}, \"mode\": \"{}\", \"overlays\": [{}], \
             \"paused\": {}, \"image\": [{}, {}, {}, {}], \"rays\": {}, \"physics_ms\": {}, \
             \"coarse_bodies\": {}, \"blit\": \"{}\"}}",
            self.frame,
            num(f64::from(self.gaze.0)),
            num(f64::from(self.gaze.1)),
            num(self.cpu_ms),
            num(self.gpu_ms),
            num(self.present_ms),
            num(self.frame_ms),
            self.gaze_age_ms.map_or("null".into(), num),
            self.gaze_stale,
            self.gaze_drops,
            self.mode,
            overlays.join(", "),
            self.paused,
            self.image[0],
            self.image[1],
            self.image[2],
            self.image[3],
            self.rays,
            self.physics_ms.map_or("null".into(), num),
            self.coarse_bodies.map_or("null".into(), |n| n.to_string()),
            self.blit,
        )
    }
}

pub struct StatsLog {
    out: std::io::BufWriter<std::fs::File>,
}

impl StatsLog {
    pub fn create(path: &Path) -> Result<Self, String> {
        let f = std::fs::File::create(path)
            .map_err(|e| format!("cannot write the stats log {}: {e}", path.display()))?;
        Ok(StatsLog {
            out: std::io::BufWriter::new(f),
        })
    }

    /// Appends one record and flushes it, so a reader polling the file sees whole lines.
    pub fn write(&mut self, r: &Record) -> Result<(), String> {
        writeln!(self.out, "{}", r.json())
            .and_then(|_| self.out.flush())
            .map_err(|e| format!("writing the stats log: {e}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_is_one_line_of_json_with_nulls_for_missing_values() {
        let r = Record {
            frame: 3,
            gaze: (1.5, 2.0),
            fovea: Some([0, 1, 2, 3]),
            gpu_ms: f64::NAN,
            mode: "rrm",
            overlays: vec!["fovea"],
            ..Record::default()
        };
        let j = r.json();
        assert!(!j.contains('\n'));
        assert!(j.contains("\"fovea\": [0, 1, 2, 3]"), "{j}");
        assert!(
            j.contains("\"gpu_ms\": null") && j.contains("\"gaze_age_ms\": null"),
            "{j}"
        );
        assert!(j.contains("\"overlays\": [\"fovea\"]"), "{j}");
    }
}
