//! A frame as data: the list of compute passes it runs, each with the bind groups it reads and
//! where its workgroup count comes from. The frame loop builds the tracing passes (primary, one
//! compacted secondary pass per level, resolve); each active frame feature adds its own or
//! changes how these dispatch (`feature.rs`). `Renderer` records a frame by walking the list,
//! and `stats()` names its GPU times from it.

use super::buffers::{Scratch, PASS_STRIDE};
use super::shaders::Pass;
use crate::gpu::types::DispatchArgsGpu;

/// Where a pass's workgroup count comes from.
#[derive(Debug, Clone)]
pub enum Dispatch {
    /// Known on the host: [x, y] workgroups.
    Direct([u32; 2]),
    /// Sized on the GPU (by the pass before it): the arguments at this offset of the buffer.
    Indirect(wgpu::Buffer, u64),
}

/// A bind group and its dynamic offsets.
#[derive(Debug, Clone)]
pub struct Group {
    pub bind: wgpu::BindGroup,
    pub offsets: Vec<u32>,
}

impl Group {
    pub fn plain(bind: &wgpu::BindGroup) -> Group {
        Group {
            bind: bind.clone(),
            offsets: Vec::new(),
        }
    }
}

/// One pass of a frame.
#[derive(Debug, Clone)]
pub struct PassSpec {
    /// The pass's label in debuggers and its name in `stats().gpu_ms`.
    pub label: String,
    pub pass: Pass,
    /// Bind groups 0-3, in order.
    pub groups: [Group; 4],
    pub dispatch: Dispatch,
}

/// The bind groups a frame's passes share: the globals (frame uniform and scene) and the target
/// of the frame, the mesh (group 3 of the tracing passes), and the ray queues.
pub struct FrameGroups<'a> {
    pub globals: &'a wgpu::BindGroup,
    pub target: &'a wgpu::BindGroup,
    pub mesh: &'a wgpu::BindGroup,
    pub scratch: &'a Scratch,
}

impl FrameGroups<'_> {
    /// Groups 0-3 of a pass: the frame's, the queues of secondary level `level` (level 0 for
    /// the passes outside the secondary chain, which ignore them) and `group3`.
    pub fn with(&self, level: u32, group3: &wgpu::BindGroup) -> [Group; 4] {
        let queues = Group {
            bind: self.scratch.queue_groups[(level % 2) as usize].clone(),
            offsets: vec![(u64::from(level) * PASS_STRIDE) as u32],
        };
        [
            Group::plain(self.globals),
            Group::plain(self.target),
            queues,
            Group::plain(group3),
        ]
    }
}

/// The tracing passes of a frame of a `depth` scene: primary, one compacted secondary pass per
/// level, resolve; the primary and resolve passes dispatch `units`, the secondary ones as the
/// level before counted.
pub fn tracing(depth: u32, on: &FrameGroups, units: [u32; 2]) -> Vec<PassSpec> {
    let mut v = vec![PassSpec {
        label: "primary".into(),
        pass: Pass::Primary,
        groups: on.with(0, on.mesh),
        dispatch: Dispatch::Direct(units),
    }];
    if depth > 0 {
        for level in 1..=depth {
            let args = &on.scratch.args[(level % 2) as usize];
            v.push(PassSpec {
                label: format!("secondary{level}"),
                pass: Pass::Secondary,
                groups: on.with(level, on.mesh),
                dispatch: Dispatch::Indirect(args.clone(), DispatchArgsGpu::offset(level)),
            });
        }
        v.push(PassSpec {
            label: "resolve".into(),
            pass: Pass::Resolve,
            groups: on.with(0, on.mesh),
            dispatch: Dispatch::Direct(units),
        });
    }
    v
}

/// How many tracing passes a frame of a `depth` scene has.
pub fn tracing_count(depth: u32) -> u32 {
    match depth {
        0 => 1,
        d => d + 2,
    }
}

/// Whether a pass is one the primary dispatch feeds: the primary pass and the resolve pass
/// after it take the same units (reprojection adds its holes to both).
pub fn takes_units(p: &PassSpec) -> bool {
    matches!(p.pass, Pass::Primary | Pass::Resolve)
}

/// Records `passes` with `pipeline` giving each pass's pipeline, each with its timestamp
/// slot (its index) where `timestamps` gives them.
pub fn record<'a>(
    enc: &mut wgpu::CommandEncoder,
    passes: &[PassSpec],
    pipeline: impl Fn(Pass) -> &'a wgpu::ComputePipeline,
    timestamps: impl Fn(u32) -> Option<wgpu::ComputePassTimestampWrites<'a>>,
) {
    for (slot, spec) in passes.iter().enumerate() {
        let mut p = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(&spec.label),
            timestamp_writes: timestamps(slot as u32),
        });
        p.set_pipeline(pipeline(spec.pass));
        for (i, g) in spec.groups.iter().enumerate() {
            p.set_bind_group(i as u32, &g.bind, &g.offsets);
        }
        match &spec.dispatch {
            Dispatch::Direct([x, y]) => p.dispatch_workgroups(*x, *y, 1),
            Dispatch::Indirect(buffer, offset) => p.dispatch_workgroups_indirect(buffer, *offset),
        }
    }
}
