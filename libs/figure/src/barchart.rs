//! Grouped bar charts with a vertical range and individual points per bar (the paper's
//! Fig. 7: per valve group, one bar per leaflet = mean strain, the min–max range as a
//! line with caps, each case's mean as a point).
//!
//! Layout: title on top, the unit above the y axis, ticks at nice values, categories
//! along x, each category's slot split evenly among the series (a missing bar leaves its
//! place empty), legend at the bottom. Bars grow from 0; the y range covers 0, every
//! value, range and point, widened to whole tick steps.

use crate::font::{draw_text, text_width, GLYPH_HEIGHT};
use crate::ticks::{format_tick, nice_step};
use crate::{FigureError, RgbImage, BLACK, WHITE};

/// One bar colour and its legend name.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub colour: [u8; 3],
}

/// One bar: `category` and `series` index the chart's lists.
#[derive(Debug, Clone, PartialEq)]
pub struct Bar {
    pub category: usize,
    pub series: usize,
    pub value: f64,
    /// (low, high) drawn as a vertical line with caps.
    pub range: Option<(f64, f64)>,
    /// Drawn as small squares, spread evenly across the bar.
    pub points: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct BarChart {
    pub title: String,
    /// Values are shown times `value_factor` (100 for fractions as %), ticks end in `unit`.
    pub value_factor: f64,
    pub unit: String,
    pub categories: Vec<String>,
    pub series: Vec<Series>,
    pub bars: Vec<Bar>,
    pub width: usize,
    pub height: usize,
    pub text_scale: usize,
}

const POINT: [u8; 3] = [30, 30, 30];
const ZERO_LINE: [u8; 3] = [120, 120, 120];

/// The plot area and the value ↔ row mapping.
struct Frame {
    left: i64,
    right: i64,
    top: i64,
    bottom: i64,
    lo: f64,
    hi: f64,
    step: f64,
}

impl Frame {
    /// Row of a value given in display units (× value_factor), fractional.
    fn row(&self, v: f64) -> f64 {
        self.bottom as f64 - (v - self.lo) / (self.hi - self.lo) * (self.bottom - self.top) as f64
    }
}

fn invalid(name: &'static str, value: String, expected: &'static str) -> FigureError {
    FigureError::Parameter { name, value, expected }
}

fn validate(chart: &BarChart) -> Result<(), FigureError> {
    if !(chart.value_factor.is_finite() && chart.value_factor > 0.0) {
        return Err(invalid("value_factor", chart.value_factor.to_string(), "finite and > 0"));
    }
    for (n, bar) in chart.bars.iter().enumerate() {
        if bar.category >= chart.categories.len() || bar.series >= chart.series.len() {
            return Err(invalid(
                "bar",
                format!("{n} (category {}, series {})", bar.category, bar.series),
                "indices into categories and series",
            ));
        }
        let range = bar.range.map_or(vec![], |(a, b)| vec![a, b]);
        if !bar.value.is_finite() || range.iter().chain(&bar.points).any(|v| !v.is_finite()) {
            return Err(invalid("bar", format!("{n}"), "finite value, range and points"));
        }
    }
    let s = chart.text_scale.max(1);
    if chart.width < 60 * s || chart.height < 4 * (GLYPH_HEIGHT + 5) * s + 10 + 40 * s {
        return Err(invalid("chart size", format!("{}×{}", chart.width, chart.height), "room for axes and labels"));
    }
    Ok(())
}

fn frame(chart: &BarChart) -> Frame {
    let f = chart.value_factor;
    let values = chart.bars.iter().flat_map(|b| {
        let range = b.range.map_or(vec![], |(a, c)| vec![a, c]);
        std::iter::once(b.value).chain(range).chain(b.points.clone())
    });
    let (lo, hi) = values.fold((0.0f64, 0.0f64), |(lo, hi), v| (lo.min(v * f), hi.max(v * f)));
    let (lo, hi) = if hi > lo { (lo, hi) } else { (0.0, 1.0) };
    let s = chart.text_scale.max(1);
    let line = (GLYPH_HEIGHT + 5) * s;
    let (top, bottom) = (2 * line as i64 + 4, chart.height as i64 - 2 * line as i64 - 6);
    let max_ticks = (((bottom - top) as usize) / (3 * GLYPH_HEIGHT * s)).clamp(2, 10);
    let step = nice_step(lo, hi, max_ticks).unwrap_or(1.0);
    let (lo, hi) = ((lo / step + 1e-9).floor() * step, (hi / step - 1e-9).ceil() * step);
    let label_width = [lo, hi].iter().map(|v| text_width(&format!("{}{}", format_tick(*v, step), chart.unit), s)).max();
    let left = label_width.unwrap_or(0) as i64 + 8 * s as i64;
    Frame { left, right: chart.width as i64 - 6 * s as i64, top, bottom, lo, hi, step }
}

/// Draws the chart on white.
pub fn render_bar_chart(chart: &BarChart) -> Result<RgbImage, FigureError> {
    validate(chart)?;
    let s = chart.text_scale.max(1);
    let si = s as i64;
    let fr = frame(chart);
    let mut img = RgbImage::filled(chart.width, chart.height, WHITE);
    let title_x = (chart.width as i64 - text_width(&chart.title, s) as i64) / 2;
    draw_text(&mut img, title_x.max(0), 2 * si, &chart.title, BLACK, s);
    let slot = (fr.right - fr.left) as f64 / chart.categories.len().max(1) as f64;
    let bar_w = 0.8 * slot / chart.series.len().max(1) as f64;
    let f = chart.value_factor;
    let zero = fr.row(0.0).round() as i64;
    for bar in &chart.bars {
        let x0 = (fr.left as f64 + bar.category as f64 * slot + 0.1 * slot + bar.series as f64 * bar_w).round() as i64;
        let x1 =
            (fr.left as f64 + bar.category as f64 * slot + 0.1 * slot + (bar.series + 1) as f64 * bar_w).round() as i64;
        let top = fr.row(bar.value * f).round() as i64;
        // Rows strictly between the zero line and the value's row, plus the value's row.
        // (Without a zero line, i.e. all values ≥ 0, the zero row belongs to the bars.)
        let zero_free = i64::from(fr.lo >= 0.0);
        let (y0, y1) = if top < zero { (top, zero + zero_free) } else { (zero + 1, top + 1) };
        img.fill_rect(x0, y0, x1 - x0 - 1, y1 - y0, chart.series[bar.series].colour);
        let centre = (x0 + x1 - 1) / 2;
        if let Some((a, b)) = bar.range {
            let (ya, yb) = (fr.row(a * f).round() as i64, fr.row(b * f).round() as i64);
            img.line((centre, ya), (centre, yb), BLACK);
            let cap = ((x1 - x0) / 6).max(1);
            img.line((centre - cap, ya), (centre + cap, ya), BLACK);
            img.line((centre - cap, yb), (centre + cap, yb), BLACK);
        }
        let n = bar.points.len() as i64;
        for (k, p) in bar.points.iter().enumerate() {
            let x = x0 + (k as i64 + 1) * (x1 - x0) / (n + 1);
            let y = fr.row(p * f).round() as i64;
            img.fill_rect(x - si, y - si, 2 * si + 1, 2 * si + 1, POINT);
        }
    }
    if fr.lo < 0.0 {
        img.fill_rect(fr.left, zero, fr.right - fr.left, 1, ZERO_LINE);
    }
    draw_axes(&mut img, chart, &fr, slot);
    draw_legend(&mut img, chart, &fr);
    Ok(img)
}

fn draw_axes(img: &mut RgbImage, chart: &BarChart, fr: &Frame, slot: f64) {
    let s = chart.text_scale.max(1);
    let si = s as i64;
    // Axes just outside the plot rows top..=bottom, so no bar loses a row to them.
    img.fill_rect(fr.left - 1, fr.top, 1, fr.bottom - fr.top + 2, BLACK);
    img.fill_rect(fr.left - 1, fr.bottom + 1, fr.right - fr.left + 1, 1, BLACK);
    let n = ((fr.hi - fr.lo) / fr.step).round() as i64;
    for k in 0..=n {
        let v = fr.lo + k as f64 * fr.step;
        let y = fr.row(v).round() as i64;
        img.fill_rect(fr.left - 4 * si, y, 3 * si, 1, BLACK);
        let label = format!("{}{}", format_tick(v, fr.step), chart.unit);
        let x = fr.left - 5 * si - text_width(&label, s) as i64;
        draw_text(img, x, y - (GLYPH_HEIGHT as i64 * si) / 2, &label, BLACK, s);
    }
    // Long names drop to a smaller font (the same for all) so neighbouring labels do not overlap.
    let fits = |k: usize| chart.categories.iter().all(|n| text_width(n, k) as f64 <= 0.95 * slot);
    let fit = (1..=s).rev().find(|&k| fits(k)).unwrap_or(1);
    for (c, name) in chart.categories.iter().enumerate() {
        let centre = fr.left as f64 + (c as f64 + 0.5) * slot;
        let x = centre.round() as i64 - text_width(name, fit) as i64 / 2;
        draw_text(img, x, fr.bottom + 4 * si, name, BLACK, fit);
    }
}

fn draw_legend(img: &mut RgbImage, chart: &BarChart, fr: &Frame) {
    let s = chart.text_scale.max(1);
    let si = s as i64;
    let swatch = (GLYPH_HEIGHT * s) as i64;
    let y = fr.bottom + (GLYPH_HEIGHT as i64 + 9) * si;
    let mut x = fr.left;
    for series in &chart.series {
        img.fill_rect(x, y, swatch, swatch, series.colour);
        let end = draw_text(img, x + swatch + 2 * si, y, &series.name, BLACK, s);
        x = end + 10 * si;
    }
}

#[cfg(test)]
#[path = "barchart_tests.rs"]
mod tests;
