//! Quadratic Bézier curves evaluated at a given arclength fraction (the v-maps of
//! PHANTOM §2.3 are arclength-uniform). Smooth in the control points, so central
//! differences of the maps stay accurate.

use nalgebra::{Point3, Vector3};

/// 16-point Gauss–Legendre nodes and weights on [−1, 1] (positive half; symmetric).
const GL_NODES: [f64; 8] = [
    0.095_012_509_837_637_44,
    0.281_603_550_779_258_9,
    0.458_016_777_657_227_4,
    0.617_876_244_402_643_8,
    0.755_404_408_355_003,
    0.865_631_202_387_831_7,
    0.944_575_023_073_232_6,
    0.989_400_934_991_649_9,
];
const GL_WEIGHTS: [f64; 8] = [
    0.189_450_610_455_068_5,
    0.182_603_415_044_923_6,
    0.169_156_519_395_002_5,
    0.149_595_988_816_576_7,
    0.124_628_971_255_533_9,
    0.095_158_511_682_492_8,
    0.062_253_523_938_647_9,
    0.027_152_459_411_754_1,
];

/// ∫ f over [a, b] by 16-point Gauss–Legendre (for smooth integrands).
pub fn integrate(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    let mut sum = 0.0;
    for (x, w) in GL_NODES.iter().zip(GL_WEIGHTS.iter()) {
        sum += w * (f(mid - half * x) + f(mid + half * x));
    }
    sum * half
}

/// A quadratic Bézier curve P0 → P2 with control point P1.
#[derive(Debug, Clone, Copy)]
pub struct QuadraticBezier {
    pub p0: Point3<f64>,
    pub p1: Point3<f64>,
    pub p2: Point3<f64>,
}

impl QuadraticBezier {
    pub fn at(&self, tau: f64) -> Point3<f64> {
        let s = 1.0 - tau;
        Point3::from(self.p0.coords * (s * s) + self.p1.coords * (2.0 * s * tau) + self.p2.coords * (tau * tau))
    }

    pub fn derivative(&self, tau: f64) -> Vector3<f64> {
        (self.p1 - self.p0) * (2.0 * (1.0 - tau)) + (self.p2 - self.p1) * (2.0 * tau)
    }

    /// Arclength from τ = 0 to `tau` (Gauss–Legendre; the speed is the square root of a
    /// quadratic, smooth for the non-degenerate curves used here, so 16 nodes reach ~1e-13).
    pub fn length_to(&self, tau: f64) -> f64 {
        integrate(&|t| self.derivative(t).norm(), 0.0, tau)
    }

    pub fn length(&self) -> f64 {
        self.length_to(1.0)
    }

    /// The point at arclength fraction `fraction` ∈ [0, 1] of the whole curve.
    pub fn at_length_fraction(&self, fraction: f64) -> Point3<f64> {
        self.at(self.parameter_at_length_fraction(fraction))
    }

    /// τ with length_to(τ) = fraction · length (Newton from τ = fraction, bisection-guarded).
    pub fn parameter_at_length_fraction(&self, fraction: f64) -> f64 {
        let fraction = fraction.clamp(0.0, 1.0);
        let total = self.length();
        if total.is_nan() || total <= 1e-300 || fraction == 0.0 || fraction == 1.0 {
            return fraction;
        }
        let target = fraction * total;
        let (mut lo, mut hi, mut tau) = (0.0, 1.0, fraction);
        for _ in 0..60 {
            let residual = self.length_to(tau) - target;
            if residual.abs() <= 1e-14 * total {
                break;
            }
            if residual > 0.0 {
                hi = tau;
            } else {
                lo = tau;
            }
            let speed = self.derivative(tau).norm();
            let next = if speed > 0.0 { tau - residual / speed } else { f64::NAN };
            tau = if next > lo && next < hi { next } else { 0.5 * (lo + hi) };
        }
        tau
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn length_of_a_straight_bezier_and_its_inverse() {
        let b = QuadraticBezier {
            p0: Point3::new(0.0, 0.0, 0.0),
            p1: Point3::new(1.0, 0.0, 0.0),
            p2: Point3::new(4.0, 0.0, 0.0),
        };
        assert!((b.length() - 4.0).abs() < 1e-12);
        // Non-uniform speed: the point at 30 % of the length is at x = 1.2.
        assert!((b.at_length_fraction(0.3).x - 1.2).abs() < 1e-12);
    }

    #[test]
    fn length_of_a_parabola_matches_closed_form() {
        // y = x² on [0, 1]: P0 (0,0), P1 (0.5,0), P2 (1,1); length = (2√5 + asinh 2)/4.
        let b = QuadraticBezier {
            p0: Point3::new(0.0, 0.0, 0.0),
            p1: Point3::new(0.5, 0.0, 0.0),
            p2: Point3::new(1.0, 1.0, 0.0),
        };
        let exact = (2.0 * 5f64.sqrt() + 2f64.asinh()) / 4.0;
        assert!((b.length() - exact).abs() < 1e-13);
        let tau = b.parameter_at_length_fraction(0.4);
        assert!((b.length_to(tau) - 0.4 * exact).abs() < 1e-13);
    }
}
