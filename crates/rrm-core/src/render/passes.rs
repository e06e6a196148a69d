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

/// The passes of one frame, in order; a pass's timestamp slot is its index.
pub fn frame_passes(depth: u32, mode: Mode) -> Vec<PassSpec> {
    let spec = |label: String, pass, dispatch, level| PassSpec {
        label,
        pass,
        dispatch,
        level,
    };
    let mut v = vec![spec("primary".into(), Pass::Primary, Dispatch::Units, 0)];
    if depth > 0 {
        for level in 1..=depth {
            let label = format!("secondary{level}");
            v.push(spec(label, Pass::Secondary, Dispatch::Indirect, level));
        }
        v.push(spec("resolve".into(), Pass::Resolve, Dispatch::Units, 0));
    }
    if mode == Mode::Degraded {
        v.push(spec("upsample".into(), Pass::Upsample, Dispatch::Cells, 0));
    }
    v
}

/// The most passes a frame of a `depth` scene has (the timestamp slots it needs).
pub fn max_passes(depth: u32) -> u32 {
    frame_passes(depth, Mode::Degraded).len() as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_is_primary_levels_resolve_and_the_baseline_upsample() {
        let names =
            |d, m| -> Vec<String> { frame_passes(d, m).into_iter().map(|p| p.label).collect() };
        assert_eq!(names(0, Mode::Rrm), ["primary"]);
        assert_eq!(
            names(2, Mode::Rrm),
            ["primary", "secondary1", "secondary2", "resolve"]
        );
        assert_eq!(names(0, Mode::Degraded), ["primary", "upsample"]);
        assert_eq!(max_passes(3), 6);
        let levels: Vec<u32> = frame_passes(3, Mode::Rrm).iter().map(|p| p.level).collect();
        assert_eq!(levels, [0, 1, 2, 3, 0]);
    }
}
