use nalgebra::Point3;
use vt_volume::Geometry;

use super::*;
use crate::test_support::cohort;

fn decode(path: &Path) -> RgbImage {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    RgbImage { width: info.width as usize, height: info.height as usize, pixels: buf }
}

/// The square [0, 10]² at z = 0, normals +z (aortic side up): triangle 0 lower right, 1 upper left.
fn flat_valve() -> TriMesh {
    let v = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)].map(|(x, y)| Point3::new(x, y, 0.0));
    TriMesh::new(v.to_vec(), vec![[0, 1, 2], [0, 2, 3]], 1).unwrap()
}

#[test]
fn strain_map_of_a_flat_valve_from_the_aorta_has_the_value_colours_and_bar() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("areal.png");
    let scale = ColourScale::new(Colormap::Viridis, 0.0, 0.4).unwrap();
    strain_map_png(&path, &flat_valve(), &[0.1, 0.3], "Effective strain", scale).unwrap();
    let img = decode(&path);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    // Mesh view: 10 mm over 400 pixels, x = 10 + 40u, y = 410 − 40v, placed at (10, 30).
    let at =
        |u: f64, v: f64| img.pixel(MARGIN + (10.0 + 40.0 * u) as usize, TITLE_HEIGHT + (410.0 - 40.0 * v) as usize);
    assert_eq!(at(7.5, 2.5), Colormap::Viridis.colour(0.25));
    assert_eq!(at(2.5, 7.5), Colormap::Viridis.colour(0.75));
    assert_eq!(img.pixel(MARGIN + 2, TITLE_HEIGHT + 2), WHITE, "outside the valve");
    // Colour bar: top row = value 0.4 = the map's end, bottom row = 0 = its start.
    let (bx, by) = (MARGIN + MESH_SIZE + 2 * MARGIN + 5, TITLE_HEIGHT + (MESH_SIZE - BAR_HEIGHT) / 2);
    assert_eq!(img.pixel(bx, by), Colormap::Viridis.colour(1.0));
    assert_eq!(img.pixel(bx, by + BAR_HEIGHT - 1), Colormap::Viridis.colour(0.0));
    // The title is drawn in black somewhere in the title band.
    assert!((0..img.width).any(|x| img.pixel(x, 10) == [0, 0, 0]));
    // Seen from below (the ventricle) the picture is mirrored left–right.
    let map = StrainMap { title: String::new(), values: &[0.1, 0.3], scale };
    let below =
        strain_map_image_from(&flat_valve(), &map, View { direction: [0.0, 0.0, 1.0], up: [0.0, 1.0, 0.0] }).unwrap();
    let at_below =
        |u: f64, v: f64| below.pixel(MARGIN + (410.0 - 40.0 * u) as usize, TITLE_HEIGHT + (410.0 - 40.0 * v) as usize);
    assert_eq!(at_below(7.5, 2.5), Colormap::Viridis.colour(0.25));
    assert_eq!(at_below(2.5, 7.5), Colormap::Viridis.colour(0.75));
    let err = strain_map_png(&path, &flat_valve(), &[0.1], "x", scale).unwrap_err();
    assert!(err.to_string().contains("1 values for 2 triangles"), "{err}");
}

#[test]
fn strain_scales_and_panel_rows() {
    let s = strain_scale(&[-0.05, 0.2], true);
    assert_eq!((s.map, s.min, s.max), (Colormap::Diverging, -0.2, 0.2));
    let u = strain_scale(&[0.05, 0.3, f64::NAN], false);
    assert_eq!((u.map, u.min, u.max), (Colormap::Viridis, 0.0, 0.3));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("maps.png");
    let values = [0.1, -0.1];
    let maps: Vec<StrainMap> = ["Areal", "Effective", "Magnitude"]
        .iter()
        .map(|t| StrainMap { title: t.to_string(), values: &values, scale: strain_scale(&values, true) })
        .collect();
    strain_maps_png(&path, &flat_valve(), &maps).unwrap();
    let one = strain_map_image(&flat_valve(), &maps[0]).unwrap();
    let img = decode(&path);
    assert_eq!((img.width, img.height), (3 * one.width + 8, one.height));
    // Diverging map: +0.1 of ±0.1 is the red end, −0.1 the blue end.
    assert_eq!(img.pixel(MARGIN + 310, TITLE_HEIGHT + 310), Colormap::Diverging.colour(1.0));
    assert_eq!(img.pixel(MARGIN + 110, TITLE_HEIGHT + 110), Colormap::Diverging.colour(0.0));
}

#[test]
fn strain_scale_ends_at_the_98th_percentile() {
    // 0.00, 0.01, …, 0.99 and one outlier: rank ceil(0.98 · 101) = 99 → 0.98.
    let mut values: Vec<f64> = (0..100).map(|i| i as f64 / 100.0).collect();
    values.push(50.0);
    let u = strain_scale(&values, false);
    assert_eq!((u.min, u.max), (0.0, 0.98));
    let negated: Vec<f64> = values.iter().map(|v| -v).collect();
    let s = strain_scale(&negated, true);
    assert_eq!((s.min, s.max), (-0.98, 0.98));
}

#[test]
fn standard_maps_share_one_scale_for_effective_and_magnitude() {
    let (areal, effective, magnitude) = ([-0.3, 0.1], [0.05, 0.2], [0.1, 0.25]);
    let maps = standard_strain_maps(&areal, &effective, &magnitude, "exact");
    let titles: Vec<&str> = maps.iter().map(|m| m.title.as_str()).collect();
    assert_eq!(titles, ["Areal strain (exact)", "Effective strain (exact)", "GL magnitude (exact)"]);
    assert_eq!((maps[0].scale.map, maps[0].scale.min, maps[0].scale.max), (Colormap::Diverging, -0.3, 0.3));
    for m in &maps[1..] {
        assert_eq!((m.scale.map, m.scale.min, m.scale.max), (Colormap::Viridis, 0.0, 0.25));
    }
}

#[test]
fn contour_slices_show_each_overlay_and_a_legend() {
    let g = Geometry::new([12, 12, 12], [1.0; 3], [0.0; 3]).unwrap();
    let image = GrayVolume::from_vec(g.clone(), (0..g.len()).map(|i| (i % 7) as f32).collect()).unwrap();
    let boxed = |lo: usize, hi: usize| {
        let data = (0..g.len()).map(|i| u16::from(g.ijk(i).iter().all(|&c| (lo..=hi).contains(&c)))).collect();
        LabelVolume::from_vec(g.clone(), data).unwrap()
    };
    let (manual, proposed) = (boxed(3, 8), boxed(4, 7));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("slices.png");
    let (red, green) = ([255, 0, 0], [0, 200, 0]);
    contour_slices_png(&path, &image, &[("manual", &manual, red), ("proposed", &proposed, green)]).unwrap();
    let img = decode(&path);
    // Three 12-pixel panels with two 4-pixel gaps = 44, enlarged 600/44 = 13 times.
    assert_eq!(img.width, 44 * 13);
    let count = |c: [u8; 3]| img.pixels.chunks(3).filter(|p| *p == c).count();
    assert!(count(red) > 0 && count(green) > 0);
    // The legend's swatches: 14 × 14 pixels each at text scale 2, below the slices.
    let slices_height = 12 * 13;
    assert!((slices_height..img.height).any(|y| img.pixel(4, y) == red));
    assert!(contour_slices_png(
        &path,
        &image,
        &[("x", &boxed(0, 1).with_geometry(Geometry::new([12, 12, 12], [2.0; 3], [0.0; 3]).unwrap()).unwrap(), red)]
    )
    .is_err());
}

#[test]
fn fig7_chart_has_one_bar_per_group_and_leaflet() {
    let c = cohort();
    let chart = strain_chart(&c, "exact", "areal");
    assert_eq!(chart.categories, ["Adult trileaflet", "Adult bicuspid", "Pediatric"]);
    let names: Vec<&str> = chart.series.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["L", "N", "R"]);
    assert_eq!(chart.bars.len(), 9);
    let tri_l = chart.bars.iter().find(|b| b.category == 0 && b.series == 0).unwrap();
    assert!((tri_l.value - 0.07).abs() < 1e-15);
    assert_eq!(tri_l.points.len(), 3);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("strain.png");
    strain_figure_png(&path, &c, "exact").unwrap();
    let img = decode(&path);
    assert_eq!((img.width, img.height), (3 * 600 + 8, 400));
    assert!(img.pixels.chunks(3).any(|p| p == [228, 26, 28]), "L bars in red");
}
