//! How the frame reaches the screen: at the cost of a copy where the surface takes copies. The
//! renderer writes its persistent buffer in the surface's byte order
//! (`rrm_core::render::PixelOrder`), so one `copy_buffer_to_texture` puts the image into the
//! surface texture as it is. A copy moves bytes: the buffer's sRGB-encoded bytes land unchanged
//! in a UNORM or an sRGB surface alike, as the screen shows them.

use rrm_core::render::PixelOrder;

/// How the image reaches the screen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Blit {
    /// Copies: the image, the panel and the marks' box into the surface texture.
    Copy,
    /// A fragment pass (display.rs): the surface takes no copies or has another format.
    Draw,
}

impl Blit {
    pub fn name(self) -> &'static str {
        match self {
            Blit::Copy => "copy",
            Blit::Draw => "draw",
        }
    }
}

/// The renderer's byte order for a surface `format`: its own where a copy can fill it.
pub fn order_for(format: wgpu::TextureFormat) -> Option<PixelOrder> {
    use wgpu::TextureFormat as F;
    match format {
        F::Rgba8Unorm | F::Rgba8UnormSrgb => Some(PixelOrder::Rgba),
        F::Bgra8Unorm | F::Bgra8UnormSrgb => Some(PixelOrder::Bgra),
        _ => None,
    }
}

/// How a frame gets onto a surface that does (`copy_in`) or does not take copies, in `format`.
pub fn plan(copy_in: bool, format: wgpu::TextureFormat) -> Blit {
    match copy_in && order_for(format).is_some() {
        true => Blit::Copy,
        false => Blit::Draw,
    }
}

/// The part of an image at `origin` (framebuffer pixels, not negative) of `size` that lies on a
/// target of `target` pixels: [x, y, w, h], or None when nothing of it does.
pub fn visible(origin: (u32, u32), size: (u32, u32), target: (u32, u32)) -> Option<[u32; 4]> {
    let w = size.0.min(target.0.saturating_sub(origin.0));
    let h = size.1.min(target.1.saturating_sub(origin.1));
    (w > 0 && h > 0).then_some([origin.0, origin.1, w, h])
}

/// Encodes the copy of the part of `pixels` (an image `width` pixels wide, rows packed) with
/// its top-left corner at `from` and `extent` pixels into `target` at `to`. One copy where the
/// rows are a multiple of 256 bytes (width % 64 == 0), as wgpu needs for a copy of several
/// rows; one copy per row otherwise (a single row needs no alignment).
pub fn copy_image(
    enc: &mut wgpu::CommandEncoder,
    pixels: &wgpu::Buffer,
    width: u32,
    from: (u32, u32),
    target: &wgpu::Texture,
    to: (u32, u32),
    extent: (u32, u32),
) {
    let stride = 4 * width;
    let dst = |row: u32| wgpu::TexelCopyTextureInfo {
        texture: target,
        mip_level: 0,
        origin: wgpu::Origin3d {
            x: to.0,
            y: to.1 + row,
            z: 0,
        },
        aspect: wgpu::TextureAspect::All,
    };
    let src = |row: u32, rows: u32| wgpu::TexelCopyBufferInfo {
        buffer: pixels,
        layout: wgpu::TexelCopyBufferLayout {
            offset: (u64::from(from.1 + row) * u64::from(width) + u64::from(from.0)) * 4,
            bytes_per_row: (rows > 1).then_some(stride),
            rows_per_image: None,
        },
    };
    let size = |rows: u32| wgpu::Extent3d {
        width: extent.0,
        height: rows,
        depth_or_array_layers: 1,
    };
    if stride.is_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) {
        enc.copy_buffer_to_texture(src(0, extent.1), dst(0), size(extent.1));
    } else {
        for row in 0..extent.1 {
            enc.copy_buffer_to_texture(src(row, 1), dst(row), size(1));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgpu::TextureFormat as F;

    #[test]
    fn copies_need_a_surface_that_takes_them_in_one_of_the_buffers_orders() {
        assert_eq!(plan(true, F::Bgra8Unorm), Blit::Copy);
        assert_eq!(plan(true, F::Rgba8UnormSrgb), Blit::Copy);
        assert_eq!(plan(false, F::Bgra8Unorm), Blit::Draw);
        assert_eq!(plan(true, F::Rgb10a2Unorm), Blit::Draw);
        assert_eq!(order_for(F::Bgra8UnormSrgb), Some(PixelOrder::Bgra));
    }

    #[test]
    fn the_copy_is_clipped_to_the_target() {
        assert_eq!(
            visible((300, 0), (320, 240), (800, 600)),
            Some([300, 0, 320, 240])
        );
        assert_eq!(
            visible((300, 0), (1920, 1080), (800, 600)),
            Some([300, 0, 500, 600])
        );
        assert_eq!(visible((800, 0), (320, 240), (800, 600)), None);
    }
}
