//! Parameterisations of the affine map for 12, 7 and 6 degrees of freedom, about an
//! initial transform, with the chain rule from the metric's matrix/translation
//! gradient to the parameters.
//!
//! A fixed RAS point X maps to `A (X − c) + c0 + s·t`: c is the fixed image centre, c0 the
//! image of c under the initial transform, so zero parameters reproduce the initial
//! transform. Parameters are scaled so that a unit change moves points ≈ one voxel
//! (s = mean spacing; matrix and rotation entries scaled by κ = s / radius of the image),
//! as Greedy's `GetOptimalParameterScaling`.

use nalgebra::{Matrix3, Vector3};

use crate::Dof;

/// The map from parameters to (A, b) at one pyramid level.
#[derive(Debug, Clone)]
pub(crate) struct AffineModel {
    pub dof: Dof,
    /// Linear part of the initial transform.
    pub m0: Matrix3<f64>,
    /// Fixed centre and its image under the initial transform.
    pub c: Vector3<f64>,
    pub c0: Vector3<f64>,
    pub kappa: f64,
    pub tscale: f64,
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rodrigues' rotation of the rotation vector `v` (axis × angle in radians).
pub(crate) fn rotation(v: &Vector3<f64>) -> Matrix3<f64> {
    let theta = v.norm();
    let k = skew(v);
    if theta < 1e-12 {
        return Matrix3::identity() + k;
    }
    Matrix3::identity() + k * (theta.sin() / theta) + k * k * ((1.0 - theta.cos()) / (theta * theta))
}

/// ∂R/∂v_i (Gallego & Yezzi 2015: `(v_i [v]× + [v × (I − R) e_i]×) R / |v|²`; `[e_i]×` at 0).
pub(crate) fn rotation_derivatives(v: &Vector3<f64>) -> [Matrix3<f64>; 3] {
    let theta2 = v.norm_squared();
    let e = [Vector3::x(), Vector3::y(), Vector3::z()];
    if theta2 < 1e-20 {
        return e.map(|ei| skew(&ei));
    }
    let r = rotation(v);
    let i_minus_r = Matrix3::identity() - r;
    e.map(|ei| {
        let w = v.cross(&(i_minus_r * ei));
        (skew(v) * v.dot(&ei) + skew(&w)) * r / theta2
    })
}

impl AffineModel {
    pub fn n_params(&self) -> usize {
        match self.dof {
            Dof::Affine12 => 12,
            Dof::Similarity7 => 7,
            Dof::Rigid6 => 6,
        }
    }

    /// Linear part of the transform for parameters `p`.
    fn linear(&self, p: &[f64]) -> Matrix3<f64> {
        match self.dof {
            Dof::Affine12 => self.m0 + Matrix3::from_row_slice(&p[0..9]) * self.kappa,
            Dof::Rigid6 | Dof::Similarity7 => {
                let r = rotation(&(Vector3::new(p[0], p[1], p[2]) * self.kappa));
                let scale = if self.dof == Dof::Similarity7 { (self.kappa * p[6]).exp() } else { 1.0 };
                r * self.m0 * scale
            }
        }
    }

    fn translation_params<'p>(&self, p: &'p [f64]) -> &'p [f64] {
        match self.dof {
            Dof::Affine12 => &p[9..12],
            _ => &p[3..6],
        }
    }

    /// (A, b) of the world map `X ↦ A X + b` for parameters `p`.
    pub fn matrix(&self, p: &[f64]) -> (Matrix3<f64>, Vector3<f64>) {
        let a = self.linear(p);
        let t = self.translation_params(p);
        let b = self.c0 + Vector3::new(t[0], t[1], t[2]) * self.tscale - a * self.c;
        (a, b)
    }

    /// Gradient w.r.t. the parameters from `g_a = ∂C/∂A` (with X − c as lever arm, i.e.
    /// Σ g (X − c)ᵀ) and `g_t = ∂C/∂b`.
    pub fn chain(&self, p: &[f64], g_a: &Matrix3<f64>, g_t: &Vector3<f64>) -> Vec<f64> {
        let gt = g_t * self.tscale;
        match self.dof {
            Dof::Affine12 => {
                let mut out: Vec<f64> = (0..9).map(|n| g_a[(n / 3, n % 3)] * self.kappa).collect();
                out.extend_from_slice(gt.as_slice());
                out
            }
            Dof::Rigid6 | Dof::Similarity7 => {
                let v = Vector3::new(p[0], p[1], p[2]) * self.kappa;
                let scale = if self.dof == Dof::Similarity7 { (self.kappa * p[6]).exp() } else { 1.0 };
                let d = rotation_derivatives(&v);
                let mut out: Vec<f64> =
                    d.iter().map(|di| g_a.component_mul(&(di * self.m0 * scale)).sum() * self.kappa).collect();
                out.extend_from_slice(gt.as_slice());
                if self.dof == Dof::Similarity7 {
                    out.push(g_a.component_mul(&self.linear(p)).sum() * self.kappa);
                }
                out
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_is_orthonormal_and_its_derivative_matches_finite_differences() {
        for v in [Vector3::new(0.3, -0.2, 0.5), Vector3::new(1e-9, 0.0, 0.0), Vector3::new(2.0, 1.0, -0.4)] {
            let r = rotation(&v);
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
            assert!((r.determinant() - 1.0).abs() < 1e-12);
            let d = rotation_derivatives(&v);
            for (i, di) in d.iter().enumerate() {
                let h = 1e-6;
                let mut vp = v;
                vp[i] += h;
                let mut vm = v;
                vm[i] -= h;
                let fd = (rotation(&vp) - rotation(&vm)) / (2.0 * h);
                assert!((fd - di).norm() < 1e-8, "axis {i} at {v:?}: {}", (fd - di).norm());
            }
        }
        // Rotation by π/2 about z maps x to y.
        let r = rotation(&Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
        assert!((r * Vector3::x() - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn chain_rule_matches_finite_differences_for_every_dof() {
        let m0 = Matrix3::new(1.02, 0.05, -0.01, -0.03, 0.97, 0.02, 0.01, -0.04, 1.05);
        // A linear test cost C(A, b) = <G, A> + <h, b> has ∂C/∂A = G and ∂C/∂b = h.
        let g = Matrix3::new(0.3, -1.0, 0.2, 0.5, 0.1, -0.7, 0.9, 0.4, -0.2);
        let h = Vector3::new(0.2, -0.5, 1.1);
        for dof in [Dof::Affine12, Dof::Similarity7, Dof::Rigid6] {
            let model = AffineModel {
                dof,
                m0,
                c: Vector3::new(10.0, -4.0, 3.0),
                c0: Vector3::new(11.0, -2.0, 2.5),
                kappa: 0.05,
                tscale: 0.8,
            };
            let n = model.n_params();
            let p: Vec<f64> = (0..n).map(|i| 0.3 * (i as f64 + 1.0).sin()).collect();
            let cost = |p: &[f64]| {
                let (a, b) = model.matrix(p);
                // The chain uses the lever arm X − c, i.e. the cost of A on centred points.
                g.component_mul(&a).sum() + h.dot(&(b + a * model.c))
            };
            let grad = model.chain(&p, &g, &h);
            for i in 0..n {
                let e = 1e-6;
                let mut pp = p.clone();
                pp[i] += e;
                let mut pm = p.clone();
                pm[i] -= e;
                let fd = (cost(&pp) - cost(&pm)) / (2.0 * e);
                assert!((fd - grad[i]).abs() < 1e-7, "{dof:?} param {i}: {} vs {fd}", grad[i]);
            }
            let (a0, b0) = model.matrix(&vec![0.0; n]);
            assert!((a0 - m0).norm() < 1e-15);
            assert!((a0 * model.c + b0 - model.c0).norm() < 1e-12);
        }
    }
}
