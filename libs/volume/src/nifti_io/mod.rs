//! NIfTI-1 files: reading grayscale and label volumes (3D, or one frame of 4D)
//! and writing them with a clean, fresh header.
//!
//! Geometry follows the NIfTI rules: sform if sform_code > 0, else qform
//! (quaternion, qfac from `pixdim[0]`), else pixdim alone (method 1, RAS, origin 0).

mod anonymise;
mod header;
mod read;
mod source;
mod vector;
mod write;

#[cfg(test)]
mod fuzz_regressions;
#[cfg(test)]
mod tests;

pub use anonymise::{anonymise_nifti, anonymise_nifti_bytes, AnonymisedNifti, TEXT_FIELDS};
pub use header::{GeometrySource, NiftiInfo, VoxelType, MAX_VOXELS};
pub use read::{
    read_gray, read_gray_bytes, read_gray_f64, read_header, read_header_bytes, read_labels, read_labels_bytes,
};
pub use vector::{read_vector3, read_vector3_bytes, write_vector3};
pub use write::{write_binary, write_gray, write_gray_frames, write_labels, write_scalar};
