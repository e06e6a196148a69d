//! `cargo bench -p rrm-core --bench frame_storage`: where the persistent frame should live. The
//! renderer keeps it in storage buffers (RGBA8 packed in a u32, and the frame each pixel was
//! last traced); the design names storage textures (`rgba8unorm` and `r32uint`). This measures
//! the three things that touch it, each both ways, side by side and alternating, at 1920x1080:
//! - the passes' writes: RRM's (one 2x2 block in every 4x3 cycle group, N = 12) and a full
//!   refresh's (every block), colour and refresh frame, as the primary pass writes them;
//! - the window's read: a full-screen draw that reads both per fragment, as `view.wgsl` does
//!   (by index from the buffers; `textureLoad` or, as egui draws a native texture,
//!   `textureSample` from the textures);
//! - `step()`'s readback copy (buffer to buffer, or texture to buffer).
//!
//! RRM_BENCH_SIZE=WxH changes the size; RRM_DEVICE picks the adapter (default "auto").

mod common;

use rrm_core::gpu::Gpu;
use std::time::Instant;

/// Passes per submit, so that submit and wait overheads are shared out.
const PASSES: u32 = 16;
const ROUNDS: usize = 7;
const WG: u32 = 64;
/// RRM's cycle group and block (ScheduleConfig's defaults).
const GROUP: (u32, u32) = (4, 3);
const BLOCK: u32 = 2;

const COMMON: &str = "
struct P { size: vec2<u32>, sparse: u32, frame: u32 }
@group(0) @binding(2) var<uniform> p: P;

// The block invocation i writes: one per cycle group (sparse) or every block.
fn block_of(i: u32) -> vec2<u32> {
    let blocks = p.size / BLOCK;
    if (p.sparse == 1u) {
        let groups = blocks / vec2<u32>(GX, GY);
        return vec2<u32>(i % groups.x * GX + 1u, i / groups.x * GY + 1u);
    }
    return vec2<u32>(i % blocks.x, i / blocks.x);
}

fn colour(px: vec2<u32>) -> vec4<f32> {
    return vec4<f32>(vec3<f32>(vec3<u32>(px.x, px.y, p.frame) & vec3<u32>(255u)) / 255.0, 1.0);
}

@vertex
fn vs(@builtin(vertex_index) k: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((k << 1u) & 2u), f32(k & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

fn shade(c: vec4<f32>, last: u32) -> vec4<f32> {
    return vec4<f32>(c.rgb + f32(min(p.frame - last, 12u)) * 1e-3, 1.0);
}
";

const BUFFER_WRITE: &str = "
@group(0) @binding(0) var<storage, read_write> pixels: array<u32>;
@group(0) @binding(1) var<storage, read_write> last: array<u32>;

@compute @workgroup_size(WG)
fn write_frame(@builtin(global_invocation_id) g: vec3<u32>) {
    let b = block_of(g.x);
    if (any(b * BLOCK >= p.size)) { return; }
    for (var k = 0u; k < BLOCK * BLOCK; k++) {
        let px = b * BLOCK + vec2<u32>(k % BLOCK, k / BLOCK);
        let i = px.y * p.size.x + px.x;
        pixels[i] = pack4x8unorm(colour(px));
        last[i] = p.frame;
    }
}
";

const BUFFER_READ: &str = "
@group(0) @binding(0) var<storage, read> pixels: array<u32>;
@group(0) @binding(1) var<storage, read> last: array<u32>;

@fragment
fn draw_frame(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let px = vec2<u32>(pos.xy);
    let i = px.y * p.size.x + px.x;
    return shade(unpack4x8unorm(pixels[i]), last[i]);
}
";

const TEXTURE_WRITE: &str = "
@group(0) @binding(0) var pixels: texture_storage_2d<rgba8unorm, write>;
@group(0) @binding(1) var last: texture_storage_2d<r32uint, write>;

@compute @workgroup_size(WG)
fn write_frame(@builtin(global_invocation_id) g: vec3<u32>) {
    let b = block_of(g.x);
    if (any(b * BLOCK >= p.size)) { return; }
    for (var k = 0u; k < BLOCK * BLOCK; k++) {
        let px = b * BLOCK + vec2<u32>(k % BLOCK, k / BLOCK);
        textureStore(pixels, px, colour(px));
        textureStore(last, px, vec4<u32>(p.frame));
    }
}
";

const TEXTURE_LOAD: &str = "
@group(0) @binding(0) var pixels: texture_2d<f32>;
@group(0) @binding(1) var last: texture_2d<u32>;

@fragment
fn draw_frame(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let px = vec2<u32>(pos.xy);
    return shade(textureLoad(pixels, px, 0), textureLoad(last, px, 0).r);
}
";

const TEXTURE_SAMPLE: &str = "
@group(0) @binding(0) var pixels: texture_2d<f32>;
@group(0) @binding(1) var last: texture_2d<u32>;
@group(0) @binding(3) var nearest: sampler;

@fragment
fn draw_frame(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let uv = pos.xy / vec2<f32>(p.size);
    return shade(textureSample(pixels, nearest, uv), textureLoad(last, vec2<u32>(pos.xy), 0).r);
}
";

// A plain blit: what a compositor does, and what llvmpipe has a fast path for.
const TEXTURE_BLIT: &str = "
@group(0) @binding(0) var pixels: texture_2d<f32>;
@group(0) @binding(3) var nearest: sampler;

@fragment
fn draw_frame(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    return textureSample(pixels, nearest, pos.xy / vec2<f32>(p.size));
}
";

fn module(gpu: &Gpu, body: &str) -> wgpu::ShaderModule {
    let src = format!(
        "const WG: u32 = {WG}u;\nconst BLOCK: u32 = {BLOCK}u;\nconst GX: u32 = {}u;\n\
         const GY: u32 = {}u;\n{COMMON}{body}",
        GROUP.0, GROUP.1
    );
    gpu.device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("frame_storage"),
            source: wgpu::ShaderSource::Wgsl(src.into()),
        })
}

/// Records the copy of the frame's colour into a readback buffer.
type CopyOut = Box<dyn Fn(&mut wgpu::CommandEncoder, &wgpu::Buffer)>;

struct Frame {
    /// Bindings 0 and 1, as the write pass and the draw see them.
    write: [wgpu::BindingResource<'static>; 2],
    read: [wgpu::BindingResource<'static>; 2],
    copy: CopyOut,
}

fn leak<T>(x: T) -> &'static T {
    Box::leak(Box::new(x))
}

fn buffers(gpu: &Gpu, w: u32, h: u32) -> Frame {
    let make = |label| {
        leak(gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: u64::from(w * h) * 4,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        }))
    };
    let (pixels, last) = (make("pixels"), make("last"));
    Frame {
        write: [pixels.as_entire_binding(), last.as_entire_binding()],
        read: [pixels.as_entire_binding(), last.as_entire_binding()],
        copy: Box::new(move |e, dst| e.copy_buffer_to_buffer(pixels, 0, dst, 0, pixels.size())),
    }
}

fn textures(gpu: &Gpu, w: u32, h: u32) -> Frame {
    let make = |label, format| {
        leak(gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        }))
    };
    let pixels = make("pixels", wgpu::TextureFormat::Rgba8Unorm);
    let last = make("last", wgpu::TextureFormat::R32Uint);
    let pv = leak(pixels.create_view(&Default::default()));
    let lv = leak(last.create_view(&Default::default()));
    Frame {
        write: [
            wgpu::BindingResource::TextureView(pv),
            wgpu::BindingResource::TextureView(lv),
        ],
        read: [
            wgpu::BindingResource::TextureView(pv),
            wgpu::BindingResource::TextureView(lv),
        ],
        copy: Box::new(move |e, dst| {
            e.copy_texture_to_buffer(
                pixels.as_image_copy(),
                wgpu::TexelCopyBufferInfo {
                    buffer: dst,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        // Rows of a copy must be 256-byte aligned: 1920 * 4 is; other widths pad.
                        bytes_per_row: Some((w * 4).next_multiple_of(256)),
                        rows_per_image: Some(h),
                    },
                },
                pixels.size(),
            )
        }),
    }
}

/// Seconds per pass of `encode`, PASSES to a submit.
fn time(gpu: &Gpu, encode: &dyn Fn(&mut wgpu::CommandEncoder)) -> f64 {
    let mut e = gpu.device.create_command_encoder(&Default::default());
    for _ in 0..PASSES {
        encode(&mut e);
    }
    let t = Instant::now();
    gpu.queue.submit([e.finish()]);
    gpu.wait().expect("device");
    t.elapsed().as_secs_f64() / f64::from(PASSES)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let (w, h) = common::size(rrm_core::scene::registry::DEFAULT_SIZE);
    let selector = std::env::var("RRM_DEVICE").unwrap_or_else(|_| "auto".into());
    let gpu = Gpu::open(&selector).expect("adapter");
    let dev = &gpu.device;
    println!("frame storage at {w}x{h} on {}", gpu.info.name);
    let params = |sparse: u32| {
        let b = leak(dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("params"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        }));
        gpu.queue
            .write_buffer(b, 0, bytemuck::cast_slice(&[w, h, sparse, 7]));
        b
    };
    let (rrm, full) = (params(1), params(0));
    let target = dev.create_texture(&wgpu::TextureDescriptor {
        label: Some("window"),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let target = target.create_view(&Default::default());
    let readback = dev.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from((w * 4).next_multiple_of(256) * h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let sampler = leak(dev.create_sampler(&wgpu::SamplerDescriptor::default()));

    let buf = buffers(&gpu, w, h);
    let tex = textures(&gpu, w, h);
    let buf_m = module(&gpu, BUFFER_WRITE);
    let br_m = module(&gpu, BUFFER_READ);
    let tw_m = module(&gpu, TEXTURE_WRITE);
    let tl_m = module(&gpu, TEXTURE_LOAD);
    let ts_m = module(&gpu, TEXTURE_SAMPLE);
    let tb_m = module(&gpu, TEXTURE_BLIT);

    let compute = |m: &wgpu::ShaderModule, f: &Frame, p: &wgpu::Buffer| {
        let pipe = dev.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("write"),
            layout: None,
            module: m,
            entry_point: Some("write_frame"),
            compilation_options: Default::default(),
            cache: None,
        });
        let bg = bind(dev, &pipe.get_bind_group_layout(0), &f.write, p, None);
        (pipe, bg)
    };
    // `slots`: how many of the frame's two bindings the shader reads.
    let draw = |m: &wgpu::ShaderModule, f: &Frame, slots: usize, s: Option<&wgpu::Sampler>| {
        let pipe = dev.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("read"),
            layout: None,
            vertex: wgpu::VertexState {
                module: m,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: m,
                entry_point: Some("draw_frame"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::TextureFormat::Rgba8Unorm.into())],
            }),
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            multiview_mask: None,
            cache: None,
        });
        let bg = bind(
            dev,
            &pipe.get_bind_group_layout(0),
            &f.read[..slots],
            rrm,
            s,
        );
        (pipe, bg)
    };

    let blocks = |sparse: bool| {
        let b = (w / BLOCK) * (h / BLOCK);
        if sparse {
            (w / BLOCK / GROUP.0) * (h / BLOCK / GROUP.1)
        } else {
            b
        }
    };
    let write_pass = |(pipe, bg): &(wgpu::ComputePipeline, wgpu::BindGroup), n: u32| {
        let pipe = pipe.clone();
        let bg = bg.clone();
        move |e: &mut wgpu::CommandEncoder| {
            let mut pass = e.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipe);
            pass.set_bind_group(0, &bg, &[]);
            pass.dispatch_workgroups(n.div_ceil(WG), 1, 1);
        }
    };
    let draw_pass = |(pipe, bg): &(wgpu::RenderPipeline, wgpu::BindGroup)| {
        let (pipe, bg, target) = (pipe.clone(), bg.clone(), target.clone());
        move |e: &mut wgpu::CommandEncoder| {
            let mut pass = e.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("window"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                ..Default::default()
            });
            pass.set_pipeline(&pipe);
            pass.set_bind_group(0, &bg, &[]);
            pass.draw(0..3, 0..1);
        }
    };

    type Case<'a> = (&'static str, Box<dyn Fn(&mut wgpu::CommandEncoder) + 'a>);
    let rows: Vec<(&str, Vec<Case>)> = vec![
        (
            "RRM write (1 block per 4x3 group)",
            vec![
                (
                    "buffer",
                    Box::new(write_pass(&compute(&buf_m, &buf, rrm), blocks(true))),
                ),
                (
                    "texture",
                    Box::new(write_pass(&compute(&tw_m, &tex, rrm), blocks(true))),
                ),
            ],
        ),
        (
            "full-refresh write (every block)",
            vec![
                (
                    "buffer",
                    Box::new(write_pass(&compute(&buf_m, &buf, full), blocks(false))),
                ),
                (
                    "texture",
                    Box::new(write_pass(&compute(&tw_m, &tex, full), blocks(false))),
                ),
            ],
        ),
        (
            "window draw (read per fragment)",
            vec![
                ("buffer", Box::new(draw_pass(&draw(&br_m, &buf, 2, None)))),
                (
                    "textureLoad",
                    Box::new(draw_pass(&draw(&tl_m, &tex, 2, None))),
                ),
                (
                    "textureSample",
                    Box::new(draw_pass(&draw(&ts_m, &tex, 2, Some(sampler)))),
                ),
                (
                    "blit",
                    Box::new(draw_pass(&draw(&tb_m, &tex, 1, Some(sampler)))),
                ),
            ],
        ),
        (
            "readback copy",
            vec![
                (
                    "buffer",
                    Box::new(|e: &mut wgpu::CommandEncoder| (buf.copy)(e, &readback)),
                ),
                (
                    "texture",
                    Box::new(|e: &mut wgpu::CommandEncoder| (tex.copy)(e, &readback)),
                ),
            ],
        ),
    ];
    for (_, cases) in &rows {
        for (_, c) in cases {
            time(&gpu, c.as_ref()); // warm-up: pipeline creation, first touch of memory
        }
    }
    println!("median ms per pass over {ROUNDS} rounds of {PASSES}, alternating; ratio to buffer");
    for (what, cases) in &rows {
        let mut t: Vec<Vec<f64>> = vec![Vec::new(); cases.len()];
        for _ in 0..ROUNDS {
            for (k, (_, c)) in cases.iter().enumerate() {
                t[k].push(time(&gpu, c.as_ref()));
            }
        }
        let ms: Vec<f64> = t.into_iter().map(|v| median(v) * 1e3).collect();
        let cols: Vec<String> = cases
            .iter()
            .zip(&ms)
            .map(|((name, _), m)| format!("{name} {m:.3} ({:.2}x)", m / ms[0]))
            .collect();
        println!("  {what:<36} {}", cols.join("  "));
    }
}

fn bind(
    dev: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    frame: &[wgpu::BindingResource<'static>],
    params: &wgpu::Buffer,
    sampler: Option<&wgpu::Sampler>,
) -> wgpu::BindGroup {
    let mut entries: Vec<_> = (0..)
        .zip(frame)
        .map(|(binding, r)| wgpu::BindGroupEntry {
            binding,
            resource: r.clone(),
        })
        .collect();
    entries.push(wgpu::BindGroupEntry {
        binding: 2,
        resource: params.as_entire_binding(),
    });
    if let Some(s) = sampler {
        entries.push(wgpu::BindGroupEntry {
            binding: 3,
            resource: wgpu::BindingResource::Sampler(s),
        });
    }
    dev.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout,
        entries: &entries,
    })
}
