//! Hyperelastic constant-strain triangle (CST) membrane under exact plane stress.
//!
//! F = Σ_a x_a ⊗ ∇N_a (3×2, in the reference triangle's own orthonormal frame), C = FᵀF,
//! W = A₀ h Ψ(C), f_a = A₀ h F S ∇N_a, K_ab = A₀ h [Bᵀ_a ℂ B_b + (∇N_a·S∇N_b) I₃].
//! One-point integration is exact for linear triangles.

use nalgebra::{Matrix2, Matrix3, Matrix3x2, SMatrix, SVector, Vector2, Vector3};

use crate::material::{LeeSacks, MaterialError, MembraneResponse};

/// Reference data of one membrane triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MembraneReference {
    /// Reference area A₀ [mm²].
    pub area: f64,
    /// Shape-function gradients in the reference frame (2-vectors), one per vertex.
    pub grad_n: [Vector2<f64>; 3],
    /// Orthonormal in-plane basis (E₁, E₂) of the reference triangle, for output tensors.
    pub frame: [Vector3<f64>; 2],
}

/// Energy, gradient and (optionally) Hessian of one element over its 3 vertices.
#[derive(Debug, Clone, PartialEq)]
pub struct MembraneEval {
    pub energy: f64,
    pub gradient: SVector<f64, 9>,
    pub hessian: Option<SMatrix<f64, 9, 9>>,
    pub response: MembraneResponse,
    /// In-plane deformation gradient (3×2, columns along E₁, E₂).
    pub deformation_gradient: Matrix3x2<f64>,
}

impl MembraneReference {
    /// `None` for a degenerate (zero-area) reference triangle.
    pub fn new(x: [Vector3<f64>; 3]) -> Option<Self> {
        let e1 = x[1] - x[0];
        let e2 = x[2] - x[0];
        let normal = e1.cross(&e2);
        let twice_area = normal.norm();
        if twice_area.is_nan() || twice_area <= 1e-14 * e1.norm_squared().max(e2.norm_squared()) {
            return None;
        }
        let b1 = e1.normalize();
        let b2 = (normal / twice_area).cross(&b1);
        let d = Matrix2::new(e1.dot(&b1), e2.dot(&b1), e1.dot(&b2), e2.dot(&b2));
        let d_inv = d.try_inverse()?;
        let g2 = Vector2::new(d_inv[(0, 0)], d_inv[(0, 1)]);
        let g3 = Vector2::new(d_inv[(1, 0)], d_inv[(1, 1)]);
        Some(MembraneReference { area: 0.5 * twice_area, grad_n: [-g2 - g3, g2, g3], frame: [b1, b2] })
    }

    pub fn deformation_gradient(&self, x: &[Vector3<f64>; 3]) -> Matrix3x2<f64> {
        x.iter().zip(&self.grad_n).map(|(xa, g)| xa * g.transpose()).sum()
    }

    /// Element energy, internal force and tangent at current positions `x`.
    pub fn evaluate(
        &self,
        material: &LeeSacks,
        thickness: f64,
        x: &[Vector3<f64>; 3],
        with_hessian: bool,
    ) -> Result<MembraneEval, MaterialError> {
        let f = self.deformation_gradient(x);
        let c = f.transpose() * f;
        let r = material.membrane_response(&c, None)?;
        let vol = self.area * thickness;
        let f0: Vector3<f64> = f.column(0).into();
        let f1: Vector3<f64> = f.column(1).into();
        // B_a: rows (E11, E22, 2E12), columns x, y, z of vertex a.
        let b: [Matrix3<f64>; 3] = std::array::from_fn(|a| {
            let g = self.grad_n[a];
            Matrix3::from_rows(&[(f0 * g[0]).transpose(), (f1 * g[1]).transpose(), (f1 * g[0] + f0 * g[1]).transpose()])
        });
        let mut gradient = SVector::<f64, 9>::zeros();
        for (a, ba) in b.iter().enumerate() {
            gradient.fixed_rows_mut::<3>(3 * a).copy_from(&(ba.transpose() * r.stress * vol));
        }
        let hessian = with_hessian.then(|| {
            let s = Matrix2::new(r.stress[0], r.stress[2], r.stress[2], r.stress[1]);
            let mut k = SMatrix::<f64, 9, 9>::zeros();
            for a in 0..3 {
                for c in 0..3 {
                    let geo = self.grad_n[a].dot(&(s * self.grad_n[c]));
                    let block = (b[a].transpose() * r.tangent * b[c] + Matrix3::identity() * geo) * vol;
                    k.fixed_view_mut::<3, 3>(3 * a, 3 * c).copy_from(&block);
                }
            }
            k
        });
        Ok(MembraneEval { energy: vol * r.energy, gradient, hessian, response: r, deformation_gradient: f })
    }
}
