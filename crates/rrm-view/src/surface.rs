//! The window's swapchain, configured so the frame can be copied into it (COPY_DST) and a
//! screenshot copied out of it (COPY_SRC) where the surface allows, and reconfigured when the
//! window changes or the swapchain goes out of date.

/// egui paints in gamma space, so it wants a UNORM target; an sRGB-only surface works too (egui
/// and the viewer's passes encode for it, copies need nothing).
fn pick_format(formats: &[wgpu::TextureFormat]) -> Option<wgpu::TextureFormat> {
    use wgpu::TextureFormat as F;
    formats
        .iter()
        .copied()
        .find(|f| matches!(f, F::Bgra8Unorm | F::Rgba8Unorm))
        .or_else(|| formats.first().copied())
}

pub struct Surface {
    surface: wgpu::Surface<'static>,
    pub config: wgpu::SurfaceConfiguration,
    /// The surface takes copies in (the frame) and out (screenshots).
    pub copy_in: bool,
    pub copy_out: bool,
    stale: bool,
}

impl Surface {
    pub fn new(
        surface: wgpu::Surface<'static>,
        adapter: &wgpu::Adapter,
        device: &wgpu::Device,
        size: (u32, u32),
        immediate: bool,
    ) -> Result<Self, String> {
        let caps = surface.get_capabilities(adapter);
        let format = pick_format(&caps.formats)
            .ok_or("the window's surface offers no format on this adapter")?;
        let wanted = wgpu::TextureUsages::COPY_DST | wgpu::TextureUsages::COPY_SRC;
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | (caps.usages & wanted);
        let mode = |m| caps.present_modes.contains(&m).then_some(m);
        let present_mode = match immediate {
            true => mode(wgpu::PresentMode::Immediate).unwrap_or(wgpu::PresentMode::AutoNoVsync),
            false => wgpu::PresentMode::AutoVsync,
        };
        let (width, height) = (size.0.max(1), size.1.max(1));
        let config = wgpu::SurfaceConfiguration {
            usage,
            format,
            present_mode,
            desired_maximum_frame_latency: 1,
            view_formats: Vec::new(),
            ..surface
                .get_default_config(adapter, width, height)
                .ok_or("the window's surface is not supported by this adapter")?
        };
        surface.configure(device, &config);
        Ok(Surface {
            surface,
            copy_in: usage.contains(wgpu::TextureUsages::COPY_DST),
            copy_out: usage.contains(wgpu::TextureUsages::COPY_SRC),
            config,
            stale: false,
        })
    }

    pub fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    /// Follows the window's new size (a minimised window has none: nothing changes).
    pub fn resize(&mut self, size: (u32, u32)) {
        if size.0 > 0 && size.1 > 0 && size != self.size() {
            (self.config.width, self.config.height) = size;
            self.stale = true;
        }
    }

    /// The texture to draw the next frame into; None when there is none to have now (the frame
    /// is skipped: a timeout, an occluded window, a swapchain being rebuilt).
    pub fn acquire(&mut self, device: &wgpu::Device) -> Option<wgpu::SurfaceTexture> {
        if std::mem::take(&mut self.stale) {
            self.surface.configure(device, &self.config);
        }
        match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) => Some(t),
            wgpu::CurrentSurfaceTexture::Suboptimal(t) => {
                self.stale = true;
                Some(t)
            }
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.stale = true;
                None
            }
            wgpu::CurrentSurfaceTexture::Timeout
            | wgpu::CurrentSurfaceTexture::Occluded
            | wgpu::CurrentSurfaceTexture::Validation => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgpu::TextureFormat as F;

    #[test]
    fn a_unorm_format_is_preferred_and_an_srgb_one_taken_when_alone() {
        let f = [F::Bgra8UnormSrgb, F::Bgra8Unorm];
        assert_eq!(pick_format(&f), Some(F::Bgra8Unorm));
        assert_eq!(pick_format(&[F::Rgba8UnormSrgb]), Some(F::Rgba8UnormSrgb));
        assert_eq!(pick_format(&[]), None);
    }
}
