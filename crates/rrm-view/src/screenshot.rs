//! The window's contents as PNG (S, and `--screenshot`).

use eframe::egui::ColorImage;
use std::path::Path;

/// Writes `img` to `path` through a temporary file and a rename, so a reader polling for the
/// file never sees half of it.
pub fn save_png(path: &Path, img: &ColorImage) -> Result<(), String> {
    let err =
        |e: &dyn std::fmt::Display| format!("cannot write the screenshot {}: {e}", path.display());
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".part");
    let tmp = std::path::PathBuf::from(tmp);
    {
        let f = std::fs::File::create(&tmp).map_err(|e| err(&e))?;
        let (w, h) = (img.size[0] as u32, img.size[1] as u32);
        let mut enc = png::Encoder::new(std::io::BufWriter::new(f), w, h);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        // One filter for every row keeps the file readable by `rrm.png.read_png` (numpy only).
        enc.set_filter(png::Filter::Up);
        let mut wr = enc.write_header().map_err(|e| err(&e))?;
        let bytes: Vec<u8> = img
            .pixels
            .iter()
            .flat_map(|c| c.to_srgba_unmultiplied())
            .collect();
        wr.write_image_data(&bytes).map_err(|e| err(&e))?;
        wr.finish().map_err(|e| err(&e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| err(&e))
}
