use vt_volume::{Geometry, GrayVolume, LabelVolume};

use super::*;

/// 20 × 30 × 10 voxels of 1 × 1 × 2 mm. Image value = i (0..19). A label-2 box
/// over i 5..=9, j 10..=19, k 3..=6.
fn volumes() -> (GrayVolume, LabelVolume) {
    let g = Geometry::new([20, 30, 10], [1.0, 1.0, 2.0], [0.0; 3]).unwrap();
    let image = GrayVolume::from_vec(g.clone(), (0..g.len()).map(|idx| g.ijk(idx)[0] as f32).collect()).unwrap();
    let labels = (0..g.len())
        .map(|idx| {
            let [i, j, k] = g.ijk(idx);
            if (5..=9).contains(&i) && (10..=19).contains(&j) && (3..=6).contains(&k) {
                2
            } else {
                0
            }
        })
        .collect();
    (image, LabelVolume::from_vec(g, labels).unwrap())
}

#[test]
fn layout_keeps_physical_aspect_and_window_maps_exactly() {
    let (image, labels) = volumes();
    let red = [200, 0, 0];
    let img = preview_image(&image, &[(&labels, red)], (4.0, 12.0)).unwrap();
    // Axial 20×30, coronal 20×(10·2), sagittal 30×20; gaps of 4.
    assert_eq!((img.width, img.height), (20 + 4 + 20 + 4 + 30, 30));
    // Axial panel, row y shows j = 29 − y. Outside the label: grey = 255·(i − 4)/8.
    assert_eq!(img.pixel(0, 0), [0; 3]); // i = 0 < black level
    assert_eq!(img.pixel(6, 0), [64; 3]); // i = 6: 255·2/8 = 63.75
    assert_eq!(img.pixel(8, 0), [128; 3]); // i = 8: 127.5 rounds up
    assert_eq!(img.pixel(12, 0), [255; 3]);
    assert_eq!(img.pixel(19, 0), [255; 3]);
    // Slices cross at the label centroid (7, 14.5 → 15, 4.5 → 5): k = 5 is inside the box.
    // Box in the axial panel: columns 5..=9, rows 29−19..=29−10 = 10..=19.
    let light_red = shade(red, 2);
    assert_eq!(light_red, [227, 127, 127]);
    assert_eq!(img.pixel(5, 15), light_red); // left edge
    assert_eq!(img.pixel(7, 10), light_red); // top edge
    assert_eq!(img.pixel(7, 15), [window_grey(7.0, 4.0, 12.0); 3]); // interior: plain grey
    assert_eq!(img.pixel(4, 15), [0; 3]); // outside, i = 4 → black
                                          // Coronal panel (x from 24): rows are 2-mm k voxels drawn 2 pixels high; k = 3..=6
                                          // → rows 19 − 2·6 − 1 = 6 ..= 19 − 2·3 = 13.
    assert_eq!(img.pixel(24 + 7, 6), light_red);
    assert_eq!(img.pixel(24 + 7, 13), light_red);
    assert_eq!(img.pixel(24 + 7, 9), [window_grey(7.0, 4.0, 12.0); 3]);
    assert_eq!(img.pixel(24 + 7, 5), [window_grey(7.0, 4.0, 12.0); 3]);
}

#[test]
fn writes_a_png_atomically_and_rejects_bad_input() {
    let (image, labels) = volumes();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("preview.png");
    render_preview(&image, &[(&labels, [0, 255, 0])], (0.0, 19.0), &path).unwrap();
    let decoder = png::Decoder::new(std::fs::File::open(&path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (78, 30));
    let expected = preview_image(&image, &[(&labels, [0, 255, 0])], (0.0, 19.0)).unwrap();
    assert_eq!(&buf[..info.buffer_size()], &expected.pixels[..]);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no temporary file left");

    assert!(matches!(preview_image(&image, &[], (5.0, 5.0)), Err(FigureError::Parameter { name: "window", .. })));
    let other = LabelVolume::filled(Geometry::new([20, 30, 10], [1.0; 3], [0.0; 3]).unwrap(), 0);
    assert!(matches!(preview_image(&image, &[(&other, [1, 2, 3])], (0.0, 1.0)), Err(FigureError::Grid(_))));
}

#[test]
fn legend_lists_each_overlay_with_its_colour() {
    let img = RgbImage::filled(10, 6, [9, 9, 9]);
    let out = with_legend(&img, &[("direct", [255, 0, 0]), ("manual", [0, 255, 0])], 1);
    // Legend row: 4-pixel gap, then swatches of 7 × 7 at y = 6 + 4 + 2 = 12.
    assert_eq!(out.height, 6 + 4 + 11);
    assert_eq!(out.pixel(0, 0), [9, 9, 9]);
    assert_eq!(out.pixel(4, 12), [255, 0, 0]);
    assert_eq!(out.pixel(10, 18), [255, 0, 0]);
    let second = 4 + 7 + 2 + text_width("direct", 1) + 16;
    assert_eq!(out.pixel(second, 12), [0, 255, 0]);
    assert_eq!(out.pixel(second - 1, 12), [0, 0, 0]);
    // The name's first glyph 'd' has ink at column 4 of row 0.
    assert_eq!(out.pixel(4 + 7 + 2 + 4, 12), [255, 255, 255]);
    assert_eq!(with_legend(&img, &[], 1), img);
}

#[test]
fn auto_window_takes_the_percentiles() {
    let g = Geometry::new([101, 1, 1], [1.0; 3], [0.0; 3]).unwrap();
    let image = GrayVolume::from_vec(g.clone(), (0..101).map(|v| v as f32 * 2.0).collect()).unwrap();
    assert_eq!(auto_window(&image), (2.0, 198.0));
    let flat = GrayVolume::filled(g, 5.0);
    assert_eq!(auto_window(&flat), (4.0, 6.0));
}
