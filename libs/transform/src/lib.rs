//! Spatial transforms between image spaces, in RAS millimetres.
//!
//! Convention (DESIGN §3): registering moving M to fixed F gives a *pull-back* map
//! φ: F → M, φ(x_F) = x_M, as Greedy's warps. Resampling M∘φ lives on F's grid;
//! points (meshes) move from M to F with φ⁻¹.
//!
//! **Chain order**: a [`Chain`] is written in *application order* to a fixed point,
//! exactly like Greedy's `-r` list: `Chain::new(vec![T1, T2])` maps x to T2(T1(x)).
//! Greedy's `-r warp.nii.gz affine.mat` is `[Transform::field(u), Transform::Affine(A)]`
//! and gives ψ(x) = A(x + u(x)).
//!
//! - [`Affine`], [`DisplacementField`] (sampling, composition, Jacobian determinant, inverse);
//! - [`Chain`] of [`Transform`]s; [`move_points`], [`move_mesh`];
//! - reslicing through a chain onto any grid: [`reslice_linear`], [`reslice_nearest`], [`reslice_labels`];
//! - files: Greedy/c3d `.mat` and ITK transform files ([`read_affine`], [`write_mat`], [`write_itk`]),
//!   warps as NIfTI vector images with LPS displacements ([`read_warp`], [`write_warp`]).

mod affine_file;
mod chain;
mod field_ops;
mod inverse;
mod points;
mod reslice;
mod types;
mod warp_file;

#[cfg(test)]
mod tests;

pub use affine_file::{lps_to_ras, parse_affine, read_affine, read_mat, write_itk, write_mat};
pub use chain::{Chain, Transform};
pub use field_ops::fold_count;
pub use inverse::{InverseOptions, InverseReport};
pub use points::{move_mesh, move_points};
pub use reslice::{reslice_labels, reslice_linear, reslice_nearest};
pub use types::{Affine, DisplacementField, Outside};
pub use warp_file::{read_warp, write_warp};

/// Errors of transform construction, files and application.
#[derive(Debug, thiserror::Error)]
pub enum TransformError {
    #[error("{0}")]
    Invalid(String),
    #[error("{path}: {message}")]
    File { path: std::path::PathBuf, message: String },
    #[error(
        "inverse warp did not converge at voxel {voxel:?}: residual {residual_mm:.3e} mm after {iterations} iterations \
         (the field folds or is too large to invert by fixed-point iteration)"
    )]
    NotConverged { voxel: [usize; 3], iterations: usize, residual_mm: f64 },
    #[error(
        "inverse warp did not converge at point {point:?}: residual {residual_mm:.3e} mm after {iterations} iterations"
    )]
    NotConvergedAt { point: [f64; 3], iterations: usize, residual_mm: f64 },
    #[error(transparent)]
    Volume(#[from] vt_volume::VolumeError),
    #[error(transparent)]
    Mesh(#[from] vt_mesh::MeshError),
}
