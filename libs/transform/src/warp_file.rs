//! Warps as NIfTI vector images, exactly as Greedy writes them (GREEDY_NOTES §1.9):
//! `dim = (nx, ny, nz, 1, 3)`, intent vector (1007), float32, header geometry = the
//! reference grid, each voxel the displacement **in LPS mm**: p_lps(moving) =
//! p_lps(voxel centre) + w. Our fields are RAS, so components x and y change sign at
//! this boundary and nowhere else.

use std::path::Path;

use nalgebra::Vector3;
use vt_volume::{read_vector3, write_vector3, Volume};

use crate::{DisplacementField, TransformError};

/// Reads a Greedy/ITK warp (LPS displacements) as a RAS displacement field.
pub fn read_warp(path: impl AsRef<Path>) -> Result<DisplacementField, TransformError> {
    let v = read_vector3(path.as_ref())?;
    let geometry = v.geometry().clone();
    let data = v.into_data().into_iter().map(|[x, y, z]| Vector3::new(-x, -y, z)).collect();
    DisplacementField::from_vec(geometry, data)
}

/// Writes a RAS displacement field as a Greedy/ITK warp (float32, LPS, unrounded).
pub fn write_warp(path: impl AsRef<Path>, field: &DisplacementField) -> Result<(), TransformError> {
    let data = field.data().iter().map(|u| [-u.x, -u.y, u.z]).collect();
    let v = Volume::from_vec(field.geometry().clone(), data)?;
    Ok(write_vector3(path.as_ref(), &v)?)
}
