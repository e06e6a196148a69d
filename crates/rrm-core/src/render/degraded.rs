//! The spatial-degradation baseline (`configure(mode="degraded")`, the paper's Fig. 8): its
//! periphery is traced every frame into the compact target of samples (`Scratch::samples`), and
//! the upsample fills the image from them only where the image is wanted, as a compositor
//! folds it into the draw: after a frame that is read back, or through `Renderer::compose`.

use super::feature::{FrameFeature, PassCx};
use super::passes::{Dispatch, FrameGroups, PassSpec};
use super::shaders::Pass;
use crate::error::Result;
use crate::gpu::dispatch;
use crate::schedule::Schedule;

/// The passes the baseline adds to a frame (the timestamp slots they need).
pub const MAX_PASSES: u32 = 1;

pub struct Degraded;

/// The upsample of `s`'s frame into the target `on` binds: one invocation per gw x gh cell.
pub fn upsample(on: &FrameGroups, s: &Schedule, max: u32) -> Result<PassSpec> {
    let (cx, cy) = s.degraded_cells();
    let cells = dispatch::for_invocations(u64::from(cx) * u64::from(cy), max)?;
    Ok(PassSpec {
        label: Pass::Upsample.name().into(),
        pass: Pass::Upsample,
        groups: on.with(0, on.mesh),
        dispatch: Dispatch::Direct(cells.into()),
    })
}

impl FrameFeature for Degraded {
    fn passes(&self, cx: &PassCx, list: &mut Vec<PassSpec>) -> Result<()> {
        if cx.readback {
            let max = cx.frame.gpu.limits.max_compute_workgroups_per_dimension;
            list.push(upsample(cx.groups, cx.frame.schedule, max)?);
        }
        Ok(())
    }
}
