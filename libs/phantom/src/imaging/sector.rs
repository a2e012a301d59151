//! Where the TEE probe sits and which points its pyramid sector sees.
//!
//! The probe apex lies `apex_distance_mm` posterior of the valve (the esophagus sits
//! behind the aortic root), level with a look-at point on the valve axis. Beam
//! coordinates of a point d = x − apex: range r = |d|, azimuth θ = atan2(d·u, d·w),
//! elevation φ = atan2(d·v, d·w), with w the central beam, u the valve axis and
//! v = w × u. The sector is |θ| ≤ θ_max, |φ| ≤ φ_max, r ≤ depth: a scanned pyramid.

use nalgebra::{Point3, Vector3};

/// Probe frame and sector extent.
#[derive(Debug, Clone)]
pub(crate) struct Sector {
    pub apex: Point3<f64>,
    /// Central beam direction (apex → valve).
    pub w: Vector3<f64>,
    /// Azimuth direction (the valve axis).
    pub u: Vector3<f64>,
    /// Elevation direction.
    pub v: Vector3<f64>,
    pub half_angles: [f64; 2],
    pub depth: f64,
}

/// A point in beam coordinates.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BeamPoint {
    pub r: f64,
    pub theta: f64,
    pub phi: f64,
}

impl Sector {
    /// Places the probe for a valve whose axis passes through `centre` along `axis`.
    pub fn place(
        centre: &Point3<f64>,
        axis: &Vector3<f64>,
        axial_offset_mm: f64,
        apex_distance_mm: f64,
        half_angles: [f64; 2],
        depth: f64,
    ) -> Sector {
        let u = if axis.norm() > 0.0 { axis.normalize() } else { Vector3::z() };
        // RAS: posterior is −y. Take its part perpendicular to the valve axis; if the axis
        // itself runs anterior–posterior, fall back to right (−x is left in RAS, +x right).
        let posterior = Vector3::new(0.0, -1.0, 0.0);
        let mut p = posterior - u * posterior.dot(&u);
        if p.norm() < 1e-3 {
            let right = Vector3::new(1.0, 0.0, 0.0);
            p = right - u * right.dot(&u);
        }
        let p = p.normalize();
        let look_at = centre + u * axial_offset_mm;
        let w = -p;
        let v = w.cross(&u);
        Sector { apex: look_at + p * apex_distance_mm, w, u, v, half_angles, depth }
    }

    pub fn beam_point(&self, x: &Point3<f64>) -> BeamPoint {
        let d = x - self.apex;
        let (a, b, c) = (d.dot(&self.u), d.dot(&self.v), d.dot(&self.w));
        BeamPoint { r: d.norm(), theta: a.atan2(c), phi: b.atan2(c) }
    }

    pub fn contains(&self, p: &BeamPoint) -> bool {
        p.theta.abs() <= self.half_angles[0] && p.phi.abs() <= self.half_angles[1] && p.r <= self.depth
    }

    /// Unit direction of the ray at azimuth θ, elevation φ.
    pub fn ray_direction(&self, theta: f64, phi: f64) -> Vector3<f64> {
        (self.w + self.u * theta.tan() + self.v * phi.tan()).normalize()
    }

    /// Unit beam direction at a world point (from the apex).
    pub fn beam_direction(&self, x: &Point3<f64>) -> Vector3<f64> {
        let d = x - self.apex;
        let n = d.norm();
        if n > 0.0 {
            d / n
        } else {
            self.w
        }
    }
}

/// A regular grid in beam coordinates: r fastest, then θ, then φ.
#[derive(Debug, Clone)]
pub(crate) struct PolarGrid {
    pub r0: f64,
    pub dr: f64,
    pub nr: usize,
    pub theta0: f64,
    pub dtheta: f64,
    pub ntheta: usize,
    pub phi0: f64,
    pub dphi: f64,
    pub nphi: usize,
}

impl PolarGrid {
    pub fn len(&self) -> usize {
        self.nr * self.ntheta * self.nphi
    }

    pub fn r(&self, ir: usize) -> f64 {
        self.r0 + ir as f64 * self.dr
    }

    pub fn theta(&self, it: usize) -> f64 {
        self.theta0 + it as f64 * self.dtheta
    }

    pub fn phi(&self, ip: usize) -> f64 {
        self.phi0 + ip as f64 * self.dphi
    }

    /// Continuous (r, θ, φ) indices of a beam point.
    pub fn fractional_index(&self, p: &BeamPoint) -> [f64; 3] {
        [(p.r - self.r0) / self.dr, (p.theta - self.theta0) / self.dtheta, (p.phi - self.phi0) / self.dphi]
    }

    /// Trilinear interpolation of a complex field on this grid; zero outside.
    pub fn interpolate(&self, field: &[[f32; 2]], f: [f64; 3]) -> [f32; 2] {
        let n = [self.nr, self.ntheta, self.nphi];
        let mut base = [0usize; 3];
        let mut frac = [0f64; 3];
        for a in 0..3 {
            if f[a].is_nan() || f[a] < 0.0 || f[a] > (n[a] - 1) as f64 {
                return [0.0, 0.0];
            }
            let b = (f[a].floor() as usize).min(n[a].saturating_sub(2));
            base[a] = b;
            frac[a] = f[a] - b as f64;
        }
        let mut acc = [0f64; 2];
        for corner in 0..8usize {
            let mut weight = 1.0;
            let mut idx = [0usize; 3];
            for a in 0..3 {
                let up = (corner >> a) & 1;
                weight *= if up == 1 { frac[a] } else { 1.0 - frac[a] };
                idx[a] = (base[a] + up).min(n[a] - 1);
            }
            if weight == 0.0 {
                continue;
            }
            let s = field[idx[0] + self.nr * (idx[1] + self.ntheta * idx[2])];
            acc[0] += weight * s[0] as f64;
            acc[1] += weight * s[1] as f64;
        }
        [acc[0] as f32, acc[1] as f32]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn apex_is_posterior_of_the_valve_and_beams_point_at_it() {
        let c = Point3::new(10.0, 20.0, 30.0);
        let s = Sector::place(&c, &Vector3::z(), 8.0, 40.0, [0.6, 0.6], 120.0);
        assert_abs_diff_eq!(s.apex, Point3::new(10.0, -20.0, 38.0), epsilon = 1e-12);
        let look = Point3::new(10.0, 20.0, 38.0);
        let p = s.beam_point(&look);
        assert_abs_diff_eq!(p.r, 40.0, epsilon = 1e-12);
        assert_abs_diff_eq!(p.theta, 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(p.phi, 0.0, epsilon = 1e-12);
        // A point 10 mm up the valve axis at 40 mm depth: azimuth atan(10/40).
        let q = s.beam_point(&Point3::new(10.0, 20.0, 48.0));
        assert_abs_diff_eq!(q.theta, (10.0f64 / 40.0).atan(), epsilon = 1e-12);
        let dir = s.ray_direction(q.theta, q.phi);
        assert_abs_diff_eq!(dir, s.beam_direction(&Point3::new(10.0, 20.0, 48.0)), epsilon = 1e-12);
        assert!(s.contains(&q));
        assert!(!s.contains(&s.beam_point(&Point3::new(10.0, 20.0, 38.0 + 40.0))));
    }
}
