//! Thickness midpoints of one leaflet along radial rays about the valve axis.
//!
//! The leaflet's indicator (label == id) is sampled trilinearly along rays from the axis
//! at the nodes of a grid over (angle ψ, height h). Along each ray the largest run of
//! non-zero indicator is the chord through the sheet; its centroid is the thickness
//! midpoint (for a locally flat slab the midpoint of any chord lies on the mid-plane, so
//! oblique rays are unbiased) and its mass (∫ indicator dr, mm) is the chord length.
//! Rays whose chord is much shorter than the typical one only graze the sheet's rounded
//! edge and are not data.

use nalgebra::Point3;
use rayon::prelude::*;
use vt_volume::LabelVolume;

use crate::axis::ValveAxis;
use crate::MedialError;

/// Angular bins used to find where a leaflet starts (its largest empty angular gap).
/// 5° bins are wider than a voxel at the hinge radius, so a bin inside a leaflet is
/// never empty (or narrow) by chance.
const ANGLE_BINS: usize = 72;

/// A (ψ, h) grid over one leaflet: node (i, j) at ψ_i = (i + ½)·dψ, h_j = h0 + j·dh,
/// stored column-major (index i·rows + j). ψ is measured from `start_angle` about the axis.
/// The samples and the fitted surface live on the same grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct AngleHeightGrid {
    pub start_angle: f64,
    pub dpsi: f64,
    pub h0: f64,
    pub dh: f64,
    pub cols: usize,
    pub rows: usize,
}

impl AngleHeightGrid {
    pub fn index(&self, i: usize, j: usize) -> usize {
        i * self.rows + j
    }

    pub fn height(&self, j: usize) -> f64 {
        self.h0 + j as f64 * self.dh
    }

    pub fn psi_of_col(&self, i: usize) -> f64 {
        (i as f64 + 0.5) * self.dpsi
    }

    pub fn len(&self) -> usize {
        self.cols * self.rows
    }
}

/// Samples of one leaflet on its (ψ, h) grid.
#[derive(Debug, Clone)]
pub(crate) struct SheetSamples {
    pub label: u16,
    pub grid: AngleHeightGrid,
    /// Midpoint radius per node (NaN where the ray misses the leaflet).
    pub mid_radius: Vec<f64>,
    /// Chord length per node (0 where the ray misses).
    pub chord: Vec<f64>,
}

/// The trilinearly interpolated indicator of `label` at a world point (0 outside the grid).
fn indicator(seg: &LabelVolume, label: u16, p: &Point3<f64>) -> f64 {
    let g = seg.geometry();
    let v = g.world_to_voxel(p);
    let base = [v.x.floor(), v.y.floor(), v.z.floor()];
    let frac = [v.x - base[0], v.y - base[1], v.z - base[2]];
    let mut sum = 0.0;
    for corner in 0..8usize {
        let offs = [corner & 1, (corner >> 1) & 1, (corner >> 2) & 1];
        let mut w = 1.0;
        let mut idx = [0usize; 3];
        let mut inside = true;
        for a in 0..3 {
            let c = base[a] + offs[a] as f64;
            w *= if offs[a] == 1 { frac[a] } else { 1.0 - frac[a] };
            if c < 0.0 || c >= g.dims[a] as f64 {
                inside = false;
            } else {
                idx[a] = c as usize;
            }
        }
        if inside && w > 0.0 && *seg.get(idx[0], idx[1], idx[2]) == label {
            sum += w;
        }
    }
    sum
}

/// Midpoint radius and chord length of the largest run of non-zero indicator along the
/// ray at (angle, height), sampled every `dr` up to `r_max`.
fn ray_midpoint(
    seg: &LabelVolume,
    label: u16,
    axis: &ValveAxis,
    angle: f64,
    height: f64,
    dr: f64,
    r_max: f64,
) -> (f64, f64) {
    let steps = (r_max / dr).ceil() as usize;
    let (mut best_mass, mut best_mid) = (0.0, f64::NAN);
    let (mut mass, mut moment) = (0.0, 0.0);
    for s in 0..=steps + 1 {
        let r = s as f64 * dr;
        let f = if s <= steps { indicator(seg, label, &axis.from_cylindrical(angle, r, height)) } else { 0.0 };
        if f > 1e-9 {
            mass += f * dr;
            moment += f * dr * r;
        } else if mass > 0.0 {
            if mass > best_mass {
                best_mass = mass;
                best_mid = moment / mass;
            }
            mass = 0.0;
            moment = 0.0;
        }
    }
    (best_mid, best_mass)
}

/// Where the leaflet starts: the angle after its largest empty angular gap, or (a leaflet
/// all around, e.g. unicuspid) the bin of least height extent, i.e. the commissure.
/// Returns (start angle, angular span).
fn angular_range(cyl: &[(f64, f64, f64)]) -> (f64, f64) {
    let bin_of = |a: f64| {
        let t = (a + std::f64::consts::PI) / std::f64::consts::TAU;
        ((t * ANGLE_BINS as f64) as usize).min(ANGLE_BINS - 1)
    };
    let mut lo = vec![f64::INFINITY; ANGLE_BINS];
    let mut hi = vec![f64::NEG_INFINITY; ANGLE_BINS];
    for &(a, _, h) in cyl {
        let b = bin_of(a);
        lo[b] = lo[b].min(h);
        hi[b] = hi[b].max(h);
    }
    let bin_angle = |b: usize| -std::f64::consts::PI + b as f64 / ANGLE_BINS as f64 * std::f64::consts::TAU;
    let empty: Vec<bool> = lo.iter().map(|v| v.is_infinite()).collect();
    // Longest circular run of empty bins.
    let (mut best_len, mut best_end) = (0usize, 0usize);
    for start in 0..ANGLE_BINS {
        if !empty[start] || empty[(start + ANGLE_BINS - 1) % ANGLE_BINS] {
            continue;
        }
        let len = (0..ANGLE_BINS).take_while(|&k| empty[(start + k) % ANGLE_BINS]).count();
        if len > best_len {
            best_len = len;
            best_end = (start + len) % ANGLE_BINS;
        }
    }
    let bin = std::f64::consts::TAU / ANGLE_BINS as f64;
    if best_len >= 2 {
        let start = bin_angle(best_end) - bin;
        (start, std::f64::consts::TAU - (best_len as f64 - 2.0) * bin)
    } else {
        let commissure = (0..ANGLE_BINS)
            .filter(|&b| !empty[b])
            .min_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
            .unwrap_or(0);
        (bin_angle(commissure) + 0.5 * bin, std::f64::consts::TAU)
    }
}

/// Samples leaflet `label` on a (ψ, h) grid of step ≈ `cell_mm`.
pub(crate) fn sample_sheet(
    seg: &LabelVolume,
    label: u16,
    axis: &ValveAxis,
    cell_mm: f64,
) -> Result<SheetSamples, MedialError> {
    let voxels = crate::axis::leaflet_voxels(seg, &[label]);
    if voxels.is_empty() {
        return Err(MedialError::EmptyLabel { label });
    }
    let cyl: Vec<(f64, f64, f64)> = voxels
        .iter()
        .map(|p| {
            let c = axis.to_cylindrical(p);
            (c.angle, c.radius, c.height)
        })
        .collect();
    let (start_angle, span) = angular_range(&cyl);
    let mut radii: Vec<f64> = cyl.iter().map(|c| c.1).collect();
    radii.sort_by(f64::total_cmp);
    let typical_radius = radii[radii.len() / 2];
    let r_max = radii[radii.len() - 1] + 2.0;
    if typical_radius < 4.0 * cell_mm {
        return Err(MedialError::NotLeafletLike {
            label,
            reason: format!("its voxels lie within {typical_radius:.2} mm of the valve axis (median)"),
        });
    }
    let (h_min, h_max) = cyl.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| (a.min(c.2), b.max(c.2)));
    let dpsi = cell_mm / typical_radius;
    let cols = (span / dpsi).ceil() as usize;
    let h0 = h_min - 1.0;
    let rows = ((h_max + 1.0 - h0) / cell_mm).ceil() as usize + 1;
    let g = seg.geometry();
    let dr = g.spacing.min() / 5.0;
    let columns: Vec<Vec<(f64, f64)>> = (0..cols)
        .into_par_iter()
        .map(|i| {
            let angle = start_angle + (i as f64 + 0.5) * dpsi;
            (0..rows).map(|j| ray_midpoint(seg, label, axis, angle, h0 + j as f64 * cell_mm, dr, r_max)).collect()
        })
        .collect();
    let (mid_radius, chord) = columns.into_iter().flatten().unzip();
    let grid = AngleHeightGrid { start_angle, dpsi, h0, dh: cell_mm, cols, rows };
    Ok(SheetSamples { label, grid, mid_radius, chord })
}
