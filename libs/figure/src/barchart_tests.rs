use super::*;

const C0: [u8; 3] = [220, 80, 40];
const C1: [u8; 3] = [40, 90, 200];

fn chart(bars: Vec<Bar>) -> BarChart {
    BarChart {
        title: "Areal strain".into(),
        value_factor: 100.0,
        unit: "%".into(),
        categories: vec!["adult".into(), "pediatric".into()],
        series: vec![Series { name: "L".into(), colour: C0 }, Series { name: "R".into(), colour: C1 }],
        bars,
        width: 400,
        height: 300,
        text_scale: 1,
    }
}

fn bar(category: usize, series: usize, value: f64) -> Bar {
    Bar { category, series, value, range: None, points: vec![] }
}

/// Left pixel column of a bar, as the renderer places it.
fn bar_left(c: &BarChart, category: usize, series: usize) -> usize {
    let fr = frame(c);
    let slot = (fr.right - fr.left) as f64 / c.categories.len() as f64;
    let w = 0.8 * slot / c.series.len() as f64;
    (fr.left as f64 + category as f64 * slot + 0.1 * slot + series as f64 * w).round() as usize
}

fn count_in_column(img: &RgbImage, x: usize, colour: [u8; 3]) -> usize {
    (0..img.height).filter(|&y| img.pixel(x, y) == colour).count()
}

#[test]
fn bar_heights_are_proportional_to_values() {
    let c = chart(vec![bar(0, 0, 0.1), bar(0, 1, 0.2), bar(1, 0, 0.4), bar(1, 1, -0.1)]);
    let img = render_bar_chart(&c).unwrap();
    let fr = frame(&c);
    // y axis from −10 % to 40 %: nice steps of 10.
    assert_eq!((fr.lo, fr.hi, fr.step), (-10.0, 40.0, 10.0));
    let px_per_point = (fr.bottom - fr.top) as f64 / 50.0;
    let heights: Vec<usize> = [(0, 0, C0), (0, 1, C1), (1, 0, C0), (1, 1, C1)]
        .iter()
        .map(|&(g, s, col)| count_in_column(&img, bar_left(&c, g, s) + 1, col))
        .collect();
    for (h, v) in heights.iter().zip([10.0, 20.0, 40.0, 10.0]) {
        assert!((*h as f64 - v * px_per_point).abs() <= 1.0, "height {h} px for {v} % at {px_per_point} px per %");
    }
    assert!((heights[2] as f64 / heights[0] as f64 - 4.0).abs() < 0.1, "{heights:?}");
    // The negative bar hangs below the zero line.
    let zero = fr.row(0.0).round() as usize;
    let x = bar_left(&c, 1, 1) + 1;
    assert_eq!(img.pixel(x, zero + 2), C1);
    assert_ne!(img.pixel(x, zero - 2), C1);
}

#[test]
fn ranges_and_points_are_drawn_at_their_values() {
    let mut b = bar(0, 0, 0.2);
    b.range = Some((0.05, 0.35));
    b.points = vec![0.3];
    let c = chart(vec![b]);
    let img = render_bar_chart(&c).unwrap();
    let fr = frame(&c);
    let fr_slot = (fr.right - fr.left) as f64 / 2.0;
    let (x0, x1) = (bar_left(&c, 0, 0) as i64, (fr.left as f64 + 0.1 * fr_slot + 0.4 * fr_slot).round() as i64);
    let centre = ((x0 + x1 - 1) / 2) as usize;
    let (y_hi, y_lo) = (fr.row(35.0).round() as usize, fr.row(5.0).round() as usize);
    assert_eq!(img.pixel(centre, y_hi), BLACK, "top of the range");
    assert_eq!(img.pixel(centre, y_lo), BLACK, "bottom of the range");
    assert_eq!(img.pixel(centre, y_hi - 2), WHITE, "nothing above the range");
    let x_point = (x0 + (x1 - x0) / 2) as usize;
    assert_eq!(img.pixel(x_point + 1, fr.row(30.0).round() as usize), POINT);
}

#[test]
fn bad_bars_are_errors() {
    assert!(render_bar_chart(&chart(vec![bar(2, 0, 0.1)])).is_err());
    assert!(render_bar_chart(&chart(vec![bar(0, 0, f64::NAN)])).is_err());
    let mut small = chart(vec![]);
    small.height = 50;
    assert!(render_bar_chart(&small).is_err());
    assert!(render_bar_chart(&chart(vec![])).is_ok());
}
