//! Operations that make new fields: from an affine, composition, and the Jacobian
//! determinant map with its fold count.
//!
//! Every output voxel is computed by one rayon task from the inputs only, so the
//! results are the same bits for any thread count.

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use vt_volume::{Geometry, Volume};

use crate::{Affine, DisplacementField};

impl DisplacementField {
    /// The field of an affine on `grid`: u(x) = A x + b − x, exact at voxel centres
    /// (and, because trilinear interpolation reproduces affine functions, inside the hull).
    pub fn from_affine(affine: &Affine, grid: &Geometry) -> DisplacementField {
        DisplacementField::from_fn(grid.clone(), |x| affine.apply(x) - x)
    }

    /// `φ_outer ∘ φ_inner` sampled on `grid`: x ↦ φ_outer(φ_inner(x)), i.e. `inner`
    /// acts first (the order of a Greedy `-r inner outer` list).
    pub fn compose(inner: &DisplacementField, outer: &DisplacementField, grid: &Geometry) -> DisplacementField {
        DisplacementField::from_fn(grid.clone(), |x| outer.apply(&inner.apply(x)) - x)
    }

    /// det(∂φ/∂x) of φ = x + u at every voxel, in world coordinates: the voxel-index
    /// derivatives (central differences, one-sided on the border, zero along an axis
    /// of size 1) are mapped through (direction · diag(spacing))⁻¹, so the result does
    /// not depend on the grid's spacing or orientation. 1 = volume preserved, ≤ 0 = fold.
    pub fn jacobian_determinant(&self) -> Volume<f64> {
        let g = self.geometry();
        let to_index = g.linear().try_inverse().unwrap_or_else(Matrix3::zeros);
        let dims = g.dims;
        let data = (0..g.len())
            .into_par_iter()
            .map(|n| {
                let ijk = g.ijk(n);
                let mut d_index = Matrix3::zeros();
                for axis in 0..3 {
                    d_index.set_column(axis, &self.index_derivative(ijk, axis, dims));
                }
                (Matrix3::identity() + d_index * to_index).determinant()
            })
            .collect();
        Volume::from_vec(g.clone(), data).unwrap_or_else(|_| Volume::filled(g.clone(), 1.0))
    }

    /// ∂u/∂(index along `axis`) at voxel `ijk` by finite differences.
    fn index_derivative(&self, ijk: [usize; 3], axis: usize, dims: [usize; 3]) -> Vector3<f64> {
        if dims[axis] < 2 {
            return Vector3::zeros();
        }
        let g = self.geometry();
        let mut lo = ijk;
        let mut hi = ijk;
        lo[axis] = ijk[axis].saturating_sub(1);
        hi[axis] = (ijk[axis] + 1).min(dims[axis] - 1);
        let at = |p: [usize; 3]| self.data()[g.index(p[0], p[1], p[2])];
        (at(hi) - at(lo)) / (hi[axis] - lo[axis]) as f64
    }

    /// Number of voxels where det(∂φ/∂x) ≤ 0.
    pub fn fold_count(&self) -> usize {
        fold_count(&self.jacobian_determinant())
    }
}

/// Voxels with a Jacobian determinant ≤ 0 (folds); NaN counts as a fold.
pub fn fold_count(jacobian: &Volume<f64>) -> usize {
    jacobian.data().iter().filter(|d| d.is_nan() || **d <= 0.0).count()
}
