//! Preview PNGs: three orthogonal mid-slices side by side, windowed grayscale, with
//! label contours in colour. For eyeballing phantoms and results, not for measuring.
//!
//! Layout, left to right: axial (k fixed; columns i, rows j with the highest j on
//! top), coronal (j fixed; columns i, rows k, highest k on top), sagittal (i fixed;
//! columns j, rows k, highest k on top), 4 black pixels apart. Pixels are square with
//! the grid's smallest spacing, so anisotropic voxels keep their physical aspect;
//! image and labels are resampled by nearest neighbour. The slices cross at the
//! centroid of the first overlay's labels, or at the grid centre without labels.
//!
//! Contours: a pixel of label l ≠ 0 is drawn when one of its 4 neighbours in the
//! panel has another label or lies outside the panel. Within one overlay label l gets
//! a fixed shade of the overlay colour: l = 1, 4, 7… the colour itself; 2, 5, … the
//! colour halfway to white; 3, 6, … the colour at half brightness. Later overlays are
//! drawn over earlier ones.
//!
//! [`with_legend`] adds a strip below with a colour swatch and a name per overlay;
//! [`auto_window`] picks a grey window from the image's percentiles.

use std::path::Path;

use vt_volume::{GrayVolume, LabelVolume, GRID_TOLERANCE_MM};

use crate::font::{draw_text, text_width, GLYPH_HEIGHT};
use crate::{write_png, FigureError, RgbImage, BLACK, WHITE};

const GAP: usize = 4;

/// Writes the preview PNG to `path` atomically (temporary file in the same directory,
/// then rename). `window` = (value shown black, value shown white).
pub fn render_preview(
    image: &GrayVolume,
    overlays: &[(&LabelVolume, [u8; 3])],
    window: (f32, f32),
    path: &Path,
) -> Result<(), FigureError> {
    let rgb = preview_image(image, overlays, window)?;
    write_png(&rgb, path)
}

/// The preview as pixels (what [`render_preview`] writes).
pub fn preview_image(
    image: &GrayVolume,
    overlays: &[(&LabelVolume, [u8; 3])],
    window: (f32, f32),
) -> Result<RgbImage, FigureError> {
    let (lo, hi) = window;
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(FigureError::Parameter {
            name: "window",
            value: format!("({lo}, {hi})"),
            expected: "finite (black, white) with black < white",
        });
    }
    for (n, (labels, _)) in overlays.iter().enumerate() {
        if !labels.geometry().same_grid(image.geometry(), GRID_TOLERANCE_MM) {
            return Err(FigureError::Grid(format!("overlay {n} is on another grid than the image")));
        }
    }
    let centre = slice_centre(image, overlays);
    let panels = panels(image, centre);
    let width = panels.iter().map(|p| p.width).sum::<usize>() + GAP * (panels.len() - 1);
    let height = panels.iter().map(|p| p.height).max().unwrap_or(0);
    let mut out = RgbImage::filled(width, height, BLACK);
    let mut x0 = 0;
    for panel in &panels {
        for y in 0..panel.height {
            for x in 0..panel.width {
                let g = window_grey(*image.data().get(panel.voxel[y * panel.width + x]).unwrap_or(&lo), lo, hi);
                out.set((x0 + x) as i64, y as i64, [g; 3]);
            }
        }
        for (labels, colour) in overlays {
            let l: Vec<u16> = panel.voxel.iter().map(|&v| labels.data()[v]).collect();
            for y in 0..panel.height {
                for x in 0..panel.width {
                    if is_contour(&l, panel.width, panel.height, x, y) {
                        out.set((x0 + x) as i64, y as i64, shade(*colour, l[y * panel.width + x]));
                    }
                }
            }
        }
        x0 += panel.width + GAP;
    }
    Ok(out)
}

/// Grey level of a value in a window: 255·(v − lo)/(hi − lo), clamped, rounded.
pub fn window_grey(v: f32, lo: f32, hi: f32) -> u8 {
    let t = ((v as f64 - lo as f64) / (hi as f64 - lo as f64)).clamp(0.0, 1.0);
    (255.0 * t).round() as u8
}

/// The overlay colour shade for label `l` (see the module doc).
pub fn shade(c: [u8; 3], l: u16) -> [u8; 3] {
    match l % 3 {
        1 => c,
        2 => c.map(|v| v + (255 - v) / 2),
        _ => c.map(|v| v / 2),
    }
}

fn is_contour(l: &[u16], w: usize, h: usize, x: usize, y: usize) -> bool {
    let v = l[y * w + x];
    if v == 0 {
        return false;
    }
    if x == 0 || y == 0 || x + 1 == w || y + 1 == h {
        return true;
    }
    [l[y * w + x - 1], l[y * w + x + 1], l[(y - 1) * w + x], l[(y + 1) * w + x]].iter().any(|&n| n != v)
}

/// Voxel where the three slices cross.
fn slice_centre(image: &GrayVolume, overlays: &[(&LabelVolume, [u8; 3])]) -> [usize; 3] {
    let g = image.geometry();
    let mid = g.dims.map(|d| (d - 1) / 2);
    let Some(centroid) = overlays.first().and_then(|(labels, _)| labels.labelled_centroid_ijk()) else { return mid };
    [0, 1, 2].map(|a| (centroid[a].round() as usize).min(g.dims[a] - 1))
}

/// One slice: for each pixel (row-major), the linear voxel index it shows.
struct Panel {
    width: usize,
    height: usize,
    voxel: Vec<usize>,
}

fn panels(image: &GrayVolume, c: [usize; 3]) -> Vec<Panel> {
    let g = image.geometry();
    let sp = [g.spacing.x, g.spacing.y, g.spacing.z];
    let pixel = sp.iter().cloned().fold(f64::INFINITY, f64::min);
    let n_px = |a: usize| ((g.dims[a] as f64 * sp[a] / pixel).round() as usize).max(1);
    // Voxel index along axis `a` shown at pixel `p` (flipped: first pixel = last voxel).
    let at = |a: usize, p: usize, flip: bool| {
        let v = (((p as f64 + 0.5) * pixel / sp[a]).floor() as usize).min(g.dims[a] - 1);
        if flip {
            g.dims[a] - 1 - v
        } else {
            v
        }
    };
    // (column axis, row axis, fixed axis)
    [(0, 1, 2), (0, 2, 1), (1, 2, 0)]
        .iter()
        .map(|&(col, row, fixed)| {
            let (width, height) = (n_px(col), n_px(row));
            let mut voxel = Vec::with_capacity(width * height);
            for y in 0..height {
                for x in 0..width {
                    let mut ijk = [0usize; 3];
                    ijk[col] = at(col, x, false);
                    ijk[row] = at(row, y, true);
                    ijk[fixed] = c[fixed];
                    voxel.push(g.index(ijk[0], ijk[1], ijk[2]));
                }
            }
            Panel { width, height, voxel }
        })
        .collect()
}

/// Grey window (value shown black, value shown white) from the 1st and 99th
/// percentiles of the finite values, sampled on a fixed stride of at most ~65 536
/// voxels (deterministic). A constant or empty image gets (v − 1, v + 1).
pub fn auto_window(image: &GrayVolume) -> (f32, f32) {
    let data = image.data();
    let stride = (data.len() / 65_536).max(1);
    let mut sample: Vec<f32> = data.iter().step_by(stride).copied().filter(|v| v.is_finite()).collect();
    if sample.is_empty() {
        return (-1.0, 1.0);
    }
    sample.sort_by(f32::total_cmp);
    let at = |q: f64| sample[((sample.len() - 1) as f64 * q).round() as usize];
    let (lo, hi) = (at(0.01), at(0.99));
    if lo < hi {
        (lo, hi)
    } else {
        (lo - 1.0, lo + 1.0)
    }
}

/// `img` with a legend strip below: per entry a filled swatch in its colour and the
/// name in white, left to right, on black. Font scale `text_scale`.
pub fn with_legend(img: &RgbImage, entries: &[(&str, [u8; 3])], text_scale: usize) -> RgbImage {
    let s = text_scale.max(1);
    let row_height = (GLYPH_HEIGHT + 4) * s;
    let swatch = GLYPH_HEIGHT * s;
    let entry_width = |name: &str| swatch + 2 * s + text_width(name, s) + 4 * GAP * s;
    let legend_width: usize = entries.iter().map(|(n, _)| entry_width(n)).sum::<usize>() + GAP;
    let width = img.width.max(legend_width);
    let height = img.height + if entries.is_empty() { 0 } else { row_height + GAP };
    let mut out = RgbImage::filled(width, height, BLACK);
    out.blit(img, 0, 0);
    let y = (img.height + GAP + 2 * s) as i64;
    let mut x = GAP as i64;
    for (name, colour) in entries {
        out.fill_rect(x, y, swatch as i64, swatch as i64, *colour);
        draw_text(&mut out, x + (swatch + 2 * s) as i64, y, name, WHITE, s);
        x += entry_width(name) as i64;
    }
    out
}

#[cfg(test)]
#[path = "slices_tests.rs"]
mod tests;
