//! Colour maps from published control points, interpolated linearly in RGB.
//!
//! - Viridis (perceptually uniform; van der Walt & Smith, matplotlib's `_viridis_data`):
//!   every 8th of its 256 entries and the last, at their positions i/255.
//! - Blue–white–red diverging map for signed quantities: ColorBrewer's 11-class RdBu
//!   reversed (blue for negative, white at the centre, red for positive).

use crate::FigureError;

/// A colour map on t ∈ [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colormap {
    Viridis,
    /// Blue (t = 0) – white (t = 0.5) – red (t = 1).
    Diverging,
}

/// (position index out of 255, RGB in [0, 1]).
#[rustfmt::skip]
const VIRIDIS: [(u8, [f64; 3]); 33] = [
    (0, [0.267004, 0.004874, 0.329415]), (8, [0.277018, 0.050344, 0.375715]),
    (16, [0.282327, 0.094955, 0.417331]), (24, [0.282884, 0.135920, 0.453427]),
    (32, [0.278826, 0.175490, 0.483397]), (40, [0.270595, 0.214069, 0.507052]),
    (48, [0.258965, 0.251537, 0.524736]), (56, [0.244972, 0.287675, 0.537260]),
    (64, [0.229739, 0.322361, 0.545706]), (72, [0.214298, 0.355619, 0.551184]),
    (80, [0.199430, 0.387607, 0.554642]), (88, [0.185556, 0.418570, 0.556753]),
    (96, [0.172719, 0.448791, 0.557885]), (104, [0.160665, 0.478540, 0.558115]),
    (112, [0.149039, 0.508051, 0.557250]), (120, [0.137770, 0.537492, 0.554906]),
    (128, [0.127568, 0.566949, 0.550556]), (136, [0.120565, 0.596422, 0.543611]),
    (144, [0.120638, 0.625828, 0.533488]), (152, [0.132268, 0.655014, 0.519661]),
    (160, [0.157851, 0.683765, 0.501686]), (168, [0.196571, 0.711827, 0.479221]),
    (176, [0.246070, 0.738910, 0.452024]), (184, [0.304148, 0.764704, 0.419943]),
    (192, [0.369214, 0.788888, 0.382914]), (200, [0.440137, 0.811138, 0.340967]),
    (208, [0.515992, 0.831158, 0.294279]), (216, [0.595839, 0.848717, 0.243329]),
    (224, [0.678489, 0.863742, 0.189503]), (232, [0.762373, 0.876424, 0.137064]),
    (240, [0.845561, 0.887322, 0.099702]), (248, [0.926106, 0.897330, 0.104071]),
    (255, [0.993248, 0.906157, 0.143936]),
];

/// ColorBrewer RdBu (11 classes), from blue to red, equally spaced.
const BLUE_WHITE_RED: [[u8; 3]; 11] = [
    [5, 48, 97],
    [33, 102, 172],
    [67, 147, 195],
    [146, 197, 222],
    [209, 229, 240],
    [247, 247, 247],
    [253, 219, 199],
    [244, 165, 130],
    [214, 96, 77],
    [178, 24, 43],
    [103, 0, 31],
];

/// The colour of values that are not numbers (NaN): a neutral grey.
pub const NO_VALUE: [u8; 3] = [150, 150, 150];

impl Colormap {
    /// The colour at t (clamped to [0, 1]; NaN gives [`NO_VALUE`]).
    pub fn colour(self, t: f64) -> [u8; 3] {
        if t.is_nan() {
            return NO_VALUE;
        }
        let t = t.clamp(0.0, 1.0);
        match self {
            Colormap::Viridis => {
                let pos = t * 255.0;
                let k = VIRIDIS.iter().rposition(|(p, _)| f64::from(*p) <= pos).unwrap_or(0).min(VIRIDIS.len() - 2);
                let ((p0, c0), (p1, c1)) = (VIRIDIS[k], VIRIDIS[k + 1]);
                let s = (pos - f64::from(p0)) / f64::from(p1 - p0);
                blend(c0, c1, s)
            }
            Colormap::Diverging => {
                let pos = t * (BLUE_WHITE_RED.len() - 1) as f64;
                let k = (pos.floor() as usize).min(BLUE_WHITE_RED.len() - 2);
                let unit = |c: [u8; 3]| c.map(|v| f64::from(v) / 255.0);
                blend(unit(BLUE_WHITE_RED[k]), unit(BLUE_WHITE_RED[k + 1]), pos - k as f64)
            }
        }
    }
}

fn blend(a: [f64; 3], b: [f64; 3], s: f64) -> [u8; 3] {
    [0, 1, 2].map(|i| ((a[i] + (b[i] - a[i]) * s) * 255.0).round().clamp(0.0, 255.0) as u8)
}

/// A colour map spread over the value range [min, max].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourScale {
    pub map: Colormap,
    pub min: f64,
    pub max: f64,
}

impl ColourScale {
    pub fn new(map: Colormap, min: f64, max: f64) -> Result<Self, FigureError> {
        if !(min.is_finite() && max.is_finite() && min < max) {
            return Err(FigureError::Parameter {
                name: "colour range",
                value: format!("[{min}, {max}]"),
                expected: "finite min < max",
            });
        }
        Ok(ColourScale { map, min, max })
    }

    /// A scale covering the finite `values`: viridis over [min, max] for
    /// `signed == false`, the diverging map over [−m, m], m = max |value|, for
    /// `signed == true` (so 0 is white). Empty or constant input gets a unit-wide range.
    pub fn covering(values: &[f64], signed: bool) -> Self {
        let finite = values.iter().copied().filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        if signed {
            let m = lo.abs().max(hi.abs());
            let m = if m.is_finite() && m > 0.0 { m } else { 1.0 };
            ColourScale { map: Colormap::Diverging, min: -m, max: m }
        } else if lo.is_finite() && hi > lo {
            ColourScale { map: Colormap::Viridis, min: lo, max: hi }
        } else {
            let c = if lo.is_finite() { lo } else { 0.0 };
            ColourScale { map: Colormap::Viridis, min: c - 0.5, max: c + 0.5 }
        }
    }

    /// Position of `value` in the range, 0 at min and 1 at max (not clamped).
    pub fn fraction(&self, value: f64) -> f64 {
        (value - self.min) / (self.max - self.min)
    }

    pub fn colour(&self, value: f64) -> [u8; 3] {
        self.map.colour(self.fraction(value))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_hit_their_control_points() {
        let v = Colormap::Viridis;
        assert_eq!(v.colour(0.0), [68, 1, 84]); // 0.267004·255 = 68.09
        assert_eq!(v.colour(1.0), [253, 231, 37]);
        assert_eq!(v.colour(128.0 / 255.0), [33, 145, 140]);
        assert_eq!(v.colour(-3.0), v.colour(0.0));
        assert_eq!(v.colour(f64::NAN), NO_VALUE);
        let d = Colormap::Diverging;
        assert_eq!((d.colour(0.0), d.colour(0.5), d.colour(1.0)), ([5, 48, 97], [247, 247, 247], [103, 0, 31]));
        // A fifth of the way from control point 0 to 1: 5 + 0.2·28 = 10.6, 48 + 0.2·54, 97 + 0.2·75.
        assert_eq!(d.colour(0.02), [11, 59, 112]);
    }

    #[test]
    fn viridis_lightness_increases_monotonically() {
        // Perceptually uniform maps rise in luminance; a wrong table entry would break this.
        let lum = |c: [u8; 3]| 0.2126 * f64::from(c[0]) + 0.7152 * f64::from(c[1]) + 0.0722 * f64::from(c[2]);
        let l: Vec<f64> = (0..=50).map(|i| lum(Colormap::Viridis.colour(i as f64 / 50.0))).collect();
        assert!(l.windows(2).all(|w| w[1] >= w[0]), "{l:?}");
    }

    #[test]
    fn scales_cover_values() {
        let s = ColourScale::covering(&[-0.1, 0.3, f64::NAN], true);
        assert_eq!((s.map, s.min, s.max), (Colormap::Diverging, -0.3, 0.3));
        assert_eq!(s.colour(0.0), [247, 247, 247]);
        let u = ColourScale::covering(&[0.2, 0.05, 0.4], false);
        assert_eq!((u.min, u.max), (0.05, 0.4));
        assert_eq!(u.colour(0.4), Colormap::Viridis.colour(1.0));
        let c = ColourScale::covering(&[2.0, 2.0], false);
        assert_eq!((c.min, c.max), (1.5, 2.5));
        assert!(ColourScale::new(Colormap::Viridis, 1.0, 1.0).is_err());
    }
}
