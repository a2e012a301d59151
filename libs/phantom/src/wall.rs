//! The aortic root wall (PHANTOM §2.3): the sinus of Valsalva between the nadir plane and
//! the STJ, an LVOT cylinder below and an ascending-aorta cylinder above. One sinus per
//! cusp (the fused BAV cusp and the UAV cusp have one sinus each).

use std::f64::consts::{PI, TAU};

use crate::cusp::Cusp;
use crate::params::ValveParams;

/// Position of φ inside its sinus, u_s ∈ [0, 1].
pub fn sinus_position(cusps: &[Cusp], phi: f64) -> f64 {
    let phi = phi.rem_euclid(TAU);
    for c in cusps {
        let rel = (phi - c.start).rem_euclid(TAU);
        if rel <= c.width {
            return rel / c.width;
        }
    }
    0.0
}

/// Inner wall radius R_w(φ, z) (undilated) and its slope ∂R_w/∂z.
pub fn wall_radius(p: &ValveParams, cusps: &[Cusp], phi: f64, z: f64) -> (f64, f64) {
    let h = p.sinus_height;
    if z <= 0.0 {
        return (p.annulus_radius, 0.0);
    }
    if z >= h {
        return (p.stj_radius, 0.0);
    }
    let shape = (PI * sinus_position(cusps, phi)).sin().max(0.0).sqrt();
    let radius =
        p.annulus_radius + (p.stj_radius - p.annulus_radius) * z / h + p.sinus_bulge * (PI * z / h).sin() * shape;
    let slope = (p.stj_radius - p.annulus_radius) / h + p.sinus_bulge * PI / h * (PI * z / h).cos() * shape;
    (radius, slope)
}

/// Fraction of a box filter of width `blur` centred at signed distance `d` (positive
/// inside) that lies inside a half-space: exact partial volume of a planar boundary.
pub fn ramp(d: f64, blur: f64) -> f64 {
    if blur <= 0.0 {
        return if d > 0.0 {
            1.0
        } else if d < 0.0 {
            0.0
        } else {
            0.5
        };
    }
    (d / blur + 0.5).clamp(0.0, 1.0)
}

/// Partial-volume fraction of a slab [lo, hi] (in signed distance `d`) under a box blur.
pub fn slab(d: f64, lo: f64, hi: f64, blur: f64) -> f64 {
    (ramp(d - lo, blur) - ramp(d - hi, blur)).max(0.0)
}
