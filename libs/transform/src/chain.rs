//! Chains of transforms, in **application order**, exactly as Greedy's `-r` list.
//!
//! A point is pushed through the transforms in the order they are listed:
//! `Chain::new(vec![T1, T2, T3])` maps x to `T3(T2(T1(x)))`.
//!
//! So Greedy's `-r warp.nii.gz affine.mat` is `Chain::new(vec![Transform::field(w), Transform::Affine(a)])`
//! and gives **ψ(x) = A(x + u(x))**: the warp acts first on the fixed point, then the
//! affine (GREEDY_NOTES §1.7). The chain that reslices moving into fixed also maps
//! fixed points to moving points; the reverse chain `[InverseAffine(a), field(u⁻¹)]`
//! (Greedy: `-r affine.mat,-1 inverse_warp.nii.gz`) maps moving points back to fixed.

use std::sync::Arc;

use nalgebra::{Matrix4, Point3};
use vt_volume::Geometry;

use crate::types::Outside;
use crate::{Affine, DisplacementField, TransformError};

/// One step of a chain.
#[derive(Debug, Clone, PartialEq)]
pub enum Transform {
    /// x ↦ A x + b (Greedy `affine.mat`).
    Affine(Affine),
    /// x ↦ A⁻¹ x (Greedy `affine.mat,-1`); the matrix stored is A itself.
    InverseAffine(Affine),
    /// x ↦ x + u(x) (Greedy `warp.nii.gz`). Shared, since fields are large.
    Field(Arc<DisplacementField>),
}

impl Transform {
    /// Wraps a field (moves it into an `Arc`).
    pub fn field(field: DisplacementField) -> Transform {
        Transform::Field(Arc::new(field))
    }
}

/// A step ready to evaluate: matrices are inverted once at construction.
#[derive(Debug, Clone)]
enum Step {
    Matrix(Matrix4<f64>),
    Field(Arc<DisplacementField>),
}

/// Transforms applied one after the other to a point, first listed first.
#[derive(Debug, Clone)]
pub struct Chain {
    transforms: Vec<Transform>,
    steps: Vec<Step>,
    outside: Outside,
}

impl Chain {
    /// A chain in application order (the first transform acts first on the point).
    /// Fails if an `InverseAffine` matrix is singular or a matrix is not finite.
    pub fn new(transforms: Vec<Transform>) -> Result<Chain, TransformError> {
        let mut steps = Vec::with_capacity(transforms.len());
        for (n, t) in transforms.iter().enumerate() {
            let step = match t {
                Transform::Affine(a) => Step::Matrix(a.matrix),
                Transform::InverseAffine(a) => Step::Matrix(a.matrix.try_inverse().ok_or_else(|| {
                    TransformError::Invalid(format!("transform {n} of the chain: inverse of a singular matrix"))
                })?),
                Transform::Field(f) => Step::Field(f.clone()),
            };
            if let Step::Matrix(m) = &step {
                if m.iter().any(|v| !v.is_finite()) {
                    return Err(TransformError::Invalid(format!("transform {n} of the chain: matrix is not finite")));
                }
            }
            steps.push(step);
        }
        Ok(Chain { transforms, steps, outside: Outside::Clamp })
    }

    /// The identity (empty chain).
    pub fn identity() -> Chain {
        Chain { transforms: Vec::new(), steps: Vec::new(), outside: Outside::Clamp }
    }

    /// Sets how fields are sampled outside their grid ([`Outside::Clamp`] by default;
    /// [`Outside::Zero`] reproduces Greedy's mesh mode `-rs`).
    pub fn with_outside(mut self, outside: Outside) -> Chain {
        self.outside = outside;
        self
    }

    pub fn outside(&self) -> Outside {
        self.outside
    }

    /// The transforms in application order.
    pub fn transforms(&self) -> &[Transform] {
        &self.transforms
    }

    pub fn is_empty(&self) -> bool {
        self.transforms.is_empty()
    }

    /// The map of the whole chain at one point: T_n(…T_2(T_1(p))).
    pub fn apply(&self, p: &Point3<f64>) -> Point3<f64> {
        self.steps.iter().fold(*p, |q, step| match step {
            Step::Matrix(m) => m.transform_point(&q),
            Step::Field(f) => f.apply_with(&q, self.outside),
        })
    }

    /// The chain as one displacement field on `grid`: u(x) = chain(x) − x
    /// (Greedy's `-rc`).
    pub fn to_field(&self, grid: &Geometry) -> DisplacementField {
        DisplacementField::from_fn(grid.clone(), |x| self.apply(x) - x)
    }
}
