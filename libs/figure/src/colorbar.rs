//! Vertical colour bars with tick labels: the maximum on top, the minimum at the bottom.

use crate::font::{draw_text, text_width, GLYPH_HEIGHT};
use crate::ticks::{format_tick, nice_step, nice_ticks};
use crate::{ColourScale, RgbImage, BLACK};

/// A colour bar: `scale` drawn over `height` rows; tick labels show value × `label_factor`
/// followed by `suffix` (e.g. factor 100 and "%" for strains given as fractions).
#[derive(Debug, Clone, PartialEq)]
pub struct ColourBar {
    pub scale: ColourScale,
    pub label_factor: f64,
    pub suffix: String,
    pub height: usize,
    pub bar_width: usize,
    /// Font scale of the tick labels.
    pub text_scale: usize,
}

const TICK: usize = 4;

impl ColourBar {
    /// The tick values (in label units) and their labels.
    pub fn ticks(&self) -> Vec<(f64, String)> {
        let (lo, hi) = (self.scale.min * self.label_factor, self.scale.max * self.label_factor);
        let (lo, hi) = (lo.min(hi), lo.max(hi));
        let max_ticks = (self.height / (GLYPH_HEIGHT * self.text_scale.max(1) * 2)).clamp(2, 8);
        let step = nice_step(lo, hi, max_ticks).unwrap_or(1.0);
        nice_ticks(lo, hi, max_ticks)
            .into_iter()
            .map(|v| (v, format!("{}{}", format_tick(v, step), self.suffix)))
            .collect()
    }

    /// Width of bar, frame, ticks and labels in pixels.
    pub fn width(&self) -> usize {
        let labels = self.ticks().iter().map(|(_, l)| text_width(l, self.text_scale)).max().unwrap_or(0);
        self.bar_width + 2 + TICK + 2 + labels
    }

    /// Row (0 = top of the bar) of a value in label units.
    fn row(&self, label_value: f64) -> i64 {
        let f = self.scale.fraction(label_value / self.label_factor);
        ((1.0 - f) * (self.height.saturating_sub(1)) as f64).round() as i64
    }
}

/// Draws `bar` with the top-left corner of its coloured area at (x, y); a one-pixel
/// black frame surrounds the coloured area. Row r shows the colour at
/// t = 1 − r/(height − 1): the top row is the map's end, the bottom row its start.
pub fn draw_colour_bar(img: &mut RgbImage, x: i64, y: i64, bar: &ColourBar) {
    let h = bar.height.max(2);
    for r in 0..h {
        let t = 1.0 - r as f64 / (h - 1) as f64;
        img.fill_rect(x, y + r as i64, bar.bar_width as i64, 1, bar.scale.map.colour(t));
    }
    img.stroke_rect(x - 1, y - 1, bar.bar_width as i64 + 2, h as i64 + 2, BLACK);
    let tick_x = x + bar.bar_width as i64 + 1;
    let s = bar.text_scale.max(1) as i64;
    for (value, label) in bar.ticks() {
        let row = y + bar.row(value);
        img.fill_rect(tick_x, row, TICK as i64, 1, BLACK);
        draw_text(img, tick_x + TICK as i64 + 2, row - (GLYPH_HEIGHT as i64 * s) / 2, &label, BLACK, bar.text_scale);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Colormap, WHITE};

    fn bar(map: Colormap) -> ColourBar {
        ColourBar {
            scale: ColourScale::new(map, -0.2, 0.3).unwrap(),
            label_factor: 100.0,
            suffix: "%".into(),
            height: 101,
            bar_width: 10,
            text_scale: 1,
        }
    }

    #[test]
    fn colour_bar_maps_min_and_max_to_the_ends_of_the_map() {
        for map in [Colormap::Viridis, Colormap::Diverging] {
            let b = bar(map);
            let mut img = RgbImage::filled(80, 120, WHITE);
            draw_colour_bar(&mut img, 5, 8, &b);
            for x in 5..15 {
                assert_eq!(img.pixel(x, 8), map.colour(1.0), "top row is the map's end");
                assert_eq!(img.pixel(x, 8 + 100), map.colour(0.0), "bottom row is the map's start");
                assert_eq!(img.pixel(x, 8 + 50), map.colour(0.5));
            }
            assert_eq!(
                (img.pixel(4, 8), img.pixel(15, 8), img.pixel(9, 7), img.pixel(9, 109)),
                ([0; 3], [0; 3], [0; 3], [0; 3])
            );
        }
    }

    #[test]
    fn ticks_sit_at_their_values() {
        let b = bar(Colormap::Viridis);
        let ticks = b.ticks();
        let labels: Vec<&str> = ticks.iter().map(|(_, l)| l.as_str()).collect();
        assert_eq!(labels, ["-20%", "-10%", "0%", "10%", "20%", "30%"]);
        // 0 % is 0.2/0.5 of the way up: row (1 − 0.4)·100 = 60.
        assert_eq!(b.row(0.0), 60);
        let mut img = RgbImage::filled(80, 120, WHITE);
        draw_colour_bar(&mut img, 5, 8, &b);
        assert_eq!(img.pixel(5 + 10 + 1, 8 + 60), BLACK, "tick mark of 0 %");
        assert_eq!(img.pixel(5 + 10 + 1, 8 + 61), WHITE);
        assert_eq!(b.width(), 10 + 2 + 4 + 2 + text_width("-20%", 1));
    }
}
