//! The PNG figures of a case and of a cohort:
//! - strain maps of the closed valve seen from the aorta (per-triangle colour, colour bar
//!   in percent; areal strain on the diverging map centred at 0, magnitude and effective
//!   strain on viridis from 0);
//! - mid-slices of the closed frame with the contours of several segmentations and a legend;
//! - the paper's Fig. 7: per group, one bar per leaflet (mean of the cases' means), the
//!   min–max range and each case's mean, for areal, magnitude and effective strain.

use std::path::Path;

use vt_figure::colorbar::ColourBar;
use vt_figure::mesh_view::triangle_colours;
use vt_figure::{
    draw_colour_bar, draw_text, render_bar_chart, render_mesh, stack_horizontally, text_width, upscale, write_png, Bar,
    BarChart, Colormap, ColourScale, MeshView, RgbImage, Series, View, WHITE,
};
use vt_mesh::TriMesh;
use vt_volume::{GrayVolume, LabelVolume};

use crate::cohort::MEASURES;
use crate::format::group_name;
use crate::{Cohort, ReportError};

/// Side of the square mesh view in a strain map (pixels).
pub(crate) const MESH_SIZE: usize = 420;
/// Height of the title band above the mesh view.
pub(crate) const TITLE_HEIGHT: usize = 30;
const MARGIN: usize = 10;
const BAR_HEIGHT: usize = 300;

/// One strain map: a title, one value per triangle (fractions) and the colour scale.
#[derive(Debug, Clone, PartialEq)]
pub struct StrainMap<'a> {
    pub title: String,
    pub values: &'a [f64],
    pub scale: ColourScale,
}

/// The share of triangles whose colour is not clamped: the colour range ends at this
/// quantile of the values, so a few degenerate triangles (registration noise at a
/// commissure) do not wash out the map; values beyond show the end colour.
const SCALE_QUANTILE: f64 = 0.98;

/// The scale for a strain: signed (areal) → diverging over ±q(|v|) (white = 0); otherwise
/// viridis over [0, q(v)] (at least 1e-6 wide), q the [`SCALE_QUANTILE`] (nearest rank).
pub fn strain_scale(values: &[f64], signed: bool) -> ColourScale {
    let mut finite: Vec<f64> =
        values.iter().filter(|v| v.is_finite()).map(|&v| if signed { v.abs() } else { v.max(0.0) }).collect();
    finite.sort_by(f64::total_cmp);
    let rank = ((SCALE_QUANTILE * finite.len() as f64).ceil() as usize).clamp(1, finite.len().max(1));
    let end = finite.get(rank - 1).copied().unwrap_or(0.0).max(1e-6);
    if signed {
        ColourScale { map: Colormap::Diverging, min: -end, max: end }
    } else {
        ColourScale { map: Colormap::Viridis, min: 0.0, max: end }
    }
}

/// The case figure's three maps in the paper's order (areal, effective, magnitude) with
/// titles naming the `mode`: areal on the diverging map over ±q(|ε_A|); effective and
/// magnitude on viridis over one shared [0, max] so their colours compare.
pub fn standard_strain_maps<'a>(
    areal: &'a [f64],
    effective: &'a [f64],
    gl_magnitude: &'a [f64],
    mode: &str,
) -> Vec<StrainMap<'a>> {
    let both: Vec<f64> = effective.iter().chain(gl_magnitude).copied().collect();
    let shared = strain_scale(&both, false);
    vec![
        StrainMap { title: format!("Areal strain ({mode})"), values: areal, scale: strain_scale(areal, true) },
        StrainMap { title: format!("Effective strain ({mode})"), values: effective, scale: shared },
        StrainMap { title: format!("GL magnitude ({mode})"), values: gl_magnitude, scale: shared },
    ]
}

/// One strain map as pixels: title, the mesh from the aortic side, the colour bar.
pub fn strain_map_image(mesh: &TriMesh, map: &StrainMap) -> Result<RgbImage, ReportError> {
    strain_map_image_from(mesh, map, View::from_aortic_side(mesh))
}

/// One strain map as pixels, seen along `view`.
pub fn strain_map_image_from(mesh: &TriMesh, map: &StrainMap, view: View) -> Result<RgbImage, ReportError> {
    let colours = triangle_colours(map.values, &map.scale);
    if colours.len() != mesh.triangles.len() {
        return Err(ReportError::Input {
            what: format!("strain map '{}'", map.title),
            message: format!("{} values for {} triangles", map.values.len(), mesh.triangles.len()),
        });
    }
    let look = MeshView { width: MESH_SIZE, height: MESH_SIZE, margin: MARGIN, view, background: WHITE };
    let view = render_mesh(mesh, &colours, &look)?;
    let bar = ColourBar {
        scale: map.scale,
        label_factor: 100.0,
        suffix: "%".into(),
        height: BAR_HEIGHT,
        bar_width: 16,
        text_scale: 2,
    };
    let width = MARGIN + MESH_SIZE + 2 * MARGIN + bar.width() + MARGIN;
    let mut img = RgbImage::filled(width, TITLE_HEIGHT + MESH_SIZE + MARGIN, WHITE);
    let title_x = (width as i64 - text_width(&map.title, 2) as i64) / 2;
    draw_text(&mut img, title_x.max(0), 8, &map.title, [0, 0, 0], 2);
    img.blit(&view, MARGIN as i64, TITLE_HEIGHT as i64);
    let bar_y = TITLE_HEIGHT + (MESH_SIZE - BAR_HEIGHT) / 2;
    draw_colour_bar(&mut img, (MARGIN + MESH_SIZE + 2 * MARGIN) as i64, bar_y as i64, &bar);
    Ok(img)
}

/// Writes one strain map PNG (atomically).
pub fn strain_map_png(
    path: &Path,
    mesh: &TriMesh,
    values: &[f64],
    title: &str,
    scale: ColourScale,
) -> Result<(), ReportError> {
    let img = strain_map_image(mesh, &StrainMap { title: title.into(), values, scale })?;
    Ok(write_png(&img, path)?)
}

/// Writes several strain maps of one mesh side by side in one PNG (e.g. areal,
/// effective, magnitude).
pub fn strain_maps_png(path: &Path, mesh: &TriMesh, maps: &[StrainMap]) -> Result<(), ReportError> {
    let panels = maps.iter().map(|m| strain_map_image(mesh, m)).collect::<Result<Vec<_>, _>>()?;
    Ok(write_png(&stack_horizontally(&panels, WHITE), path)?)
}

/// Writes the closed frame's three orthogonal mid-slices with the contours of each
/// overlay (name, labels, colour) and a legend. The slices cross at the centroid of the
/// first overlay's labels (pass the manual or proposed segmentation first); grey window
/// from the image's 1st–99th percentiles; enlarged to at least ~600 pixels wide.
pub fn contour_slices_png(
    path: &Path,
    image: &GrayVolume,
    overlays: &[(&str, &LabelVolume, [u8; 3])],
) -> Result<(), ReportError> {
    let labels: Vec<(&LabelVolume, [u8; 3])> = overlays.iter().map(|(_, l, c)| (*l, *c)).collect();
    let slices = vt_figure::preview_image(image, &labels, vt_figure::auto_window(image))?;
    let factor = (600 / slices.width.max(1)).max(1);
    let names: Vec<(&str, [u8; 3])> = overlays.iter().map(|(n, _, c)| (*n, *c)).collect();
    let img = vt_figure::with_legend(&upscale(&slices, factor), &names, 2);
    Ok(write_png(&img, path)?)
}

/// Leaflet bar colours: L red, N green, R blue (ColorBrewer Set1), others after.
fn leaflet_colour(leaflet: &str, n: usize) -> [u8; 3] {
    const OTHERS: [[u8; 3]; 4] = [[152, 78, 163], [255, 127, 0], [166, 86, 40], [247, 129, 191]];
    match leaflet {
        "L" => [228, 26, 28],
        "N" => [77, 175, 74],
        "R" => [55, 126, 184],
        _ => OTHERS[n % OTHERS.len()],
    }
}

/// The Fig. 7 chart of one measure and mode.
pub(crate) fn strain_chart(cohort: &Cohort, mode: &str, measure: &str) -> BarChart {
    let groups = cohort.group_names();
    let leaflets = cohort.leaflets();
    let series =
        leaflets.iter().enumerate().map(|(n, l)| Series { name: l.clone(), colour: leaflet_colour(l, n) }).collect();
    let bars = cohort
        .leaflet_strain
        .iter()
        .filter(|b| b.mode == mode && b.measure == measure)
        .filter_map(|b| {
            Some(Bar {
                category: groups.iter().position(|g| *g == b.group)?,
                series: leaflets.iter().position(|l| *l == b.leaflet)?,
                value: b.mean,
                range: Some((b.min, b.max)),
                points: b.cases.iter().map(|c| c.value).collect(),
            })
        })
        .collect();
    let title = match measure {
        "areal" => "Areal strain",
        "gl_magnitude" => "Green-Lagrange magnitude",
        _ => "Effective strain",
    };
    BarChart {
        title: format!("{title} ({mode})"),
        value_factor: 100.0,
        unit: "%".into(),
        categories: groups.iter().map(|g| group_name(g)).collect(),
        series,
        bars,
        width: 600,
        height: 400,
        text_scale: 2,
    }
}

/// Writes the Fig. 7-like figure of `mode` ("exact" or "paper"): areal, magnitude and
/// effective strain panels side by side.
pub fn strain_figure_png(path: &Path, cohort: &Cohort, mode: &str) -> Result<(), ReportError> {
    let panels =
        MEASURES.iter().map(|m| render_bar_chart(&strain_chart(cohort, mode, m))).collect::<Result<Vec<_>, _>>()?;
    Ok(write_png(&stack_horizontally(&panels, WHITE), path)?)
}

#[cfg(test)]
#[path = "figures_tests.rs"]
mod tests;
