//! Strain measures from an in-plane right Cauchy–Green tensor in an orthonormal frame.

use nalgebra::{Matrix2, Matrix3};

/// Everything valvetrack reports about the strain of one surface element, derived
/// from the in-plane right Cauchy–Green tensor C (2×2, orthonormal reference frame
/// e1, e2) under the incompressible-shell assumption λ3 = 1/J.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrainMeasures {
    /// In-plane right Cauchy–Green tensor C = FᵀF.
    pub cauchy_green: Matrix2<f64>,
    /// In-plane Green–Lagrange tensor E = ½(C − I).
    pub green_lagrange_2d: Matrix2<f64>,
    /// 3D Green–Lagrange tensor: the in-plane block, E33 = ½(λ3² − 1), E13 = E23 = 0.
    pub green_lagrange: Matrix3<f64>,
    /// Areal stretch J = sqrt(det C) (current area / reference area).
    pub areal_stretch: f64,
    /// Areal strain J − 1.
    pub areal: f64,
    /// sqrt(E:E) of the 3D tensor (includes E33).
    pub magnitude: f64,
    /// sqrt(E':E') with E' = E − tr(E)/3·I on the 3D tensor (the paper's definition, no ⅔ factor).
    pub effective: f64,
    /// Principal stretches: in-plane λ1 ≥ λ2 from eig(C), then λ3 = 1/J.
    pub principal_stretches: [f64; 3],
    /// Stretch along e1 (circumferential): sqrt(C11).
    pub stretch_e1: f64,
    /// Stretch along e2 (radial, in-plane normal to e1): sqrt(C22).
    pub stretch_e2: f64,
}

impl StrainMeasures {
    /// Measures of a symmetric positive-definite in-plane C. The caller guarantees
    /// det C > 0 (checked where C is built, where the triangle can be named).
    pub fn from_cauchy_green(c: Matrix2<f64>) -> Self {
        let c = symmetrise(c);
        let det = c[(0, 0)] * c[(1, 1)] - c[(0, 1)] * c[(1, 0)];
        let j = det.max(0.0).sqrt();
        let e2d = (c - Matrix2::identity()) * 0.5;
        let lambda3 = 1.0 / j;
        let mut e3d = Matrix3::zeros();
        e3d.fixed_view_mut::<2, 2>(0, 0).copy_from(&e2d);
        e3d[(2, 2)] = 0.5 * (lambda3 * lambda3 - 1.0);
        let magnitude = frobenius(&e3d);
        let deviator = e3d - Matrix3::identity() * (e3d.trace() / 3.0);
        let effective = frobenius(&deviator);
        let (l1, l2) = principal_in_plane(&c);
        StrainMeasures {
            cauchy_green: c,
            green_lagrange_2d: e2d,
            green_lagrange: e3d,
            areal_stretch: j,
            areal: j - 1.0,
            magnitude,
            effective,
            principal_stretches: [l1, l2, lambda3],
            stretch_e1: c[(0, 0)].max(0.0).sqrt(),
            stretch_e2: c[(1, 1)].max(0.0).sqrt(),
        }
    }

    /// The in-plane Green–Lagrange tensor as rows, for files.
    pub fn green_lagrange_2d_rows(&self) -> [[f64; 2]; 2] {
        let e = &self.green_lagrange_2d;
        [[e[(0, 0)], e[(0, 1)]], [e[(1, 0)], e[(1, 1)]]]
    }
}

fn symmetrise(c: Matrix2<f64>) -> Matrix2<f64> {
    let off = 0.5 * (c[(0, 1)] + c[(1, 0)]);
    Matrix2::new(c[(0, 0)], off, off, c[(1, 1)])
}

fn frobenius(m: &Matrix3<f64>) -> f64 {
    m.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Principal stretches of a symmetric 2×2 C in closed form (eigenvalues of C, square-rooted).
fn principal_in_plane(c: &Matrix2<f64>) -> (f64, f64) {
    let mean = 0.5 * (c[(0, 0)] + c[(1, 1)]);
    let half_diff = 0.5 * (c[(0, 0)] - c[(1, 1)]);
    let radius = (half_diff * half_diff + c[(0, 1)] * c[(0, 1)]).sqrt();
    ((mean + radius).max(0.0).sqrt(), (mean - radius).max(0.0).sqrt())
}

/// The paper's two-step strain (DESIGN §1 step 11, "paper mode"): tensors and areal
/// strains of step 1 (open → synthetic closed, FE) and step 2 (synthetic → tracked
/// closed) are added, E_total = E_FE + E_2D and ε_A = ε_A1 + ε_A2, each tensor in its
/// own step's reference frame as the paper does. The exact composition instead is
/// the strain of open → tracked directly (F = F2·F1, ε_A = A_closed/A_open − 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperStrain {
    /// E_FE + E_2D (3D, including both E33).
    pub green_lagrange: Matrix3<f64>,
    /// ε_A1 + ε_A2.
    pub areal: f64,
    /// sqrt(E:E) of the summed tensor.
    pub magnitude: f64,
    /// sqrt(E':E') of the summed tensor.
    pub effective: f64,
}

impl PaperStrain {
    pub fn sum(step1: &StrainMeasures, step2: &StrainMeasures) -> Self {
        let e = step1.green_lagrange + step2.green_lagrange;
        let deviator = e - Matrix3::identity() * (e.trace() / 3.0);
        PaperStrain {
            green_lagrange: e,
            areal: step1.areal + step2.areal,
            magnitude: frobenius(&e),
            effective: frobenius(&deviator),
        }
    }
}
