//! Volumes with their physical geometry (RAS mm), and the operations on whole volumes.
//!
//! World space is RAS millimetres, as NIfTI and 3D Slicer; voxel data are x fastest.
//! Operations over whole volumes run on all cores (rayon) and give the same bits
//! whatever the thread count: each output voxel is computed by one task from inputs only.
//!
//! - [`nifti_io`]: NIfTI-1 `.nii`/`.nii.gz` read (3D, or one frame of 4D) and atomic write.
//! - sampling (`Volume::sample_*`), [`resample_linear`], [`resample_nearest`].
//! - [`gaussian_smooth`], [`gaussian_smooth_with`]: separable, replicate boundary, sampled
//!   or ITK-recursive kernel.
//! - [`distance_transform`], [`signed_distance`]: exact Euclidean, anisotropic spacing.
//! - [`marching_cubes`], [`marching_cubes_label`]: closed, oriented iso-surfaces in world mm.

mod distance;
mod geometry;
mod lines;
pub mod nifti_io;
mod resample;
mod sample;
mod smooth;
mod surface;
#[cfg(test)]
mod surface_tests;
#[cfg(test)]
mod test_util;
mod volume;

pub use distance::{distance_transform, signed_distance};
pub use geometry::{Geometry, GRID_TOLERANCE_MM};
pub use nifti_io::{
    read_gray, read_gray_f64, read_header, read_labels, read_vector3, write_binary, write_gray, write_gray_frames,
    write_labels, write_scalar, write_vector3, GeometrySource, NiftiInfo, VoxelType,
};
pub use resample::{resample_linear, resample_nearest};
pub use smooth::{gaussian_smooth, gaussian_smooth_with, half_kernel, GaussianKernel, Sigma, Smoothable};
pub use surface::{marching_cubes, marching_cubes_label, IsoSurface};
pub use volume::{BinaryVolume, GrayVolume, LabelVolume, Volume};

/// Errors from volume construction, files and operations. Each names what and where.
#[derive(Debug, thiserror::Error)]
pub enum VolumeError {
    #[error("invalid geometry: {0}")]
    Geometry(String),
    #[error("{path}: {message}")]
    File { path: std::path::PathBuf, message: String },
    #[error("{path}: {source}")]
    Io { path: std::path::PathBuf, source: std::io::Error },
    #[error("grids differ: {0}")]
    GridMismatch(String),
    #[error("{0}")]
    Invalid(String),
}
