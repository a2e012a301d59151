//! The valve axis and centre, estimated from the leaflet voxels.
//!
//! The open leaflets form a short, ring-like shell: their spread about the axis (radius
//! ≈ 12 mm) exceeds their spread along it, so the axis is the principal direction of
//! least variance of the voxel positions. Its sign: the hinge (attachment ring) lies on
//! the larger radius near the ventricle, and the free edges lean in toward the axis on
//! the aortic side, so the radius of leaflet voxels *decreases* toward the aorta; the
//! direction is chosen so that cov(height, radius) < 0. The centre is refined by a
//! circle fit to the outermost voxels of each angular bin (the hinge ring, whose centre
//! is on the axis even for eccentric orifices) and put on the nadir plane: height 0 at
//! the lowest leaflet voxel (PHANTOM §2.2).

use nalgebra::{Matrix3, Point3, SymmetricEigen, Unit, Vector3};
use vt_volume::LabelVolume;

use crate::MedialError;

/// The valve axis: a centre on the nadir plane and a unit direction toward the aorta.
/// Cylindrical coordinates (angle, radius, height) are taken about it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValveAxis {
    pub centre: Point3<f64>,
    pub direction: Unit<Vector3<f64>>,
}

/// Cylindrical coordinates of a point about a [`ValveAxis`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylindrical {
    /// Angle in (−π, π] about the axis, from the frame's first reference direction.
    pub angle: f64,
    pub radius: f64,
    pub height: f64,
}

impl ValveAxis {
    /// An axis through `centre` along `direction` (normalised); errors on a zero or
    /// non-finite direction.
    pub fn new(centre: Point3<f64>, direction: Vector3<f64>) -> Result<Self, MedialError> {
        let n = direction.norm();
        if !(n.is_finite() && n > 1e-12 && centre.coords.iter().all(|c| c.is_finite())) {
            return Err(MedialError::Axis(format!(
                "centre {centre:?} and direction {direction:?}: expected finite values and a non-zero direction"
            )));
        }
        Ok(ValveAxis { centre, direction: Unit::new_unchecked(direction / n) })
    }

    /// The two reference directions perpendicular to the axis (right-handed with it). The
    /// first is the world axis least aligned with the direction, made perpendicular, so
    /// the frame is a fixed function of the axis.
    pub fn frame(&self) -> (Vector3<f64>, Vector3<f64>) {
        let d = self.direction.into_inner();
        let pick = (0..3).min_by(|&a, &b| d[a].abs().total_cmp(&d[b].abs())).unwrap_or(0);
        let mut e = Vector3::zeros();
        e[pick] = 1.0;
        let e1 = (e - d * d.dot(&e)).normalize();
        (e1, d.cross(&e1))
    }

    pub fn to_cylindrical(&self, p: &Point3<f64>) -> Cylindrical {
        let (e1, e2) = self.frame();
        let q = p - self.centre;
        let (x, y) = (q.dot(&e1), q.dot(&e2));
        Cylindrical { angle: y.atan2(x), radius: x.hypot(y), height: q.dot(&self.direction) }
    }

    pub fn from_cylindrical(&self, angle: f64, radius: f64, height: f64) -> Point3<f64> {
        let (e1, e2) = self.frame();
        self.centre + (e1 * angle.cos() + e2 * angle.sin()) * radius + self.direction.into_inner() * height
    }

    /// The unit radial direction at `angle`.
    pub fn radial(&self, angle: f64) -> Vector3<f64> {
        let (e1, e2) = self.frame();
        e1 * angle.cos() + e2 * angle.sin()
    }
}

/// World positions of the voxels holding any of `labels`, in voxel order.
pub(crate) fn leaflet_voxels(seg: &LabelVolume, labels: &[u16]) -> Vec<Point3<f64>> {
    let g = seg.geometry();
    seg.data()
        .iter()
        .enumerate()
        .filter(|(_, v)| labels.contains(v))
        .map(|(i, _)| {
            let [x, y, z] = g.ijk(i);
            g.voxel_to_world(&Point3::new(x as f64, y as f64, z as f64))
        })
        .collect()
}

/// Estimates the valve axis from the voxels of `labels` (see the module docs).
pub fn estimate_axis(seg: &LabelVolume, labels: &[u16]) -> Result<ValveAxis, MedialError> {
    let points = leaflet_voxels(seg, labels);
    if points.is_empty() {
        return Err(MedialError::NoLeafletVoxels { labels: labels.to_vec() });
    }
    if points.len() < 50 {
        return Err(MedialError::Axis(format!(
            "only {} leaflet voxels: expected at least 50 to find the valve axis",
            points.len()
        )));
    }
    let n = points.len() as f64;
    let mean = points.iter().fold(Vector3::zeros(), |s, p| s + p.coords) / n;
    let cov = points.iter().fold(Matrix3::zeros(), |s, p| {
        let d = p.coords - mean;
        s + d * d.transpose()
    }) / n;
    let eigen = SymmetricEigen::new(cov);
    let smallest = (0..3).min_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b])).unwrap_or(0);
    let mut axis = ValveAxis::new(Point3::from(mean), eigen.eigenvectors.column(smallest).into_owned())?;
    for _ in 0..3 {
        axis = orient_toward_aorta(axis, &points);
        axis.centre = refine_centre(&axis, &points);
    }
    for _ in 0..3 {
        axis = fit_rim_cylinder(&axis, &points);
        axis.centre = refine_centre(&axis, &points);
    }
    axis = orient_toward_aorta(axis, &points);
    let lowest = points.iter().map(|p| axis.to_cylindrical(p).height).fold(f64::INFINITY, f64::min);
    axis.centre += axis.direction.into_inner() * lowest;
    Ok(axis)
}

/// Flips the axis when the leaflet radius grows along it (the free edges must lean in
/// toward the aorta).
fn orient_toward_aorta(axis: ValveAxis, points: &[Point3<f64>]) -> ValveAxis {
    let cyl: Vec<Cylindrical> = points.iter().map(|p| axis.to_cylindrical(p)).collect();
    let n = cyl.len() as f64;
    let (mh, mr) = cyl.iter().fold((0.0, 0.0), |(h, r), c| (h + c.height, r + c.radius));
    let (mh, mr) = (mh / n, mr / n);
    let cov: f64 = cyl.iter().map(|c| (c.height - mh) * (c.radius - mr)).sum();
    if cov > 0.0 {
        ValveAxis { centre: axis.centre, direction: -axis.direction }
    } else {
        axis
    }
}

const CENTRE_BINS: usize = 72;

/// The 90th-percentile-radius voxel of each angular bin about `axis`: the hinge ring.
fn rim_points(axis: &ValveAxis, points: &[Point3<f64>]) -> Vec<Point3<f64>> {
    let mut bins: Vec<Vec<(f64, usize)>> = vec![Vec::new(); CENTRE_BINS];
    for (k, p) in points.iter().enumerate() {
        let c = axis.to_cylindrical(p);
        let b = (((c.angle + std::f64::consts::PI) / std::f64::consts::TAU) * CENTRE_BINS as f64) as usize;
        bins[b.min(CENTRE_BINS - 1)].push((c.radius, k));
    }
    bins.iter_mut()
        .filter(|b| b.len() >= 3)
        .map(|b| {
            b.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            points[b[(0.9 * (b.len() - 1) as f64).round() as usize].1]
        })
        .collect()
}

/// RMS deviation of `rim` from the best circle in the plane perpendicular to `direction`.
fn cylinder_residual(direction: &Vector3<f64>, rim: &[Point3<f64>]) -> f64 {
    let Ok(axis) = ValveAxis::new(rim[0], *direction) else { return f64::INFINITY };
    let (e1, e2) = axis.frame();
    let flat: Vec<(f64, f64)> = rim.iter().map(|p| ((p - rim[0]).dot(&e1), (p - rim[0]).dot(&e2))).collect();
    let Some((cx, cy)) = fit_circle(&flat) else { return f64::INFINITY };
    let radii: Vec<f64> = flat.iter().map(|(x, y)| (x - cx).hypot(y - cy)).collect();
    let mean = radii.iter().sum::<f64>() / radii.len() as f64;
    (radii.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / radii.len() as f64).sqrt()
}

/// Tilts the axis so that the hinge ring is as close as possible to a circular cylinder
/// about it (coarse-to-fine search over tilts of up to ≈ 35°). Principal directions
/// alone are misled by eccentric leaflets (a unicuspid dome tilts them by ≈ 30°).
fn fit_rim_cylinder(axis: &ValveAxis, points: &[Point3<f64>]) -> ValveAxis {
    let rim = rim_points(axis, points);
    if rim.len() < 8 {
        return *axis;
    }
    let (e1, e2) = axis.frame();
    let d0 = axis.direction.into_inner();
    let (mut best_a, mut best_b) = (0.0, 0.0);
    let mut best = cylinder_residual(&d0, &rim);
    for (range, step) in [(0.7, 0.05), (0.05, 0.005), (0.005, 0.0005)] {
        let n = (range / step) as i64;
        let (ca, cb) = (best_a, best_b);
        for i in -n..=n {
            for j in -n..=n {
                let (a, b) = (ca + i as f64 * step, cb + j as f64 * step);
                let r = cylinder_residual(&(d0 + e1 * a + e2 * b), &rim);
                if r < best {
                    (best, best_a, best_b) = (r, a, b);
                }
            }
        }
    }
    ValveAxis::new(axis.centre, d0 + e1 * best_a + e2 * best_b).unwrap_or(*axis)
}

/// A least-squares circle (Kåsa) through the 90th-percentile-radius voxel of each
/// angular bin, in the plane perpendicular to the axis; the new centre keeps the old
/// height. Percentiles rather than maxima keep one-voxel spurs from pulling the fit.
fn refine_centre(axis: &ValveAxis, points: &[Point3<f64>]) -> Point3<f64> {
    let mut bins: Vec<Vec<f64>> = vec![Vec::new(); CENTRE_BINS];
    for p in points {
        let c = axis.to_cylindrical(p);
        let b = (((c.angle + std::f64::consts::PI) / std::f64::consts::TAU) * CENTRE_BINS as f64) as usize;
        bins[b.min(CENTRE_BINS - 1)].push(c.radius);
    }
    let mut rim = Vec::new();
    for (b, radii) in bins.iter_mut().enumerate() {
        if radii.len() < 3 {
            continue;
        }
        radii.sort_by(f64::total_cmp);
        let r = radii[(0.9 * (radii.len() - 1) as f64).round() as usize];
        let a = -std::f64::consts::PI + (b as f64 + 0.5) / CENTRE_BINS as f64 * std::f64::consts::TAU;
        rim.push((r * a.cos(), r * a.sin()));
    }
    match fit_circle(&rim) {
        Some((cx, cy)) => {
            let (e1, e2) = axis.frame();
            axis.centre + e1 * cx + e2 * cy
        }
        None => axis.centre,
    }
}

/// Centre of the least-squares circle x² + y² + D x + E y + F = 0; None when the
/// points do not determine one (fewer than 3 bins, or collinear).
fn fit_circle(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    if points.len() < 3 {
        return None;
    }
    let mut ata = Matrix3::zeros();
    let mut atb = Vector3::zeros();
    for &(x, y) in points {
        let row = Vector3::new(x, y, 1.0);
        ata += row * row.transpose();
        atb += row * -(x * x + y * y);
    }
    let sol = ata.lu().solve(&atb)?;
    let (cx, cy) = (-sol[0] / 2.0, -sol[1] / 2.0);
    (cx.is_finite() && cy.is_finite()).then_some((cx, cy))
}
