//! What the renderer writes into its uniforms each frame: the scene packed into the layout of
//! shaders/common/types.wgsl, and the frame's camera and schedule.

use crate::gpu::types::{FrameGpu, SceneGpu};
use crate::scene::{Camera, Scene};
use crate::schedule::{FramePlan, Schedule};
use bytemuck::Zeroable;

fn v4(v: glam::Vec3, w: f32) -> [f32; 4] {
    [v.x, v.y, v.z, w]
}

/// The scene uniform: lights, sky, objects and materials in the layout of types.wgsl.
pub fn scene_gpu(s: &Scene) -> SceneGpu {
    let mut g = SceneGpu::zeroed();
    g.light_pos = v4(s.light.position, 1.0);
    g.light_color = v4(s.light.color, 0.0);
    g.sky_top = v4(s.sky_top, 0.0);
    g.sky_horizon = v4(s.sky_horizon, 0.0);
    for (dst, sp) in g.spheres.iter_mut().zip(&s.spheres) {
        dst.center_radius = v4(sp.center, sp.radius);
        dst.material = [sp.material as u32, 0, 0, 0];
    }
    for (dst, p) in g.planes.iter_mut().zip(&s.planes) {
        dst.origin = v4(p.origin, 1.0);
        dst.normal = v4(p.normal(), 0.0);
        dst.u = v4(p.u.normalize(), p.half_extent.0);
        dst.v = v4(p.v.normalize(), p.half_extent.1);
        dst.material = [p.material as u32, 0, 0, 0];
    }
    for (dst, m) in g.materials.iter_mut().zip(&s.materials) {
        let (c2, size) = m.checker.unwrap_or((m.albedo, 0.0));
        dst.albedo = v4(m.albedo, size);
        dst.albedo2 = v4(c2, 0.0);
        dst.coef = [m.ambient, m.diffuse, m.specular, m.shininess];
        dst.optics = [m.reflectivity, m.transparency, m.ior, 0.0];
    }
    g
}

/// The frame uniform for `plan` of `schedule` at frame index `frame`, seen by `camera`. The frame
/// features write their own fields (`FrameFeature::upload`).
pub fn frame_gpu(
    camera: &Camera,
    schedule: &Schedule,
    plan: &FramePlan,
    frame: u64,
    queue_capacity: u32,
) -> FrameGpu {
    let (width, height) = (schedule.width, schedule.height);
    let ip = camera.image_plane(width, height);
    let v = |a: glam::Vec3| [a.x, a.y, a.z, 0.0];
    let c = &schedule.config;
    FrameGpu {
        eye: v(camera.eye),
        corner: v(ip.corner),
        du: v(ip.du),
        dv: v(ip.dv),
        size: [width, height],
        block: [c.block.0, c.block.1],
        blocks: [schedule.blocks.0, schedule.blocks.1],
        group: [c.group.0, c.group.1],
        groups: [schedule.groups.0, schedule.groups.1],
        cell: [plan.cell.0, plan.cell.1],
        fovea_origin: [plan.fovea_origin.0, plan.fovea_origin.1],
        fovea_size: [schedule.fovea_blocks.0, schedule.fovea_blocks.1],
        // The GPU keeps the low 32 bits; last_refresh compares them the same way.
        frame: frame as u32,
        queue_capacity,
        mode: c.mode.gpu(),
        upsample: c.upsample.gpu(),
        reproject: u32::from(c.reproject),
        hole_base: 0,
        listed: 0,
        units: 0,
        cells: schedule.degraded_cells().into(),
        scored: 0,
        _pad: 0,
    }
}
