//! The registration engine: Greedy's affine and deformable methods (GREEDY_NOTES §1),
//! in RAS millimetres, deterministic: no random numbers at all (no NCC noise, no affine
//! jitter, no random search; Greedy seeds those from the clock — the affine MI's sample
//! jitter is a fixed hash of the voxel index) and the same bits for any thread count
//! (reductions in fixed chunks summed in order).
//!
//! - [`register_affine`]: 12 / 7 / 6 degrees of freedom, L-BFGS with analytic gradients,
//!   multi-resolution (`-n 100x50x10`: caps on metric evaluations per level).
//! - [`register_deformable`]: Greedy's compositive scheme and the stationary velocity
//!   field modes (with or without the Lie bracket), exact inverse in the velocity modes.
//! - [`Metric`]: SSD, NCC (box-sum gradient), MI and NMI (Greedy's quantile-binned
//!   partial-volume histogram, exact gradient); all four in affine and deformable mode.
//!
//! Results are `vt_transform::Affine` (fixed RAS point → moving RAS point) and
//! `vt_transform::DisplacementField` on the fixed grid: the full map fixed → moving is
//! `ψ(x) = A(x + u(x))`, the warp acting first, as Greedy's `-r warp.nii.gz affine.mat`.

mod affine;
mod deform;
mod grid;
mod lbfgs;
mod metric;
mod mutual_info;
mod params;
mod pyramid;
mod rigid;
mod svf;
#[cfg(test)]
mod testdata;

pub use affine::{register_affine, AffineResult, LevelReport};
pub use deform::{register_deformable, DeformableInputs, DeformableResult};
pub use metric::Metric;
pub use params::{
    AffineInit, AffineParams, Convergence, DeformableMode, DeformableParams, Dof, SmoothingSigma, GREEDY_NCC_NOISE,
};
pub use pyramid::{downsample, downsample_mask, level_geometry, pyramid_factors};

/// Errors of registration: bad parameters, incompatible inputs.
#[derive(Debug, thiserror::Error)]
pub enum RegistrationError {
    /// A parameter has a value outside its domain; names the parameter.
    #[error("parameter `{name}`: {message}")]
    Parameter { name: &'static str, message: String },
    /// Two inputs must share a grid and do not.
    #[error("{what}: {message}")]
    Grid { what: &'static str, message: String },
    /// A mask selects no voxel.
    #[error("{what} is empty: no voxel ≥ 0.5{detail}")]
    EmptyMask { what: &'static str, detail: String },
    #[error(transparent)]
    Volume(#[from] vt_volume::VolumeError),
    #[error(transparent)]
    Transform(#[from] vt_transform::TransformError),
}
