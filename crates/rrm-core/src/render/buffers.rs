//! GPU buffers of a renderer: the persistent targets with their frame uniforms, the shared
//! scratch (accumulators, ray queues, control), and the readback staging.

use crate::error::{Error, Result};
use crate::gpu::types::{ControlGpu, DispatchArgsGpu, FrameGpu, PassInfoGpu, RayGpu, WG};
use crate::gpu::Gpu;
use wgpu::util::DeviceExt;

/// A persistent image: display-ready RGBA8, the frame each pixel was last traced, and with
/// reprojection what each pixel shows (shaders/common/surface.wgsl).
pub struct Target {
    pub pixels: wgpu::Buffer,
    pub last: wgpu::Buffer,
    /// 16 bytes per pixel with reprojection, a placeholder without.
    pub surface: wgpu::Buffer,
    pub bind_group: wgpu::BindGroup,
}

pub use super::shaders::NEVER;

/// Dynamic-offset stride of the per-level PassInfo uniforms.
pub const PASS_STRIDE: u64 = 256;

/// Bytes of a target's surface record per pixel.
pub const SURFACE_BYTES: u64 = 16;

pub fn storage_buffer(
    gpu: &Gpu,
    label: &str,
    size: u64,
    extra: wgpu::BufferUsages,
) -> Result<wgpu::Buffer> {
    let max = gpu.limits.max_storage_buffer_binding_size;
    if size > max {
        return Err(Error::InvalidArgument(format!(
            "the {label} buffer would need {size} bytes, more than the {max} bytes '{}' allows \
             in one storage binding: use a smaller image",
            gpu.info.name
        )));
    }
    Ok(gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(4),
        usage: wgpu::BufferUsages::STORAGE | extra,
        mapped_at_creation: false,
    }))
}

/// What a target's bind group holds besides its own buffers.
pub struct Shared<'a> {
    pub layout: &'a wgpu::BindGroupLayout,
    pub accum: &'a wgpu::Buffer,
    /// The hole list of reprojection, or a placeholder.
    pub holes: &'a wgpu::Buffer,
    /// The frame's listed blocks (graded rates: rates.rs).
    pub list: &'a wgpu::Buffer,
    /// The degraded baseline's compact target.
    pub samples: &'a wgpu::Buffer,
}

impl Target {
    /// A target without reprojection's surface record (`with_surface` adds it).
    pub fn new(gpu: &Gpu, shared: &Shared, pixels_n: u64) -> Result<Target> {
        let pixels = storage_buffer(
            gpu,
            "pixels",
            pixels_n * 4,
            wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
        )?;
        // Starts all NEVER; the buffers are never cleared afterwards.
        let last = gpu
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("last_refresh"),
                contents: &vec![0xFF; (pixels_n * 4) as usize],
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            });
        let surface = storage_buffer(gpu, "surface", SURFACE_BYTES, wgpu::BufferUsages::empty())?;
        let bind_group = bind(gpu, shared, &pixels, &last, &surface);
        Ok(Target {
            pixels,
            last,
            surface,
            bind_group,
        })
    }

    /// Gives the target its surface record (all SURF_NONE) and binds `shared`'s hole list.
    pub fn with_surface(&mut self, gpu: &Gpu, shared: &Shared, pixels_n: u64) -> Result<()> {
        self.surface = storage_buffer(
            gpu,
            "surface",
            pixels_n * SURFACE_BYTES,
            wgpu::BufferUsages::COPY_DST,
        )?;
        self.bind_group = bind(gpu, shared, &self.pixels, &self.last, &self.surface);
        Ok(())
    }
}

fn bind(
    gpu: &Gpu,
    shared: &Shared,
    pixels: &wgpu::Buffer,
    last: &wgpu::Buffer,
    surface: &wgpu::Buffer,
) -> wgpu::BindGroup {
    let buffers = [
        pixels,
        last,
        shared.accum,
        surface,
        shared.holes,
        shared.list,
        shared.samples,
    ];
    bind_buffers(gpu, "targets", shared.layout, &buffers)
}

/// A bind group of whole buffers at bindings 0, 1, 2, ...
pub fn bind_buffers(
    gpu: &Gpu,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    buffers: &[&wgpu::Buffer],
) -> wgpu::BindGroup {
    let entries: Vec<_> = buffers
        .iter()
        .enumerate()
        .map(|(i, b)| wgpu::BindGroupEntry {
            binding: i as u32,
            resource: b.as_entire_binding(),
        })
        .collect();
    gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &entries,
    })
}

/// What one kind of frame draws into: its frame uniform, the globals bind group over it and the
/// scene, and its persistent target. `step()` and `render_full()` each have one, so a full
/// refresh never touches the RRM state.
pub struct Bundle {
    pub frame: wgpu::Buffer,
    pub globals: wgpu::BindGroup,
    pub target: Target,
}

impl Bundle {
    pub fn new(
        gpu: &Gpu,
        label: &str,
        globals: &wgpu::BindGroupLayout,
        scene: &wgpu::Buffer,
        shared: &Shared,
        pixels_n: u64,
    ) -> Result<Bundle> {
        let frame = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: std::mem::size_of::<FrameGpu>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: globals,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: frame.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: scene.as_entire_binding(),
                },
            ],
        });
        let target = Target::new(gpu, shared, pixels_n)?;
        Ok(Bundle {
            frame,
            globals,
            target,
        })
    }
}

/// Scratch shared by every frame: nothing in it survives from one frame to the next, except
/// the samples until the frame's upsample (`Renderer::compose`) has read them.
pub struct Scratch {
    pub accum: wgpu::Buffer,
    /// The degraded baseline's compact low-resolution target: one RGBA8 sample per gw x gh cell
    /// in rows of cells (shaders/upsample.wgsl reads it). Sized for 1 x 1 cells, so a new group
    /// never reallocates it; every degraded frame rewrites the cells it needs.
    pub samples: wgpu::Buffer,
    /// What a target binds as its hole list until reprojection makes the real one.
    pub no_holes: wgpu::Buffer,
    /// The frame's listed blocks (graded rates: rates.rs), bound with every target.
    pub list: wgpu::Buffer,
    pub control: wgpu::Buffer,
    /// Level d is dispatched from `args[d % 2]` and counts level d + 1 into the other one.
    pub args: [wgpu::Buffer; 2],
    /// Bind groups for even and odd levels: level d reads queue (d + 1) % 2, writes queue d % 2
    /// and the arguments of level d + 1 into `args[(d + 1) % 2]`.
    pub queue_groups: [wgpu::BindGroup; 2],
    pub queue_capacity: u32,
    // Kept with the bind groups that use them.
    _queues: [wgpu::Buffer; 2],
    _pass_info: wgpu::Buffer,
}

impl Scratch {
    pub fn new(
        gpu: &Gpu,
        layout: &wgpu::BindGroupLayout,
        pixels_n: u64,
        depth: u32,
        max_capacity: Option<u32>,
    ) -> Result<Scratch> {
        let ray = std::mem::size_of::<RayGpu>() as u64;
        // One ray per pixel per level is ample for Whitted scenes; the cap keeps a queue inside one
        // storage binding and its indirect dispatch inside the workgroup-count limit.
        let capacity = if depth == 0 {
            1
        } else {
            pixels_n
                .min(gpu.limits.max_storage_buffer_binding_size / ray)
                .min(u64::from(gpu.limits.max_compute_workgroups_per_dimension) * u64::from(WG))
                .min(max_capacity.map_or(u64::MAX, u64::from))
        };
        let accum_bytes = if depth == 0 { 4 } else { pixels_n * 12 };
        let accum = storage_buffer(
            gpu,
            "accumulators",
            accum_bytes,
            wgpu::BufferUsages::empty(),
        )?;
        let samples = storage_buffer(gpu, "samples", pixels_n * 4, wgpu::BufferUsages::empty())?;
        let queue = |label| storage_buffer(gpu, label, capacity * ray, wgpu::BufferUsages::empty());
        let queues = [queue("ray queue 0")?, queue("ray queue 1")?];
        let control = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("control"),
            size: std::mem::size_of::<ControlGpu>() as u64,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let args_buffer = |label| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: std::mem::size_of::<DispatchArgsGpu>() as u64,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::INDIRECT
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let args = [
            args_buffer("dispatch args 0"),
            args_buffer("dispatch args 1"),
        ];
        let levels = crate::gpu::types::MAX_LEVELS as u64;
        let mut info = vec![0u8; (PASS_STRIDE * levels) as usize];
        for d in 0..levels {
            let p = PassInfoGpu {
                level: d as u32,
                _pad: [0; 3],
            };
            let at = (d * PASS_STRIDE) as usize;
            info[at..at + 16].copy_from_slice(bytemuck::bytes_of(&p));
        }
        let pass_info = gpu
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("pass info"),
                contents: &info,
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let group = |input: &wgpu::Buffer, output: &wgpu::Buffer, next_args: &wgpu::Buffer| {
            gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("queues"),
                layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: input.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: output.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: control.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer: &pass_info,
                            offset: 0,
                            size: wgpu::BufferSize::new(16),
                        }),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: next_args.as_entire_binding(),
                    },
                ],
            })
        };
        let queue_groups = [
            group(&queues[1], &queues[0], &args[1]),
            group(&queues[0], &queues[1], &args[0]),
        ];
        Ok(Scratch {
            no_holes: storage_buffer(gpu, "no holes", 4, wgpu::BufferUsages::empty())?,
            list: super::rates::block_list(gpu, pixels_n)?,
            accum,
            samples,
            control,
            args,
            queue_groups,
            queue_capacity: capacity as u32,
            _queues: queues,
            _pass_info: pass_info,
        })
    }
}

impl Scratch {
    /// What a target without reprojection binds besides its own buffers.
    pub fn shared<'a>(&'a self, layout: &'a wgpu::BindGroupLayout) -> Shared<'a> {
        Shared {
            layout,
            accum: &self.accum,
            holes: &self.no_holes,
            list: &self.list,
            samples: &self.samples,
        }
    }
}

pub fn readback_buffer(gpu: &Gpu, label: &str, size: u64) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(4),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}
