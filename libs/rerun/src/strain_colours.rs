//! Strain on the tracked mesh as vertex colours. Rerun has no colour map for meshes, so the
//! colours are computed here with vt-figure's maps and the report figures' scales
//! (`vt_report::standard_strain_maps`): a vertex of the Rerun mesh has the colour a triangle
//! of the same value has in `strain_exact.png`.
//!
//! The strain is per triangle; a vertex gets the area-weighted mean of its triangles' values
//! (then coloured), which keeps the mesh's topology (one colour row per tracked vertex) at the
//! price of smoothing over one ring of triangles.

use vt_figure::colorbar::ColourBar;
use vt_figure::{draw_colour_bar, draw_text, text_width, ColourScale, RgbImage, WHITE};
use vt_mesh::TriMesh;

use crate::RerunError;

/// Per-vertex values: the mean of the values of the triangles around each vertex, weighted
/// by the triangles' areas on `mesh`. Triangles with a NaN value or no area are left out; a
/// vertex without any triangle left gets NaN (shown grey).
pub fn vertex_average(mesh: &TriMesh, values: &[f64]) -> Result<Vec<f64>, RerunError> {
    if values.len() != mesh.triangles.len() {
        return Err(RerunError::content(
            "strain on the tracked mesh",
            format!("{} values for {} triangles", values.len(), mesh.triangles.len()),
        ));
    }
    let n = mesh.vertices.len();
    let (mut sum, mut weight) = (vec![0.0f64; n], vec![0.0f64; n]);
    for (t, (tri, &value)) in mesh.triangles.iter().zip(values).enumerate() {
        let area = mesh.triangle_area(t);
        if !(value.is_finite() && area > 0.0) {
            continue;
        }
        for &v in tri {
            sum[v as usize] += area * value;
            weight[v as usize] += area;
        }
    }
    Ok(sum.iter().zip(&weight).map(|(s, w)| if *w > 0.0 { s / w } else { f64::NAN }).collect())
}

/// The colour of each value on `scale` (vt-figure's map; NaN grey).
pub fn colours(values: &[f64], scale: &ColourScale) -> Vec<[u8; 3]> {
    values.iter().map(|&v| scale.colour(v)).collect()
}

/// Height of the coloured part of a colour bar (pixels).
const BAR_HEIGHT: usize = 240;
const MARGIN: usize = 8;

/// A colour bar as the report figures draw it (ticks in percent), with `title` above.
pub fn colour_bar_image(scale: &ColourScale, title: &str) -> RgbImage {
    let bar = ColourBar {
        scale: *scale,
        label_factor: 100.0,
        suffix: "%".into(),
        height: BAR_HEIGHT,
        bar_width: 16,
        text_scale: 2,
    };
    let title_height = 7 * 2 + 2 * MARGIN;
    let width = (MARGIN + bar.width() + MARGIN).max(text_width(title, 2) + 2 * MARGIN);
    let mut img = RgbImage::filled(width, title_height + BAR_HEIGHT + 2 * MARGIN, WHITE);
    draw_text(&mut img, MARGIN as i64, MARGIN as i64, title, [0, 0, 0], 2);
    draw_colour_bar(&mut img, (MARGIN + 1) as i64, title_height as i64, &bar);
    img
}

/// Where the coloured part of [`colour_bar_image`] starts: (x, y of its top row, rows).
pub fn colour_bar_area() -> (usize, usize, usize) {
    (MARGIN + 1, 7 * 2 + 2 * MARGIN, BAR_HEIGHT)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;
    use vt_figure::Colormap;

    fn two_triangles() -> TriMesh {
        let p = |x, y| Point3::new(x, y, 0.0);
        // T0 = (0,0) (2,0) (0,1): area 1; T1 = (2,0) (2,2) (0,1): area |(0,2)×(−2,1)|/2 = 2.
        TriMesh::new(vec![p(0.0, 0.0), p(2.0, 0.0), p(0.0, 1.0), p(2.0, 2.0)], vec![[0, 1, 2], [1, 3, 2]], 1).unwrap()
    }

    #[test]
    fn vertex_average_on_two_triangles_by_hand() {
        let mesh = two_triangles();
        let v = vertex_average(&mesh, &[0.1, 0.4]).unwrap();
        // v0 only T0, v3 only T1, v1 and v2 both: (1·0.1 + 2·0.4)/3 = 0.3.
        let expect = [0.1, 0.3, 0.3, 0.4];
        for (got, want) in v.iter().zip(expect) {
            assert!((got - want).abs() < 1e-15, "{v:?}");
        }
        // A NaN triangle is left out; a vertex with nothing left is NaN.
        let v = vertex_average(&mesh, &[f64::NAN, 0.4]).unwrap();
        assert!(v[0].is_nan());
        assert_eq!(&v[1..], &[0.4, 0.4, 0.4]);
        assert!(vertex_average(&mesh, &[0.1]).is_err());
    }

    #[test]
    fn range_ends_get_the_ends_of_the_report_maps() {
        let areal = [-0.05, 0.02, 0.1];
        let effective = [0.01, 0.2, 0.05];
        let magnitude = [0.03, 0.1, 0.3];
        let maps = vt_report::standard_strain_maps(&areal, &effective, &magnitude, "exact");
        assert_eq!(maps.len(), 3);
        for m in &maps {
            let c = colours(&[m.scale.min, m.scale.max, m.scale.max * 10.0], &m.scale);
            assert_eq!(c[0], m.scale.map.colour(0.0), "{}", m.title);
            assert_eq!(c[1], m.scale.map.colour(1.0), "{}", m.title);
            assert_eq!(c[2], c[1], "values beyond the range clamp to the end colour");
        }
        // The report's areal map is the diverging one over ±max|ε|: its ends are ColorBrewer's.
        assert_eq!(maps[0].scale.map, Colormap::Diverging);
        assert_eq!(colours(&[-0.1, 0.1], &maps[0].scale), vec![[5, 48, 97], [103, 0, 31]]);
        assert_eq!(colours(&[0.0, 0.3], &maps[2].scale), vec![[68, 1, 84], [253, 231, 37]]);
        assert_eq!(colours(&[f64::NAN], &maps[2].scale), vec![vt_figure::colormap::NO_VALUE]);
    }

    #[test]
    fn colour_bar_runs_from_the_map_end_at_the_top_to_its_start_at_the_bottom() {
        let scale = ColourScale::new(Colormap::Viridis, 0.0, 0.25).unwrap();
        let img = colour_bar_image(&scale, "GL magnitude");
        let (x, y, rows) = colour_bar_area();
        assert_eq!(img.pixel(x + 3, y), Colormap::Viridis.colour(1.0));
        assert_eq!(img.pixel(x + 3, y + rows - 1), Colormap::Viridis.colour(0.0));
    }
}
