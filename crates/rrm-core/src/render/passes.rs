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

/// The passes of one frame, in order; a pass's timestamp slot is its index. With `reproject`
/// the stale pixels move first and the primary and resolve passes also take the holes.
pub fn frame_passes(depth: u32, mode: Mode, reproject: bool) -> Vec<PassSpec> {
    let spec = |label: &str, pass, dispatch, level| PassSpec {
        label: label.into(),
        pass,
        dispatch,
        level,
    };
    let mut v = Vec::new();
    let units = if reproject {
        v.push(spec(
            "reproject_depth",
            Pass::ReprojectDepth,
            Dispatch::Spans,
            0,
        ));
        v.push(spec(
            "reproject_claim",
            Pass::ReprojectClaim,
            Dispatch::Spans,
            0,
        ));
        v.push(spec(
            "reproject_gather",
            Pass::ReprojectGather,
            Dispatch::Spans,
            0,
        ));
        Dispatch::UnitsAndHoles
    } else {
        Dispatch::Units
    };
    v.push(spec("primary", Pass::Primary, units, 0));
    if depth > 0 {
        for level in 1..=depth {
            let label = format!("secondary{level}");
            v.push(spec(&label, Pass::Secondary, Dispatch::Indirect, level));
        }
        v.push(spec("resolve", Pass::Resolve, units, 0));
    }
    if mode == Mode::Degraded {
        v.push(spec("upsample", Pass::Upsample, Dispatch::Cells, 0));
    }
    v
}

/// The most passes a frame of a `depth` scene has (the timestamp slots it needs).
pub fn max_passes(depth: u32) -> u32 {
    let n = |m, r| frame_passes(depth, m, r).len() as u32;
    n(Mode::Degraded, false).max(n(Mode::Rrm, true))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_is_primary_levels_resolve_and_the_baseline_upsample() {
        let names = |d, m, r| -> Vec<String> {
            frame_passes(d, m, r).into_iter().map(|p| p.label).collect()
        };
        assert_eq!(names(0, Mode::Rrm, false), ["primary"]);
        assert_eq!(
            names(2, Mode::Rrm, false),
            ["primary", "secondary1", "secondary2", "resolve"]
        );
        assert_eq!(names(0, Mode::Degraded, false), ["primary", "upsample"]);
        assert_eq!(
            names(1, Mode::Rrm, true),
            [
                "reproject_depth",
                "reproject_claim",
                "reproject_gather",
                "primary",
                "secondary1",
                "resolve"
            ]
        );
        assert_eq!(max_passes(3), 8);
        let levels: Vec<u32> = frame_passes(3, Mode::Rrm, false)
            .iter()
            .map(|p| p.level)
            .collect();
        assert_eq!(levels, [0, 1, 2, 3, 0]);
        let holes = frame_passes(2, Mode::Rrm, true);
        assert!(holes
            .iter()
            .filter(|p| matches!(p.pass, Pass::Primary | Pass::Resolve))
            .all(|p| p.dispatch == Dispatch::UnitsAndHoles));
    }
}
