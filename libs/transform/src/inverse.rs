//! Inverse of a displacement field by fixed-point iteration, and inverse chains.
//!
//! For φ(x) = x + u(x), the inverse ψ(y) = y + v(y) satisfies φ(ψ(y)) = y, i.e.
//! v(y) = −u(y + v(y)). At every output voxel y (independently, so deterministic and
//! parallel) we iterate v ← −u(y + v) from v = −u(y). The map v ↦ −u(y + v) is a
//! contraction where |∂u/∂x| < 1, which holds for any fold-free smooth warp of the
//! size registration produces; the iteration stops when the residual
//! |v + u(y + v)| (= |φ(ψ(y)) − y|, in mm) is below the tolerance.

use std::sync::Arc;

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use vt_volume::Geometry;

use crate::chain::{Chain, Transform};
use crate::types::{voxel_centre, Outside};
use crate::{DisplacementField, TransformError};

/// Convergence criterion of the fixed-point inverse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InverseOptions {
    /// Stop at a voxel when |φ(ψ(y)) − y| < this (mm).
    pub tolerance_mm: f64,
    /// Give up (error) if a voxel has not converged after this many iterations.
    pub max_iterations: usize,
}

impl Default for InverseOptions {
    fn default() -> Self {
        InverseOptions { tolerance_mm: 1e-4, max_iterations: 200 }
    }
}

/// How the inversion went (all voxels converged).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InverseReport {
    /// Largest final residual |φ(ψ(y)) − y| over the grid (mm).
    pub max_residual_mm: f64,
    /// Most iterations any voxel needed.
    pub max_iterations_used: usize,
}

/// A converged point: (v, residual mm, iterations); or the last residual when it did not converge.
type PointInverse = Result<(Vector3<f64>, f64, usize), f64>;

fn invert_at(field: &DisplacementField, y: &Point3<f64>, options: &InverseOptions, outside: Outside) -> PointInverse {
    let mut v = -field.displacement_with(y, outside);
    let mut residual = f64::INFINITY;
    for iteration in 1..=options.max_iterations {
        let next = -field.displacement_with(&(y + v), outside);
        residual = (next - v).norm();
        v = next;
        if residual < options.tolerance_mm {
            // `residual` was measured before the last update: recompute it for v.
            let r = (v + field.displacement_with(&(y + v), outside)).norm();
            return Ok((v, r, iteration));
        }
    }
    Err(residual)
}

impl DisplacementField {
    /// The inverse field ψ = φ⁻¹ on `grid` (usually this field's own grid).
    /// Errors when any voxel fails to converge, naming the voxel and its residual.
    pub fn inverse(
        &self,
        grid: &Geometry,
        options: &InverseOptions,
    ) -> Result<(DisplacementField, InverseReport), TransformError> {
        if !(options.tolerance_mm > 0.0 && options.tolerance_mm.is_finite()) || options.max_iterations == 0 {
            return Err(TransformError::Invalid(format!(
                "inverse options: tolerance {} mm and {} iterations; expected a positive tolerance and ≥ 1 iteration",
                options.tolerance_mm, options.max_iterations
            )));
        }
        let results: Vec<PointInverse> = (0..grid.len())
            .into_par_iter()
            .map(|n| invert_at(self, &voxel_centre(grid, n), options, Outside::Clamp))
            .collect();
        let mut data = Vec::with_capacity(results.len());
        let mut report = InverseReport { max_residual_mm: 0.0, max_iterations_used: 0 };
        for (n, r) in results.into_iter().enumerate() {
            match r {
                Ok((v, residual, iterations)) => {
                    data.push(v);
                    report.max_residual_mm = report.max_residual_mm.max(residual);
                    report.max_iterations_used = report.max_iterations_used.max(iterations);
                }
                Err(residual_mm) => {
                    return Err(TransformError::NotConverged {
                        voxel: grid.ijk(n),
                        iterations: options.max_iterations,
                        residual_mm,
                    })
                }
            }
        }
        Ok((DisplacementField::from_vec(grid.clone(), data)?, report))
    }

    /// ψ(y) = φ⁻¹(y) at one point, by the same iteration (no field is built).
    pub fn inverse_apply(&self, y: &Point3<f64>, options: &InverseOptions) -> Result<Point3<f64>, TransformError> {
        invert_at(self, y, options, Outside::Clamp).map(|(v, _, _)| y + v).map_err(|residual_mm| {
            TransformError::NotConvergedAt { point: [y.x, y.y, y.z], iterations: options.max_iterations, residual_mm }
        })
    }
}

impl Chain {
    /// The inverse chain: reversed order, each affine inverted, each field replaced by
    /// its fixed-point inverse on its own grid. For `[field(u), Affine(A)]` this gives
    /// `[InverseAffine(A), field(u⁻¹)]`, Greedy's `-r affine.mat,-1 inverse_warp.nii.gz`.
    pub fn inverse(&self, options: &InverseOptions) -> Result<Chain, TransformError> {
        let mut out = Vec::with_capacity(self.transforms().len());
        for t in self.transforms().iter().rev() {
            out.push(match t {
                Transform::Affine(a) => Transform::InverseAffine(a.clone()),
                Transform::InverseAffine(a) => Transform::Affine(a.clone()),
                Transform::Field(f) => Transform::Field(Arc::new(f.inverse(f.geometry(), options)?.0)),
            });
        }
        Ok(Chain::new(out)?.with_outside(self.outside()))
    }
}
