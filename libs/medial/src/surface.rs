//! One leaflet's smooth mid-surface: the fitted radius r(ψ, h) over its domain, which is
//! bounded below by the attachment (hinge) curve, above by the free edge, and at the two
//! ends by short commissure segments (the tips are truncated where the leaflet becomes
//! narrower than `min_width_mm`, so no triangle has to fit a needle-sharp corner).

use nalgebra::Point3;

use crate::axis::ValveAxis;
use crate::fit::{fit_field, FitProblem};
use crate::sheet::{AngleHeightGrid, SheetSamples};
use crate::MedialError;

/// Curve bits of boundary vertices: which boundary piece(s) a vertex lies on.
pub(crate) const LOWER: u8 = 1;
pub(crate) const UPPER: u8 = 2;
pub(crate) const LEFT: u8 = 4;
pub(crate) const RIGHT: u8 = 8;

/// Settings of the domain and the fit.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SurfaceSettings {
    pub smoothing: f64,
    /// How far the label reaches past the mid-surface edge (mm): half the thickness for a
    /// shell with rounded edges.
    pub edge_inset_mm: f64,
    pub min_width_mm: f64,
    /// Largest gap along a column (mm) still bridged as a hole.
    pub max_hole_mm: f64,
}

/// A leaflet mid-surface r(ψ, h) with its domain [first_col, last_col] × [lower, upper].
#[derive(Debug, Clone)]
pub(crate) struct LeafletSurface {
    pub label: u16,
    pub axis: ValveAxis,
    pub grid: AngleHeightGrid,
    pub radius: Vec<f64>,
    pub first_col: usize,
    pub last_col: usize,
    /// Per domain column (index − first_col): hinge and free-edge heights.
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Per column: the valid rows' extent (first, last) of the largest group whose gaps are
/// at most `max_gap` rows.
fn column_extents(s: &SheetSamples, valid: &[bool], max_gap: usize) -> Vec<Option<(usize, usize)>> {
    (0..s.grid.cols)
        .map(|i| {
            let rows: Vec<usize> = (0..s.grid.rows).filter(|&j| valid[s.grid.index(i, j)]).collect();
            let mut best: Option<(usize, usize, usize)> = None;
            let mut k = 0;
            while k < rows.len() {
                let mut e = k;
                while e + 1 < rows.len() && rows[e + 1] - rows[e] <= max_gap + 1 {
                    e += 1;
                }
                let count = e - k + 1;
                if best.is_none_or(|b| count > b.2) {
                    best = Some((rows[k], rows[e], count));
                }
                k = e + 1;
            }
            best.map(|b| (b.0, b.1))
        })
        .collect()
}

/// The longest run of columns with an extent, bridging gaps of up to 3 columns.
fn column_run(extents: &[Option<(usize, usize)>]) -> Option<(usize, usize)> {
    let present: Vec<usize> = (0..extents.len()).filter(|&i| extents[i].is_some()).collect();
    let mut best: Option<(usize, usize)> = None;
    let mut k = 0;
    while k < present.len() {
        let mut e = k;
        while e + 1 < present.len() && present[e + 1] - present[e] <= 4 {
            e += 1;
        }
        if best.is_none_or(|b| present[e] - present[k] > b.1 - b.0) {
            best = Some((present[k], present[e]));
        }
        k = e + 1;
    }
    best
}

/// Median of 3 then a [1 2 1]/4 average (ends kept): removes one-column spikes.
fn smooth_curve(v: &[f64]) -> Vec<f64> {
    let n = v.len();
    if n < 3 {
        return v.to_vec();
    }
    let med: Vec<f64> =
        (0..n).map(|i| if i == 0 || i + 1 == n { v[i] } else { median(&mut [v[i - 1], v[i], v[i + 1]]) }).collect();
    (0..n)
        .map(|i| if i == 0 || i + 1 == n { med[i] } else { 0.25 * (med[i - 1] + 2.0 * med[i] + med[i + 1]) })
        .collect()
}

/// Fraction of the columns at each end within which a pinch cuts the tip off.
const TIP_FRACTION: f64 = 0.15;

/// Where to cut the two tips: past the pinch (a column narrower than `min_width`) nearest
/// the middle within the end [`TIP_FRACTION`] of the columns; (0, n) without pinches. A label thickened near a
/// commissure can let the free edge cross the hinge and reopen beyond: the small lobe past
/// such a pinch is not leaflet, and widening the pinch would leave a one-triangle neck
/// with kinked boundaries (sharp triangles). Pinches further in are widened instead.
fn tip_cuts(widths: &[f64], min_width: f64) -> (usize, usize) {
    let n = widths.len();
    let reach = (TIP_FRACTION * n as f64).floor() as usize;
    let narrow = |k: usize| widths[k] < min_width;
    let a = (0..reach.min(n)).rev().find(|&k| narrow(k)).map_or(0, |k| k + 1);
    let b = (n.saturating_sub(reach)..n).find(|&k| narrow(k)).unwrap_or(n);
    (a, b.max(a))
}

impl LeafletSurface {
    pub fn build(axis: ValveAxis, s: &SheetSamples, settings: &SurfaceSettings) -> Result<Self, MedialError> {
        let label = s.label;
        let mut chords: Vec<f64> = s.chord.iter().copied().filter(|&c| c > 0.0).collect();
        if chords.is_empty() {
            return Err(MedialError::NotLeafletLike { label, reason: "no radial ray from the axis meets it".into() });
        }
        let typical_chord = median(&mut chords);
        let valid: Vec<bool> =
            s.chord.iter().zip(&s.mid_radius).map(|(&c, &r)| r.is_finite() && c >= 0.5 * typical_chord).collect();
        let max_gap = (settings.max_hole_mm / s.grid.dh).round() as usize;
        let extents = column_extents(s, &valid, max_gap);
        let (first, last) = column_run(&extents)
            .ok_or_else(|| MedialError::NotLeafletLike { label, reason: "no column of samples".into() })?;
        // Data: valid nodes inside each column's extent.
        let mut data = vec![f64::NAN; s.grid.len()];
        let mut area = 0.0;
        for (i, extent) in extents.iter().enumerate().take(last + 1).skip(first) {
            if let Some((a, b)) = *extent {
                for j in a..=b {
                    let n = s.grid.index(i, j);
                    if valid[n] {
                        data[n] = s.mid_radius[n];
                        area += s.grid.dh * s.grid.dpsi * s.mid_radius[n];
                    }
                }
            }
        }
        if area.sqrt() < 4.0 * typical_chord {
            return Err(MedialError::NotLeafletLike {
                label,
                reason: format!(
                    "it is a compact blob, not a sheet: {:.1} mm² of surface for a {typical_chord:.2} mm thick chord",
                    area
                ),
            });
        }
        let radius = fit_field(
            &FitProblem { cols: s.grid.cols, rows: s.grid.rows, data: &data, smoothing: settings.smoothing },
            0.05,
        );
        let (lower, upper) = Self::raw_curves(s, &extents, first, last);
        let mut surface = LeafletSurface {
            label,
            axis,
            grid: s.grid,
            radius,
            first_col: first,
            last_col: last,
            lower: smooth_curve(&lower),
            upper: smooth_curve(&upper),
        };
        surface.inset_and_trim(settings)?;
        Ok(surface)
    }

    /// Per-column extents as heights, with missing columns interpolated.
    fn raw_curves(
        s: &SheetSamples,
        extents: &[Option<(usize, usize)>],
        first: usize,
        last: usize,
    ) -> (Vec<f64>, Vec<f64>) {
        let mut lower = Vec::new();
        let mut upper = Vec::new();
        let mut prev: Option<usize> = None;
        for (i, extent) in extents.iter().enumerate().take(last + 1).skip(first) {
            if let Some((a, b)) = *extent {
                let (lo, hi) = (s.grid.height(a), s.grid.height(b));
                if let Some(p) = prev {
                    let (plo, phi): (f64, f64) = (lower[p - first], upper[p - first]);
                    for k in p + 1..i {
                        let t = (k - p) as f64 / (i - p) as f64;
                        lower.push(plo + (lo - plo) * t);
                        upper.push(phi + (hi - phi) * t);
                    }
                }
                lower.push(lo);
                upper.push(hi);
                prev = Some(i);
            }
        }
        (lower, upper)
    }

    /// Moves the hinge and the free edge inward by the edge inset (arclength along the
    /// surface), then drops end columns narrower than the minimum width.
    fn inset_and_trim(&mut self, settings: &SurfaceSettings) -> Result<(), MedialError> {
        let n = self.lower.len();
        for k in 0..n {
            let psi = self.psi_of_col(self.first_col + k);
            let lo_speed = self.height_speed(psi, self.lower[k]);
            let hi_speed = self.height_speed(psi, self.upper[k]);
            self.lower[k] += settings.edge_inset_mm / lo_speed;
            self.upper[k] -= settings.edge_inset_mm / hi_speed;
        }
        let width = |s: &Self, k: usize| {
            let psi = s.psi_of_col(s.first_col + k);
            (s.point(psi, s.upper[k]) - s.point(psi, s.lower[k])).norm() * (s.upper[k] - s.lower[k]).signum()
        };
        let widths: Vec<f64> = (0..n).map(|k| width(self, k)).collect();
        let (mut a, mut b) = tip_cuts(&widths, settings.min_width_mm);
        while a < n && widths[a] < settings.min_width_mm {
            a += 1;
        }
        while b > a && widths[b - 1] < settings.min_width_mm {
            b -= 1;
        }
        if b < a + 3 {
            return Err(MedialError::NotLeafletLike {
                label: self.label,
                reason: format!("it is narrower than {} mm everywhere", settings.min_width_mm),
            });
        }
        // A pinch inside (a label bulging near a commissure) is widened to the minimum
        // width, so no triangle has to span a near-zero gap.
        for (k, &w) in widths.iter().enumerate().take(b).skip(a) {
            if w < settings.min_width_mm {
                let psi = self.psi_of_col(self.first_col + k);
                let mid = 0.5 * (self.upper[k] + self.lower[k]);
                let half = 0.5 * settings.min_width_mm / self.height_speed(psi, mid);
                self.lower[k] = mid - half;
                self.upper[k] = mid + half;
            }
        }
        self.lower = self.lower[a..b].to_vec();
        self.upper = self.upper[a..b].to_vec();
        self.first_col += a;
        self.last_col = self.first_col + (b - a) - 1;
        Ok(())
    }

    pub fn psi_of_col(&self, i: usize) -> f64 {
        self.grid.psi_of_col(i)
    }

    pub fn psi_range(&self) -> (f64, f64) {
        (self.psi_of_col(self.first_col), self.psi_of_col(self.last_col))
    }

    /// |∂S/∂h| at (ψ, h): mm of surface per mm of height.
    fn height_speed(&self, psi: f64, h: f64) -> f64 {
        let e = 0.5 * self.grid.dh;
        ((self.point(psi, h + e) - self.point(psi, h - e)).norm() / (2.0 * e)).max(1e-3)
    }

    /// Bilinear radius at (ψ, h), clamped to the grid.
    pub fn radius_at(&self, psi: f64, h: f64) -> f64 {
        let x = (psi / self.grid.dpsi - 0.5).clamp(0.0, (self.grid.cols - 1) as f64);
        let y = ((h - self.grid.h0) / self.grid.dh).clamp(0.0, (self.grid.rows - 1) as f64);
        let (i, j) = (
            (x.floor() as usize).min(self.grid.cols.saturating_sub(2)),
            (y.floor() as usize).min(self.grid.rows.saturating_sub(2)),
        );
        let (fx, fy) = (x - i as f64, y - j as f64);
        let r = |a: usize, b: usize| self.radius[self.grid.index(a, b)];
        r(i, j) * (1.0 - fx) * (1.0 - fy)
            + r(i + 1, j) * fx * (1.0 - fy)
            + r(i, j + 1) * (1.0 - fx) * fy
            + r(i + 1, j + 1) * fx * fy
    }

    pub fn point(&self, psi: f64, h: f64) -> Point3<f64> {
        self.axis.from_cylindrical(self.grid.start_angle + psi, self.radius_at(psi, h), h)
    }

    /// (ψ, h) of a world point, with ψ unwrapped about the middle of the domain.
    pub fn params_of(&self, p: &Point3<f64>) -> (f64, f64) {
        let c = self.axis.to_cylindrical(p);
        let (a, b) = self.psi_range();
        let mid = 0.5 * (a + b);
        let tau = std::f64::consts::TAU;
        let psi =
            (c.angle - self.grid.start_angle - mid + std::f64::consts::PI).rem_euclid(tau) - std::f64::consts::PI + mid;
        (psi, c.height)
    }

    /// Hinge (lower) or free-edge (upper) height at ψ, linear between columns.
    pub fn curve_height(&self, upper: bool, psi: f64) -> f64 {
        let v = if upper { &self.upper } else { &self.lower };
        let x = (psi / self.grid.dpsi - 0.5 - self.first_col as f64).clamp(0.0, (v.len() - 1) as f64);
        let k = (x.floor() as usize).min(v.len().saturating_sub(2));
        let f = x - k as f64;
        if v.len() == 1 {
            return v[0];
        }
        v[k] * (1.0 - f) + v[k + 1] * f
    }
}

impl crate::remesh::Projector for LeafletSurface {
    fn surface(&self, p: &Point3<f64>) -> Point3<f64> {
        let (psi, h) = self.params_of(p);
        let (a, b) = self.psi_range();
        let psi = psi.clamp(a, b);
        let h = h.clamp(self.curve_height(false, psi), self.curve_height(true, psi));
        self.point(psi, h)
    }

    fn curve(&self, p: &Point3<f64>, curve: u8) -> Point3<f64> {
        let (psi, h) = self.params_of(p);
        let (a, b) = self.psi_range();
        let psi = psi.clamp(a, b);
        if curve & LEFT != 0 || curve & RIGHT != 0 {
            let end = if curve & LEFT != 0 { a } else { b };
            let h = h.clamp(self.curve_height(false, end), self.curve_height(true, end));
            return self.point(end, h);
        }
        self.point(psi, self.curve_height(curve & UPPER != 0, psi))
    }
}

#[cfg(test)]
mod tests {
    use super::tip_cuts;

    #[test]
    fn a_lobe_past_a_pinch_near_a_tip_is_cut_off() {
        // 20 columns, so each end region holds 3: a lobe at the left (columns 0-1, pinch at
        // 2) goes; the pinch at column 10 is too far in and stays (to be widened).
        let mut widths = vec![5.0; 20];
        widths[0] = 0.2;
        widths[1] = 1.0;
        widths[2] = -0.1;
        widths[10] = 0.1;
        widths[19] = 0.3;
        assert_eq!(tip_cuts(&widths, 0.4), (3, 19));
        widths[18] = 0.3;
        widths[17] = 0.9;
        widths[16] = 0.35;
        // Right region 17..20: the pinch at 18 nearest the middle cuts; 16 lies further in.
        assert_eq!(tip_cuts(&widths, 0.4), (3, 18));
        assert_eq!(tip_cuts(&[5.0; 20], 0.4), (0, 20));
    }
}
