//! NIfTI-1 files: reading grayscale and label volumes (3D, or one frame of 4D)
//! and writing them with a clean, fresh header.
//!
//! Geometry follows the NIfTI rules: sform if sform_code > 0, else qform
//! (quaternion, qfac from `pixdim[0]`), else pixdim alone (method 1, RAS, origin 0).

mod header;
mod read;
mod vector;
mod write;

#[cfg(test)]
mod tests;

pub use header::{GeometrySource, NiftiInfo, VoxelType, MAX_VOXELS};
pub use read::{read_gray, read_gray_f64, read_header, read_labels};
pub use vector::{read_vector3, write_vector3};
pub use write::{write_binary, write_gray, write_gray_frames, write_labels, write_scalar};
