//! Volumes with their physical geometry (RAS mm), and the operations on whole volumes.
//!
//! World space is RAS millimetres, as NIfTI and 3D Slicer; voxel data are x fastest.
//! Operations over whole volumes run on all cores (rayon) and give the same bits
//! whatever the thread count: each output voxel is computed by one task from inputs only.

mod geometry;
mod volume;

pub use geometry::{Geometry, GRID_TOLERANCE_MM};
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
