//! The uncoupled isotropic Lee–Sacks law under the thin-shell plane-stress condition.
//!
//! Ψ = c0/2 (Ī1 − 3) + c1/2 (exp(c2 (Ī1 − 3)²) − 1) + U(J),  Ī1 = J^(−2/3) I1,
//! evaluated at the block-diagonal 3D right Cauchy–Green tensor Ĉ = diag(C, C33) of a
//! Kirchhoff–Love shell (no transverse shear). C33 is not a degree of freedom: it is found
//! exactly from S33 = 0 by a local Newton iteration (static condensation), or set to
//! 1/det C in the incompressible limit. The isochoric/volumetric split makes the law stress
//! free at F = I, which the literal coupled form of the paper's text is not (FE_NOTES §0).
//!
//! Internally Ψ is written as a function of the two invariants I1 = tr C + C33 and
//! J = √(det C · C33); all first and second derivatives with respect to (C, C33) follow
//! from the chain rule through (I1, J), which keeps the exact tangent short.
//! Units: stresses and moduli in MPa (N/mm²), energies per reference volume in MPa.

use nalgebra::{Matrix2, Matrix3, Vector3};

/// 1 mmHg in MPa (133.322 Pa).
pub const MMHG_IN_MPA: f64 = 133.322e-6;

/// The volumetric part U(J) of the uncoupled law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VolumetricModel {
    /// U = k/2 (ln J)². FEBio's default `pressure_model` for uncoupled materials, and hence
    /// the default here: the paper simulated with FEBio's `uncoupled isotropic Lee-Sacks`,
    /// and at belly stretches the variants differ by 10–20 % in stress (FE_NOTES §4.1).
    #[default]
    LogSquared,
    /// U = k/2 (J − 1)², the form written in the paper's text (FEBio `pressure_model` Abaqus).
    Quadratic,
}

/// How the through-thickness stretch is determined.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Compressibility {
    /// Bulk modulus k [MPa] with the given U(J); C33 from S33 = 0.
    Compressible { bulk_modulus: f64, volumetric: VolumetricModel },
    /// k → ∞: J = 1, C33 = 1/det C.
    #[default]
    Incompressible,
}

/// Parameters of the uncoupled isotropic Lee–Sacks law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeeSacks {
    /// Neo-Hookean coefficient c0 [MPa] (small-strain shear modulus μ = c0).
    pub c0: f64,
    /// Exponential coefficient c1 [MPa].
    pub c1: f64,
    /// Exponential rate c2 [-].
    pub c2: f64,
    pub compressibility: Compressibility,
    /// Tangent scale factor TF (FEBio `tangent_scale`): c0 is multiplied by TF in the tangent
    /// only, never in the energy or stress. 1 gives the exact tangent.
    pub tangent_scale: f64,
}

impl Default for LeeSacks {
    /// The paper's parameters (c0 = 67 kPa, c1 = 13 kPa, c2 = 35, k = 5000 kPa) with FEBio's
    /// default volumetric model U = k/2 ln²J and the exact tangent.
    fn default() -> Self {
        LeeSacks {
            c0: 0.067,
            c1: 0.013,
            c2: 35.0,
            compressibility: Compressibility::Compressible {
                bulk_modulus: 5.0,
                volumetric: VolumetricModel::LogSquared,
            },
            tangent_scale: 1.0,
        }
    }
}

/// Errors of a material-point evaluation.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MaterialError {
    #[error("material: in-plane metric C = {c:?} is not positive definite (inverted or degenerate triangle)")]
    NotPositiveDefinite { c: [f64; 3] },
    #[error(
        "material: plane-stress condition S33 = 0 not solved at C = {c:?} (last C33 = {c33}, residual {residual})"
    )]
    PlaneStressDiverged { c: [f64; 3], c33: f64, residual: f64 },
    #[error("material: non-finite energy or stress at C = {c:?} (exponential overflow)")]
    NonFinite { c: [f64; 3] },
    #[error("material: invalid parameter {name} = {value}: {expected}")]
    InvalidParameter { name: &'static str, value: f64, expected: &'static str },
}

/// Plane-stress response at one material point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MembraneResponse {
    /// Energy per reference volume [MPa].
    pub energy: f64,
    /// In-plane second Piola–Kirchhoff stress (S11, S22, S12) [MPa].
    pub stress: Vector3<f64>,
    /// Condensed tangent dS/dE in Voigt form (11, 22, 12), acting on (dE11, dE22, 2 dE12).
    pub tangent: Matrix3<f64>,
    /// Through-thickness component C33 = λ3².
    pub c33: f64,
}

/// Derivatives of Ψ̂(I1, J) up to second order.
struct InvariantDerivatives {
    psi: f64,
    d_i: f64,
    d_j: f64,
    d_ii: f64,
    d_ij: f64,
    d_jj: f64,
}

impl LeeSacks {
    /// A neo-Hookean law with shear modulus μ (the Lee–Sacks law with c1 = 0).
    pub fn neo_hookean(mu: f64, compressibility: Compressibility) -> Self {
        LeeSacks { c0: mu, c1: 0.0, c2: 0.0, compressibility, tangent_scale: 1.0 }
    }

    /// The paper's parameters in the incompressible limit.
    pub fn incompressible() -> Self {
        LeeSacks { compressibility: Compressibility::Incompressible, ..Self::default() }
    }

    /// Checks that the parameters are physically admissible.
    pub fn validate(&self) -> Result<(), MaterialError> {
        let positive = |name, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(MaterialError::InvalidParameter { name, value, expected: "a finite value > 0" })
            }
        };
        let non_negative = |name, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(MaterialError::InvalidParameter { name, value, expected: "a finite value >= 0" })
            }
        };
        positive("c0", self.c0)?;
        non_negative("c1", self.c1)?;
        non_negative("c2", self.c2)?;
        positive("tangent_scale", self.tangent_scale)?;
        if let Compressibility::Compressible { bulk_modulus, .. } = self.compressibility {
            positive("k", bulk_modulus)?;
        }
        Ok(())
    }

    /// W(Ī1) and its first two derivatives, with c0 replaced by `c0`.
    fn isochoric(&self, c0: f64, i1_bar: f64) -> (f64, f64, f64) {
        let x = i1_bar - 3.0;
        let e = (self.c2 * x * x).exp();
        let w = 0.5 * c0 * x + 0.5 * self.c1 * (e - 1.0);
        let w1 = 0.5 * c0 + self.c1 * self.c2 * x * e;
        let w11 = self.c1 * self.c2 * e * (1.0 + 2.0 * self.c2 * x * x);
        (w, w1, w11)
    }

    /// Ψ̂(I1, J) = W(J^(−2/3) I1) + U(J) and its derivatives (compressible case).
    fn invariant_derivatives(
        &self,
        c0: f64,
        k: f64,
        volumetric: VolumetricModel,
        i1: f64,
        j: f64,
    ) -> InvariantDerivatives {
        let a = j.powf(-2.0 / 3.0);
        let i1_bar = a * i1;
        let (w, w1, w11) = self.isochoric(c0, i1_bar);
        let ln_j = j.ln();
        let (u, u1, u11) = match volumetric {
            VolumetricModel::LogSquared => (0.5 * k * ln_j * ln_j, k * ln_j / j, k * (1.0 - ln_j) / (j * j)),
            VolumetricModel::Quadratic => (0.5 * k * (j - 1.0) * (j - 1.0), k * (j - 1.0), k),
        };
        let di_bar_dj = -2.0 / 3.0 * i1_bar / j;
        InvariantDerivatives {
            psi: w + u,
            d_i: w1 * a,
            d_j: w1 * di_bar_dj + u1,
            d_ii: w11 * a * a,
            d_ij: w11 * a * di_bar_dj - 2.0 / 3.0 * w1 * a / j,
            d_jj: w11 * di_bar_dj * di_bar_dj + 10.0 / 9.0 * w1 * i1_bar / (j * j) + u11,
        }
    }

    /// Energy, in-plane stress, condensed tangent and C33 for the in-plane metric
    /// C = [[c11, c12], [c12, c22]]. `c33_guess` (e.g. the previous value) speeds up the
    /// local Newton iteration; `None` starts from the incompressible value 1/det C.
    pub fn membrane_response(
        &self,
        c: &Matrix2<f64>,
        c33_guess: Option<f64>,
    ) -> Result<MembraneResponse, MaterialError> {
        let key = [c[(0, 0)], c[(1, 1)], c[(0, 1)]];
        let det = c.determinant();
        if !(det > 0.0 && c[(0, 0)] > 0.0 && det.is_finite()) {
            return Err(MaterialError::NotPositiveDefinite { c: key });
        }
        let c_inv = Matrix2::new(c[(1, 1)], -c[(0, 1)], -c[(1, 0)], c[(0, 0)]) / det;
        let response = match self.compressibility {
            Compressibility::Incompressible => self.incompressible_response(c, det, &c_inv),
            Compressibility::Compressible { bulk_modulus, volumetric } => {
                self.compressible_response(c, det, &c_inv, bulk_modulus, volumetric, c33_guess)?
            }
        };
        let finite = response.energy.is_finite()
            && response.stress.iter().all(|v| v.is_finite())
            && response.tangent.iter().all(|v| v.is_finite());
        if finite {
            Ok(response)
        } else {
            Err(MaterialError::NonFinite { c: key })
        }
    }

    fn incompressible_response(&self, c: &Matrix2<f64>, det: f64, c_inv: &Matrix2<f64>) -> MembraneResponse {
        let c33 = 1.0 / det;
        let i1 = c.trace() + c33;
        let (w, w1, _) = self.isochoric(self.c0, i1);
        let (_, w1_t, w11_t) = self.isochoric(self.c0 * self.tangent_scale, i1);
        // A = ∂I1/∂C = I − C33 C⁻¹.
        let a = Matrix2::identity() - c_inv * c33;
        let stress = voigt(&(a * (2.0 * w1)));
        let tangent = outer(&a, &a) * (4.0 * w11_t) + (outer(c_inv, c_inv) + odot(c_inv, c_inv)) * (4.0 * w1_t * c33);
        MembraneResponse { energy: w, stress, tangent, c33 }
    }

    fn compressible_response(
        &self,
        c: &Matrix2<f64>,
        det: f64,
        c_inv: &Matrix2<f64>,
        k: f64,
        volumetric: VolumetricModel,
        c33_guess: Option<f64>,
    ) -> Result<MembraneResponse, MaterialError> {
        let tr = c.trace();
        let c33 = self.solve_plane_stress(c, tr, det, k, volumetric, c33_guess)?;
        let i1 = tr + c33;
        let j = (det * c33).sqrt();
        let d = self.invariant_derivatives(self.c0, k, volumetric, i1, j);
        // S = 2 ∂Ψ/∂C = 2 Ψ_I I + Ψ_J J C⁻¹ (in-plane block).
        let stress = voigt(&(Matrix2::identity() * (2.0 * d.d_i) + c_inv * (d.d_j * j)));
        let t = self.invariant_derivatives(self.c0 * self.tangent_scale, k, volumetric, i1, j);
        let tangent = condensed_tangent(&t, c_inv, j, c33);
        Ok(MembraneResponse { energy: d.psi, stress, tangent, c33 })
    }

    /// Solves ∂Ψ/∂C33 = 0 (S33 = 0) for C33 by safeguarded Newton iteration.
    fn solve_plane_stress(
        &self,
        c: &Matrix2<f64>,
        tr: f64,
        det: f64,
        k: f64,
        volumetric: VolumetricModel,
        guess: Option<f64>,
    ) -> Result<f64, MaterialError> {
        let g = |c33: f64| {
            let j = (det * c33).sqrt();
            let d = self.invariant_derivatives(self.c0, k, volumetric, tr + c33, j);
            let dj = j / (2.0 * c33);
            let first = d.d_i + d.d_j * dj;
            let second = d.d_ii + 2.0 * d.d_ij * dj + d.d_jj * dj * dj - d.d_j * j / (4.0 * c33 * c33);
            (first, second)
        };
        let mut c33 = match guess {
            Some(v) if v.is_finite() && v > 0.0 => v,
            _ => 1.0 / det,
        };
        let scale = self.c0 + k;
        let (mut r, mut dr) = g(c33);
        for _ in 0..60 {
            if r.abs() <= 1e-14 * scale {
                return Ok(c33);
            }
            let mut step = if dr > 0.0 && dr.is_finite() { -r / dr } else { -r.signum() * 0.1 * c33 };
            // Keep C33 positive and never let |residual| grow (backtracking).
            let mut accepted = false;
            for _ in 0..40 {
                let trial = c33 + step;
                if trial > 0.0 {
                    let (tr_r, tr_dr) = g(trial);
                    if tr_r.is_finite() && tr_r.abs() < r.abs() {
                        c33 = trial;
                        r = tr_r;
                        dr = tr_dr;
                        accepted = true;
                        break;
                    }
                }
                step *= 0.5;
            }
            if !accepted {
                break;
            }
        }
        if r.abs() <= 1e-10 * scale {
            Ok(c33)
        } else {
            Err(MaterialError::PlaneStressDiverged { c: [c[(0, 0)], c[(1, 1)], c[(0, 1)]], c33, residual: r })
        }
    }

    /// Plane-stress Lamé constants (λ_ps, μ) of the small-strain response, from the exact
    /// condensed tangent at C = I: ℂ1111 = λ_ps + 2μ, ℂ1122 = λ_ps. Used for the bending moduli.
    pub fn plane_stress_lame(&self) -> Result<(f64, f64), MaterialError> {
        let exact = LeeSacks { tangent_scale: 1.0, ..*self };
        let r = exact.membrane_response(&Matrix2::identity(), Some(1.0))?;
        Ok((r.tangent[(0, 1)], r.tangent[(2, 2)]))
    }
}

/// Condensed tangent 4[Ψ_CC − Ψ_Cc Ψ_cC / Ψ_cc] (c = C33) in Voigt form.
fn condensed_tangent(d: &InvariantDerivatives, c_inv: &Matrix2<f64>, j: f64, c33: f64) -> Matrix3<f64> {
    let id = Matrix2::identity();
    let ci = voigt(c_inv);
    let iv = voigt(&id);
    // ∂²Ψ/∂C∂C (tensor, then ×4 for ℂ).
    let psi_cc = outer(&id, &id) * d.d_ii
        + (outer(&id, c_inv) + outer(c_inv, &id)) * (0.5 * j * d.d_ij)
        + outer(c_inv, c_inv) * (0.25 * j * j * d.d_jj + 0.25 * j * d.d_j)
        - odot(c_inv, c_inv) * (0.5 * j * d.d_j);
    let dj = j / (2.0 * c33);
    // ∂²Ψ/∂C∂C33 (symmetric 2×2 in Voigt order, no factor 2 on the shear slot).
    let psi_cz = iv * (d.d_ii + d.d_ij * dj) + ci * (0.5 * j * d.d_ij + 0.5 * j * dj * d.d_jj + 0.25 * j / c33 * d.d_j);
    let psi_zz = d.d_ii + 2.0 * d.d_ij * dj + d.d_jj * dj * dj - d.d_j * j / (4.0 * c33 * c33);
    (psi_cc - psi_cz * psi_cz.transpose() / psi_zz) * 4.0
}

/// Symmetric 2×2 tensor as the Voigt vector (11, 22, 12).
pub(crate) fn voigt(a: &Matrix2<f64>) -> Vector3<f64> {
    Vector3::new(a[(0, 0)], a[(1, 1)], a[(0, 1)])
}

const VOIGT_PAIRS: [(usize, usize); 3] = [(0, 0), (1, 1), (0, 1)];

/// (A ⊗ B)_ijkl = A_ij B_kl in Voigt form.
fn outer(a: &Matrix2<f64>, b: &Matrix2<f64>) -> Matrix3<f64> {
    Matrix3::from_fn(|r, s| {
        let (i, j) = VOIGT_PAIRS[r];
        let (k, l) = VOIGT_PAIRS[s];
        a[(i, j)] * b[(k, l)]
    })
}

/// (A ⊙ B)_ijkl = ½ (A_ik B_jl + A_il B_jk) in Voigt form.
fn odot(a: &Matrix2<f64>, b: &Matrix2<f64>) -> Matrix3<f64> {
    Matrix3::from_fn(|r, s| {
        let (i, j) = VOIGT_PAIRS[r];
        let (k, l) = VOIGT_PAIRS[s];
        0.5 * (a[(i, k)] * b[(j, l)] + a[(i, l)] * b[(j, k)])
    })
}

#[cfg(test)]
#[path = "material_tests.rs"]
mod tests;
