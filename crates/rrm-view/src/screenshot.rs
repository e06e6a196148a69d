//! The window's contents as PNG (S, and `--screenshot`): the surface texture (or a texture the
//! frame was drawn into again) copied back after everything is in it, before it is presented.

use rrm_core::gpu::Gpu;
use std::path::Path;

/// An RGBA8 image: width, height, rows.
pub type Image = (u32, u32, Vec<u8>);

/// A texture's readback: rows padded to wgpu's copy alignment.
pub struct Capture {
    buffer: wgpu::Buffer,
    size: (u32, u32),
    padded: u32,
    bgra: bool,
}

impl Capture {
    /// Encodes the copy of `texture` (all of it) into a new readback buffer.
    pub fn texture(
        device: &wgpu::Device,
        enc: &mut wgpu::CommandEncoder,
        texture: &wgpu::Texture,
    ) -> Capture {
        let size = (texture.width(), texture.height());
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded = (4 * size.0).div_ceil(align) * align;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("screenshot"),
            size: u64::from(padded) * u64::from(size.1),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        enc.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: None,
                },
            },
            texture.size(),
        );
        let bgra = matches!(
            texture.format(),
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
        );
        Capture {
            buffer,
            size,
            padded,
            bgra,
        }
    }

    /// After the copy was submitted: the image as RGBA8 rows. The bytes are the target's own
    /// (sRGB-encoded in a UNORM and in an sRGB target alike), only reordered from BGRA.
    pub fn read(&self, gpu: &Gpu) -> Result<Image, String> {
        let bytes = u64::from(self.padded) * u64::from(self.size.1);
        let raw = gpu
            .read_buffer(&self.buffer, bytes)
            .map_err(|e| format!("reading the screenshot back: {e}"))?;
        let row = 4 * self.size.0 as usize;
        let mut out = Vec::with_capacity(row * self.size.1 as usize);
        for r in raw.chunks_exact(self.padded as usize) {
            out.extend_from_slice(&r[..row]);
        }
        for p in out.chunks_exact_mut(4) {
            if self.bgra {
                p.swap(0, 2);
            }
            // The window is opaque: its alpha bytes (the buffer's, egui's) are not what is seen.
            p[3] = 255;
        }
        Ok((self.size.0, self.size.1, out))
    }
}

/// Writes an RGBA8 image to `path` through a temporary file and a rename, so a reader polling
/// for the file never sees half of it.
pub fn save_png(path: &Path, (w, h, rgba): &Image) -> Result<(), String> {
    let err =
        |e: &dyn std::fmt::Display| format!("cannot write the screenshot {}: {e}", path.display());
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".part");
    let tmp = std::path::PathBuf::from(tmp);
    {
        let f = std::fs::File::create(&tmp).map_err(|e| err(&e))?;
        let mut enc = png::Encoder::new(std::io::BufWriter::new(f), *w, *h);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        // One filter for every row keeps the file readable by `rrm.png.read_png` (numpy only).
        enc.set_filter(png::Filter::Up);
        let mut wr = enc.write_header().map_err(|e| err(&e))?;
        wr.write_image_data(rgba).map_err(|e| err(&e))?;
        wr.finish().map_err(|e| err(&e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| err(&e))
}
