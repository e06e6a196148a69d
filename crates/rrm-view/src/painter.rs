//! One window frame on the GPU. On the usual path (the surface takes copies) it is two copies
//! into the surface texture and one small render pass: the image copied in (blit.rs), the
//! side panel copied in from a texture egui draws into only when the UI has run (panel.rs
//! decides when), then a pass that keeps what is there and draws only the marks (outline,
//! cursor: marks.rs), the full-image overlays when they are on (display.rs), and egui only
//! while it draws outside the panel (a popup, a tooltip). What the copies leave of the window
//! is the letterbox: wgpu clears an acquired surface texture to zero (black) before the first
//! copy that does not cover it whole. Where the surface takes no copies, the frame is drawn
//! instead, in one pass that clears the surface: the image by display.rs, the letterbox and
//! marks by marks.rs, egui over them.
//! On lavapipe a render pass costs what it draws: egui's side panel redrawn every frame cost
//! about as much as the copies and the present together (BENCHMARKS.md), hence its texture.

use crate::blit::{self, Blit};
use crate::display::{
    ImagePass, ViewGpu, FLAG_AGE, FLAG_BGRA_BUFFER, FLAG_PHASE, FLAG_SRGB_TARGET,
};
use crate::marks::{self, MarksPass};
use crate::screenshot::{Capture, Image};
use crate::surface::Surface;
use egui_wgpu::ScreenDescriptor;
use rrm_core::gpu::Gpu;
use rrm_core::render::PixelOrder;
use std::time::Instant;

/// How far past the panel's border egui may draw and still count as drawing in the panel.
const EDGE_SLACK_PT: f32 = 2.0;

/// What one frame shows.
pub struct Shown<'a> {
    pub pixels: &'a wgpu::Buffer,
    pub last: &'a wgpu::Buffer,
    /// The image pass's parameters (origin, size, frame, N, the AGE and PHASE flags).
    pub view: ViewGpu,
    pub marks: marks::Layout,
}

/// Where one frame's window time went, milliseconds (the live bench's JSON has the times).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct PaintTimes {
    /// Waiting for the next surface texture.
    pub acquire_ms: f64,
    /// Encoding and submitting the frame's copies and passes.
    pub encode_ms: f64,
    /// From the submit until the GPU finished them.
    pub gpu_ms: f64,
    /// Handing the texture to the presentation engine.
    pub present_ms: f64,
    #[serde(skip)]
    pub presented: bool,
    /// How this frame reached the screen.
    #[serde(skip)]
    pub blit: Option<Blit>,
}

/// What the UI last produced.
struct Ui {
    primitives: Vec<egui::ClippedPrimitive>,
    pixels_per_point: f32,
    /// New primitives, not yet in egui-wgpu's buffers nor in the panel's texture.
    upload: bool,
    free: Vec<egui::TextureId>,
    /// Everything egui drew lies in the panel (left of the image's area).
    in_panel: bool,
    /// The panel's width in pixels.
    panel_w: u32,
}

pub struct Painter {
    pub surface: Surface,
    egui: egui_wgpu::Renderer,
    image: ImagePass,
    marks: MarksPass,
    ui: Ui,
    /// The side panel as egui last drew it (the copy path).
    panel: Option<wgpu::Texture>,
}

impl Painter {
    pub fn new(device: &wgpu::Device, surface: Surface) -> Self {
        let format = surface.config.format;
        Painter {
            egui: egui_wgpu::Renderer::new(device, format, egui_wgpu::RendererOptions::default()),
            image: ImagePass::new(device, format),
            marks: MarksPass::new(device, format),
            ui: Ui {
                primitives: Vec::new(),
                pixels_per_point: 1.0,
                upload: false,
                free: Vec::new(),
                in_panel: true,
                panel_w: 0,
            },
            panel: None,
            surface,
        }
    }

    /// The byte order the renderer should write so that a copy fills this surface.
    pub fn pixel_order(&self) -> PixelOrder {
        blit::order_for(self.surface.config.format).unwrap_or_default()
    }

    /// How frames reach the screen: by copies, unless the surface takes none.
    pub fn blit(&self) -> Blit {
        blit::plan(self.surface.copy_in, self.surface.config.format)
    }

    /// Whether the full-image overlays are on.
    fn overlays(shown: &Shown) -> bool {
        shown.view.flags & (FLAG_AGE | FLAG_PHASE) != 0
    }

    pub fn max_texture_side(device: &wgpu::Device) -> usize {
        device.limits().max_texture_dimension_2d as usize
    }

    /// Takes a UI pass's output: its textures now, its primitives for the frames from now; the
    /// panel is the window's first `panel_w` columns.
    pub fn set_ui(
        &mut self,
        gpu: &Gpu,
        primitives: Vec<egui::ClippedPrimitive>,
        mut textures: egui::TexturesDelta,
        pixels_per_point: f32,
        panel_w: u32,
    ) {
        for (id, deltas) in textures.set.drain() {
            for delta in deltas {
                self.egui
                    .update_texture(&gpu.device, &gpu.queue, id, &delta);
            }
        }
        self.ui.free.extend(textures.free.drain());
        // The panel's edge line straddles its border (a one-point stroke, feathered): what
        // lies within EDGE_SLACK_PT past it is cut there, as the image covered it before.
        let right = panel_w as f32 / pixels_per_point + EDGE_SLACK_PT;
        let inside = |p: &egui::ClippedPrimitive| match &p.primitive {
            egui::epaint::Primitive::Mesh(m) => {
                let r = p.clip_rect.intersect(m.calc_bounds());
                !r.is_positive() || r.max.x <= right
            }
            egui::epaint::Primitive::Callback(_) => false,
        };
        self.ui.in_panel = panel_w > 0 && primitives.iter().all(inside);
        self.ui.panel_w = panel_w;
        self.ui.primitives = primitives;
        self.ui.pixels_per_point = pixels_per_point;
        self.ui.upload = true;
    }

    /// Draws, submits and presents one frame; with `shot`, also reads the frame back (RGBA8).
    /// A frame with no surface texture to draw into is skipped (`presented` false).
    pub fn paint(
        &mut self,
        gpu: &Gpu,
        shown: &Shown,
        shot: bool,
    ) -> Result<(PaintTimes, Option<Image>), String> {
        let mut t = PaintTimes::default();
        let t0 = Instant::now();
        let Some(surface) = self.surface.acquire(&gpu.device) else {
            return Ok((t, None));
        };
        let t1 = Instant::now();
        t.acquire_ms = ms(t1 - t0);
        let mut enc = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("window"),
            });
        let size = self.surface.size();
        let target = &surface.texture;
        let blit = self.blit();
        t.blit = Some(blit);
        self.prepare(gpu, shown, size, blit);
        if blit == Blit::Draw {
            if std::mem::take(&mut self.ui.upload) {
                self.upload_ui(gpu, &mut enc, size);
            }
        } else if std::mem::take(&mut self.ui.upload) || self.panel.is_none() {
            self.draw_panel(gpu, &mut enc, size);
        }
        self.show(&mut enc, target, shown, blit);
        let capture = match (shot, self.surface.copy_out) {
            (false, _) => None,
            (true, true) => Some(Capture::texture(&gpu.device, &mut enc, target)),
            // A surface that takes no copies out: the same frame again into a texture.
            (true, false) => {
                let tex = self.offscreen(&gpu.device, size);
                self.show(&mut enc, &tex, shown, blit);
                Some(Capture::texture(&gpu.device, &mut enc, &tex))
            }
        };
        gpu.queue.submit([enc.finish()]);
        let t2 = Instant::now();
        t.encode_ms = ms(t2 - t1);
        gpu.wait().map_err(|e| e.to_string())?;
        let t3 = Instant::now();
        t.gpu_ms = ms(t3 - t2);
        for id in self.ui.free.drain(..) {
            self.egui.free_texture(&id);
        }
        let image = capture.map(|c| c.read(gpu)).transpose()?;
        let t4 = Instant::now();
        gpu.queue.present(surface);
        t.present_ms = ms(t4.elapsed());
        t.presented = true;
        Ok((t, image))
    }

    /// A frame of nothing: the next surface texture presented as it is (wgpu clears a texture
    /// nothing was written to first): the floor of any frame, for the live bench.
    pub fn present_bare(&mut self, gpu: &Gpu) -> Result<PaintTimes, String> {
        let mut t = PaintTimes::default();
        let t0 = Instant::now();
        let Some(surface) = self.surface.acquire(&gpu.device) else {
            return Ok(t);
        };
        let t1 = Instant::now();
        t.acquire_ms = ms(t1 - t0);
        gpu.queue.present(surface);
        let t2 = Instant::now();
        t.present_ms = ms(t2 - t1);
        gpu.wait().map_err(|e| e.to_string())?;
        t.gpu_ms = ms(t2.elapsed());
        t.presented = true;
        Ok(t)
    }

    fn screen(&self, size: (u32, u32)) -> ScreenDescriptor {
        ScreenDescriptor {
            size_in_pixels: [size.0, size.1],
            pixels_per_point: self.ui.pixels_per_point,
        }
    }

    fn upload_ui(&mut self, gpu: &Gpu, enc: &mut wgpu::CommandEncoder, size: (u32, u32)) {
        let screen = self.screen(size);
        let extra =
            self.egui
                .update_buffers(&gpu.device, &gpu.queue, enc, &self.ui.primitives, &screen);
        debug_assert!(extra.is_empty(), "the viewer's UI has no paint callbacks");
    }

    /// The copy path, after the UI has run: egui draws the panel into its texture; when it
    /// draws outside the panel too, its buffers are left for the window's size instead, as
    /// the window's pass draws all of it then.
    fn draw_panel(&mut self, gpu: &Gpu, enc: &mut wgpu::CommandEncoder, window: (u32, u32)) {
        let size = (self.ui.panel_w.clamp(1, window.0), window.1);
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        let format = self.surface.config.format;
        let make = || texture(&gpu.device, "side panel", size, format, usage);
        let panel = reuse(&mut self.panel, size, make);
        self.upload_ui(gpu, enc, size);
        let view = panel.create_view(&wgpu::TextureViewDescriptor::default());
        let mut pass = begin(enc, &view, wgpu::LoadOp::Clear(wgpu::Color::BLACK));
        self.egui
            .render(&mut pass, &self.ui.primitives, &self.screen(size));
        drop(pass);
        if !self.ui.in_panel {
            self.upload_ui(gpu, enc, window);
        }
    }

    /// The copy path: the image and the panel copied into `target`, then one pass for the
    /// marks (and the overlays, and egui outside the panel, when there are).
    /// The frame into `target`, by copies or by the fragment pass.
    fn show(
        &self,
        enc: &mut wgpu::CommandEncoder,
        target: &wgpu::Texture,
        shown: &Shown,
        blit: Blit,
    ) {
        match blit {
            Blit::Copy => self.copy(enc, target, shown),
            Blit::Draw => self.draw(enc, target, shown),
        }
    }

    fn copy(&self, enc: &mut wgpu::CommandEncoder, target: &wgpu::Texture, shown: &Shown) {
        let size = (target.width(), target.height());
        let origin = (shown.view.origin[0] as u32, shown.view.origin[1] as u32);
        let (w, h) = (shown.view.size[0], shown.view.size[1]);
        let clip = blit::visible(origin, (w, h), size);
        if let Some([x, y, cw, ch]) = clip {
            blit::copy_image(enc, shown.pixels, w, (0, 0), target, (x, y), (cw, ch));
        }
        if let Some(p) = &self.panel {
            let extent = wgpu::Extent3d {
                width: p.width().min(size.0),
                height: p.height().min(size.1),
                depth_or_array_layers: 1,
            };
            enc.copy_texture_to_texture(p.as_image_copy(), target.as_image_copy(), extent);
        }
        let view = target.create_view(&wgpu::TextureViewDescriptor::default());
        let mut pass = begin(enc, &view, wgpu::LoadOp::Load);
        if let (Some(c), true) = (clip, Self::overlays(shown)) {
            self.image.draw(&mut pass, c);
        }
        self.marks.draw(&mut pass, size);
        if !self.ui.in_panel {
            self.egui
                .render(&mut pass, &self.ui.primitives, &self.screen(size));
        }
    }

    /// The image pass's and the marks' uniforms: the whole frame's marks where it is drawn,
    /// those on the image where it is copied (the letterbox is the cleared surface then).
    fn prepare(&mut self, gpu: &Gpu, shown: &Shown, size: (u32, u32), blit: Blit) {
        let mut v = shown.view;
        if self.surface.config.format.is_srgb() {
            v.flags |= FLAG_SRGB_TARGET;
        }
        if self.pixel_order() == PixelOrder::Bgra {
            v.flags |= FLAG_BGRA_BUFFER;
        }
        if blit == Blit::Draw || Self::overlays(shown) {
            self.image
                .prepare(&gpu.device, &gpu.queue, &v, shown.pixels, shown.last);
        }
        let marks = match blit {
            Blit::Draw => marks::marks(&shown.marks),
            Blit::Copy => marks::on_image(&shown.marks),
        };
        self.marks.prepare(&gpu.queue, size, &marks);
    }

    /// The draw path: the whole frame drawn into `target` in one pass that clears it.
    fn draw(&self, enc: &mut wgpu::CommandEncoder, target: &wgpu::Texture, shown: &Shown) {
        let size = (target.width(), target.height());
        let origin = (shown.view.origin[0] as u32, shown.view.origin[1] as u32);
        let clip = blit::visible(origin, (shown.view.size[0], shown.view.size[1]), size);
        let view = target.create_view(&wgpu::TextureViewDescriptor::default());
        let mut pass = begin(enc, &view, wgpu::LoadOp::Clear(wgpu::Color::BLACK));
        if let Some(c) = clip {
            self.image.draw(&mut pass, c);
        }
        self.marks.draw(&mut pass, size);
        self.egui
            .render(&mut pass, &self.ui.primitives, &self.screen(size));
    }

    /// A texture for a screenshot where the surface cannot be read back: new each time, so it
    /// starts black as an acquired surface texture does.
    fn offscreen(&self, device: &wgpu::Device, size: (u32, u32)) -> wgpu::Texture {
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::COPY_DST
            | wgpu::TextureUsages::COPY_SRC;
        texture(
            device,
            "screenshot",
            size,
            self.surface.config.format,
            usage,
        )
    }
}

/// The texture in `slot` if it has `size`, else a new one from `make`.
fn reuse(
    slot: &mut Option<wgpu::Texture>,
    size: (u32, u32),
    make: impl FnOnce() -> wgpu::Texture,
) -> wgpu::Texture {
    let fits = |t: &wgpu::Texture| (t.width(), t.height()) == size;
    if !slot.as_ref().is_some_and(fits) {
        *slot = Some(make());
    }
    slot.clone().expect("made above")
}

fn begin(
    enc: &mut wgpu::CommandEncoder,
    view: &wgpu::TextureView,
    load: wgpu::LoadOp<wgpu::Color>,
) -> wgpu::RenderPass<'static> {
    enc.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("window"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            resolve_target: None,
            ops: wgpu::Operations {
                load,
                store: wgpu::StoreOp::Store,
            },
            depth_slice: None,
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
    .forget_lifetime()
}

fn texture(
    device: &wgpu::Device,
    label: &str,
    size: (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

fn ms(d: std::time::Duration) -> f64 {
    d.as_secs_f64() * 1e3
}
