//! A frame as data: the list of compute passes a configuration runs, built once when the
//! configuration changes. `Renderer` encodes a frame by walking it, and `stats()` names its GPU
//! times from it.

use crate::gpu::shaders::Pass;
use crate::schedule::Mode;

/// How a pass's workgroup count is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dispatch {
    /// One invocation per scheduled work unit (`Schedule::invocations`).
    Units,
    /// One invocation per degraded cell (gw x gh pixels) of the whole image.
    Cells,
    /// Sized on the GPU by the previous level, which counted the rays it queued.
    Indirect,
    /// One invocation per REPROJECT_SPAN pixels of the whole image.
    Spans,
    /// The scheduled units, then the holes reprojection left: sized on the GPU by the gather.
    UnitsAndHoles,
}

/// How reprojection's scatter finds each pixel's nearest source.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scatter {
    /// One pass: depth and source packed in one 64-bit atomic max (`Gpu::int64_atomics`).
    Atomic64,
    /// Two passes: the nearest depth, then the sources at that depth claim the pixel.
    TwoPass,
}

impl Scatter {
    pub fn name(self) -> &'static str {
        match self {
            Scatter::Atomic64 => "atomic64",
            Scatter::TwoPass => "two-pass",
        }
    }
}

/// One pass of a frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PassSpec {
    /// The pass's label in debuggers and its name in `stats().gpu_ms`.
    pub label: String,
    pub pass: Pass,
    pub dispatch: Dispatch,
    /// The secondary level the pass reads (it selects the queue bind group); 0 otherwise.
    pub level: u32,
}

fn spec(label: &str, pass: Pass, dispatch: Dispatch, level: u32) -> PassSpec {
    PassSpec {
        label: label.into(),
        pass,
        dispatch,
        level,
    }
}

/// The passes of one frame, in order; a pass's timestamp slot is its index. With `reproject`
/// the stale pixels move first (scattered as it says) and the primary and resolve passes also
/// take the holes. The degraded baseline's upsample is not one of them: it runs where the image
/// is wanted (`shown_passes`, `Renderer::compose`), as a compositor would fold it into the draw.
pub fn frame_passes(depth: u32, reproject: Option<Scatter>) -> Vec<PassSpec> {
    let mut v = Vec::new();
    let spans = |pass: Pass| spec(pass.name(), pass, Dispatch::Spans, 0);
    let units = match reproject {
        None => Dispatch::Units,
        Some(scatter) => {
            match scatter {
                Scatter::Atomic64 => v.push(spans(Pass::ReprojectScatter)),
                Scatter::TwoPass => {
                    v.push(spans(Pass::ReprojectDepth));
                    v.push(spans(Pass::ReprojectClaim));
                }
            }
            v.push(spans(Pass::ReprojectGather));
            Dispatch::UnitsAndHoles
        }
    };
    v.push(spec("primary", Pass::Primary, units, 0));
    if depth > 0 {
        for level in 1..=depth {
            let label = format!("secondary{level}");
            v.push(spec(&label, Pass::Secondary, Dispatch::Indirect, level));
        }
        v.push(spec("resolve", Pass::Resolve, units, 0));
    }
    v
}

/// The baseline's upsample pass: fills the periphery from the compact target of samples.
pub fn upsample_pass() -> PassSpec {
    spec("upsample", Pass::Upsample, Dispatch::Cells, 0)
}

/// `passes` of a frame whose image is read back: in degraded mode the upsample follows.
pub fn shown_passes(passes: &[PassSpec], mode: Mode) -> Vec<PassSpec> {
    let mut v = passes.to_vec();
    if mode == Mode::Degraded {
        v.push(upsample_pass());
    }
    v
}

/// The most passes a frame of a `depth` scene has (the timestamp slots it needs).
pub fn max_passes(depth: u32) -> u32 {
    let n = |m, r| shown_passes(&frame_passes(depth, r), m).len() as u32;
    n(Mode::Degraded, None).max(n(Mode::Rrm, Some(Scatter::TwoPass)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_is_primary_levels_resolve_and_the_baseline_upsample() {
        let names =
            |d, r| -> Vec<String> { frame_passes(d, r).into_iter().map(|p| p.label).collect() };
        assert_eq!(names(0, None), ["primary"]);
        assert_eq!(
            names(2, None),
            ["primary", "secondary1", "secondary2", "resolve"]
        );
        let shown = |d, m| -> Vec<String> {
            shown_passes(&frame_passes(d, None), m)
                .into_iter()
                .map(|p| p.label)
                .collect()
        };
        assert_eq!(shown(0, Mode::Degraded), ["primary", "upsample"]);
        assert_eq!(shown(1, Mode::Rrm), ["primary", "secondary1", "resolve"]);
        assert_eq!(
            names(1, Some(Scatter::TwoPass)),
            [
                "reproject_depth",
                "reproject_claim",
                "reproject_gather",
                "primary",
                "secondary1",
                "resolve"
            ]
        );
        assert_eq!(
            names(0, Some(Scatter::Atomic64)),
            ["reproject_scatter", "reproject_gather", "primary"]
        );
        assert_eq!(max_passes(3), 8);
        let levels: Vec<u32> = frame_passes(3, None).iter().map(|p| p.level).collect();
        assert_eq!(levels, [0, 1, 2, 3, 0]);
        for scatter in [Scatter::Atomic64, Scatter::TwoPass] {
            let holes = frame_passes(2, Some(scatter));
            assert!(holes
                .iter()
                .filter(|p| matches!(p.pass, Pass::Primary | Pass::Resolve))
                .all(|p| p.dispatch == Dispatch::UnitsAndHoles));
        }
    }
}
