//! 8-bit RGB PNG encoding and atomic writing.

use std::path::Path;

use crate::{FigureError, RgbImage};

/// The PNG bytes of `img` (8-bit RGB). `path` only names the destination in errors.
pub fn encode_png(img: &RgbImage, path: &Path) -> Result<Vec<u8>, FigureError> {
    let fail = |message: String| FigureError::Output { path: path.to_path_buf(), message };
    if img.width == 0 || img.height == 0 || img.pixels.len() != 3 * img.width * img.height {
        return Err(fail(format!(
            "cannot encode a {}×{} image with {} bytes (expected a non-empty image with 3 bytes per pixel)",
            img.width,
            img.height,
            img.pixels.len()
        )));
    }
    let (w, h) = (u32::try_from(img.width), u32::try_from(img.height));
    let (Ok(w), Ok(h)) = (w, h) else {
        return Err(fail(format!("image {}×{} is too large for PNG", img.width, img.height)));
    };
    let mut encoded = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut encoded, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(|e| fail(format!("PNG header: {e}")))?;
        writer.write_image_data(&img.pixels).map_err(|e| fail(format!("PNG data: {e}")))?;
        writer.finish().map_err(|e| fail(format!("PNG end: {e}")))?;
    }
    Ok(encoded)
}

/// Writes `img` as an 8-bit RGB PNG, atomically (temporary file in the destination
/// directory, then rename).
pub fn write_png(img: &RgbImage, path: &Path) -> Result<(), FigureError> {
    let encoded = encode_png(img, path)?;
    vt_atomic_file::write_bytes(path, &encoded)
        .map_err(|e| FigureError::Output { path: path.to_path_buf(), message: e.to_string() })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_round_trips_through_the_png_decoder_and_leaves_no_temporary_file() {
        let mut img = RgbImage::filled(7, 3, [1, 2, 3]);
        img.set(6, 2, [250, 128, 0]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.png");
        write_png(&img, &path).unwrap();
        let decoder = png::Decoder::new(std::fs::File::open(&path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height, info.color_type), (7, 3, png::ColorType::Rgb));
        assert_eq!(&buf[..info.buffer_size()], &img.pixels[..]);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        let empty = RgbImage::filled(0, 5, [0; 3]);
        assert!(matches!(write_png(&empty, &path), Err(FigureError::Output { .. })));
        let missing_dir = dir.path().join("no/such/dir/a.png");
        assert!(matches!(write_png(&img, &missing_dir), Err(FigureError::Output { .. })));
    }
}
