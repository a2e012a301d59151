//! Interpreting a parsed NIfTI-1 header: sizes, datatype, scaling and geometry.
//!
//! The `nifti` crate parses the 348 header bytes (and detects the byte order);
//! everything here checks the fields against what this crate can represent and
//! against what the file can hold, before any voxel buffer is allocated.

use std::path::Path;

use nalgebra::{Matrix3, Matrix4, Vector3};
use nifti::{Endianness, NiftiHeader};

use crate::{Geometry, VolumeError};

/// Largest number of voxels (all frames) a header may claim: 2^31.
pub const MAX_VOXELS: u64 = 1 << 31;

/// Voxel data types that are read and written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VoxelType {
    U8,
    I16,
    U16,
    I32,
    F32,
    F64,
}

impl VoxelType {
    /// NIfTI datatype code.
    pub fn code(self) -> i16 {
        match self {
            VoxelType::U8 => 2,
            VoxelType::I16 => 4,
            VoxelType::I32 => 8,
            VoxelType::F32 => 16,
            VoxelType::F64 => 64,
            VoxelType::U16 => 512,
        }
    }

    pub fn from_code(code: i16) -> Option<Self> {
        Some(match code {
            2 => VoxelType::U8,
            4 => VoxelType::I16,
            8 => VoxelType::I32,
            16 => VoxelType::F32,
            64 => VoxelType::F64,
            512 => VoxelType::U16,
            _ => return None,
        })
    }

    pub fn bytes(self) -> usize {
        match self {
            VoxelType::U8 => 1,
            VoxelType::I16 | VoxelType::U16 => 2,
            VoxelType::I32 | VoxelType::F32 => 4,
            VoxelType::F64 => 8,
        }
    }

    pub fn is_float(self) -> bool {
        matches!(self, VoxelType::F32 | VoxelType::F64)
    }
}

/// Which header fields gave the voxel → world affine (NIfTI methods 3, 2, 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeometrySource {
    Sform,
    Qform,
    Pixdim,
}

/// What a NIfTI header says, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct NiftiInfo {
    /// Spatial size (dim[1..=3]; missing axes are 1).
    pub dims: [usize; 3],
    /// Number of 3D frames (`dim[4]`, 1 for a 3D file).
    pub frames: usize,
    pub datatype: VoxelType,
    pub geometry: Geometry,
    pub geometry_source: GeometrySource,
    /// Effective intensity scaling `value = slope · stored + inter` (identity when
    /// the header has slope 0 or a non-finite slope).
    pub scl_slope: f64,
    pub scl_inter: f64,
    /// `pixdim[4]`: time between frames, in the header's time unit.
    pub frame_interval: f64,
    /// Whether any free-text field (descrip, aux_file, intent_name, db_name,
    /// data_type) is non-empty: such text may carry patient data.
    pub has_text_fields: bool,
    /// Byte offset of the voxel data in the (decompressed) file.
    pub(crate) vox_offset: u64,
    pub(crate) big_endian: bool,
}

impl NiftiInfo {
    pub(crate) fn frame_voxels(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    pub(crate) fn frame_bytes(&self) -> u64 {
        (self.frame_voxels() * self.datatype.bytes()) as u64
    }

    /// Offset + all frames: how many (decompressed) bytes the file must hold. Saturating: a
    /// forged `vox_offset` near 2^64 must not wrap around to a small size that passes the
    /// check against the file length (found by fuzzing).
    pub(crate) fn required_bytes(&self) -> u64 {
        self.vox_offset.saturating_add(self.frame_bytes().saturating_mul(self.frames as u64))
    }
}

fn field_error(path: &Path, field: &str, message: impl std::fmt::Display) -> VolumeError {
    VolumeError::File { path: path.to_path_buf(), message: format!("header field {field}: {message}") }
}

/// Checks a parsed header and derives what the readers need.
pub(crate) fn interpret(path: &Path, h: &NiftiHeader) -> Result<NiftiInfo, VolumeError> {
    if h.sizeof_hdr != 348 {
        let hint = if h.sizeof_hdr == 540 { " (NIfTI-2 is not supported)" } else { "" };
        return Err(field_error(path, "sizeof_hdr", format!("is {}, expected 348{hint}", h.sizeof_hdr)));
    }
    if &h.magic != b"n+1\0" {
        return Err(field_error(
            path,
            "magic",
            "is \"ni1\" (separate .hdr/.img pair), expected a single-file \"n+1\" NIfTI",
        ));
    }
    let (dims, frames) = sizes(path, h)?;
    let datatype = VoxelType::from_code(h.datatype).ok_or_else(|| {
        field_error(
            path,
            "datatype",
            format!("code {} is not supported (expected uint8, int16, uint16, int32, float32, float64)", h.datatype),
        )
    })?;
    let vox_offset = h.vox_offset;
    if !vox_offset.is_finite() || vox_offset < 352.0 || vox_offset.fract() != 0.0 {
        return Err(field_error(path, "vox_offset", format!("is {vox_offset}, expected an integer ≥ 352")));
    }
    let total_voxels = dims.iter().map(|&d| d as u64).product::<u64>() * frames as u64;
    if total_voxels > MAX_VOXELS {
        return Err(field_error(path, "dim", format!("claims {total_voxels} voxels, more than the limit 2^31")));
    }
    let (geometry, geometry_source) = geometry(path, h, dims)?;
    let (scl_slope, scl_inter) = if h.scl_slope != 0.0 && h.scl_slope.is_finite() {
        (h.scl_slope as f64, if h.scl_inter.is_finite() { h.scl_inter as f64 } else { 0.0 })
    } else {
        (1.0, 0.0)
    };
    let nonempty = |b: &[u8]| b.iter().any(|&c| c != 0 && c != b' ');
    let has_text_fields = nonempty(&h.descrip)
        || nonempty(&h.aux_file)
        || nonempty(&h.intent_name)
        || nonempty(&h.db_name)
        || nonempty(&h.data_type);
    Ok(NiftiInfo {
        dims,
        frames,
        datatype,
        geometry,
        geometry_source,
        scl_slope,
        scl_inter,
        frame_interval: h.pixdim[4] as f64,
        has_text_fields,
        vox_offset: vox_offset as u64,
        big_endian: h.endianness == Endianness::Big,
    })
}

/// Spatial dims and frame count from dim[]; more than 4 non-trivial axes is a
/// vector/tensor image that no scalar volume can hold.
fn sizes(path: &Path, h: &NiftiHeader) -> Result<([usize; 3], usize), VolumeError> {
    let ndim = h.dim[0] as i16;
    if !(1..=7).contains(&ndim) {
        return Err(field_error(path, "dim[0]", format!("is {ndim}, expected 1..=7")));
    }
    let ndim = ndim as usize;
    let mut size = [1usize; 7];
    for axis in 1..=ndim {
        let d = h.dim[axis] as i16;
        if d < 1 {
            return Err(field_error(path, &format!("dim[{axis}]"), format!("is {d}, expected ≥ 1")));
        }
        size[axis - 1] = d as usize;
    }
    if let Some(axis) = (5..=7).find(|&a| size[a - 1] != 1) {
        return Err(field_error(
            path,
            &format!("dim[{axis}]"),
            format!(
                "is {} (dim[0] = {ndim}, intent code {}): a vector or higher-dimensional image, expected a scalar 3D or 4D volume",
                size[axis - 1],
                h.intent_code
            ),
        ));
    }
    Ok(([size[0], size[1], size[2]], size[3]))
}

/// Millimetres per header spatial unit (xyzt_units bits 0–2; unknown means mm).
fn unit_to_mm(path: &Path, xyzt_units: u8) -> Result<f64, VolumeError> {
    match xyzt_units & 0x07 {
        0 | 2 => Ok(1.0),
        1 => Ok(1000.0),
        3 => Ok(1e-3),
        other => Err(field_error(path, "xyzt_units", format!("spatial unit code {other} is not a length"))),
    }
}

fn geometry(path: &Path, h: &NiftiHeader, dims: [usize; 3]) -> Result<(Geometry, GeometrySource), VolumeError> {
    let to_mm = unit_to_mm(path, h.xyzt_units)?;
    let geometry_error = |field: &str, e: VolumeError| match e {
        VolumeError::Geometry(m) => field_error(path, field, m),
        other => other,
    };
    if h.sform_code > 0 {
        let rows = [h.srow_x, h.srow_y, h.srow_z];
        let mut affine = Matrix4::identity();
        for (r, row) in rows.iter().enumerate() {
            for c in 0..4 {
                if !row[c].is_finite() {
                    return Err(field_error(path, "srow", format!("element ({r}, {c}) is not finite")));
                }
                affine[(r, c)] = row[c] as f64 * to_mm;
            }
        }
        let g = Geometry::from_affine(dims, &affine).map_err(|e| geometry_error("srow (sform)", e))?;
        return Ok((g, GeometrySource::Sform));
    }
    let spacing = pixdim_spacing(path, h, to_mm)?;
    if h.qform_code > 0 {
        let direction = quaternion_direction(path, h)?;
        let origin = [h.quatern_x, h.quatern_y, h.quatern_z].map(|v| v as f64 * to_mm);
        if origin.iter().any(|v| !v.is_finite()) {
            return Err(field_error(path, "quatern_x/y/z", "offset is not finite"));
        }
        let g = Geometry::with_direction(dims, spacing, origin, direction)
            .map_err(|e| geometry_error("quatern_b/c/d (qform)", e))?;
        return Ok((g, GeometrySource::Qform));
    }
    let g = Geometry::new(dims, spacing, [0.0; 3]).map_err(|e| geometry_error("pixdim", e))?;
    Ok((g, GeometrySource::Pixdim))
}

fn pixdim_spacing(path: &Path, h: &NiftiHeader, to_mm: f64) -> Result<[f64; 3], VolumeError> {
    let mut spacing = [0.0; 3];
    for (axis, spacing_axis) in spacing.iter_mut().enumerate() {
        let s = h.pixdim[axis + 1];
        if !s.is_finite() || s <= 0.0 {
            return Err(field_error(
                path,
                &format!("pixdim[{}]", axis + 1),
                format!("spacing is {s}, expected a finite positive number"),
            ));
        }
        *spacing_axis = s as f64 * to_mm;
    }
    Ok(spacing)
}

/// NIfTI method 2: rotation from the unit quaternion (b, c, d; a ≥ 0 implied),
/// with the third column flipped when qfac = pixdim[0] < 0.
fn quaternion_direction(path: &Path, h: &NiftiHeader) -> Result<Matrix3<f64>, VolumeError> {
    let (b, c, d) = (h.quatern_b as f64, h.quatern_c as f64, h.quatern_d as f64);
    if ![b, c, d].iter().all(|v| v.is_finite()) {
        return Err(field_error(path, "quatern_b/c/d", "quaternion is not finite"));
    }
    let bcd = b * b + c * c + d * d;
    if bcd > 1.0 + 1e-4 {
        return Err(field_error(path, "quatern_b/c/d", format!("b² + c² + d² = {bcd} exceeds 1")));
    }
    let a = (1.0 - bcd).max(0.0).sqrt();
    let n = (a * a + bcd).sqrt();
    let (a, b, c, d) = (a / n, b / n, c / n, d / n);
    let rotation = Matrix3::new(
        a * a + b * b - c * c - d * d,
        2.0 * (b * c - a * d),
        2.0 * (b * d + a * c),
        2.0 * (b * c + a * d),
        a * a + c * c - b * b - d * d,
        2.0 * (c * d - a * b),
        2.0 * (b * d - a * c),
        2.0 * (c * d + a * b),
        a * a + d * d - c * c - b * b,
    );
    let qfac = if h.pixdim[0] < 0.0 { -1.0 } else { 1.0 };
    Ok(rotation * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, qfac)))
}

/// Unit quaternion (b, c, d with a ≥ 0) and qfac of an orthonormal direction matrix.
pub(crate) fn direction_to_quaternion(direction: &Matrix3<f64>) -> ([f64; 3], f64) {
    let qfac = if direction.determinant() < 0.0 { -1.0 } else { 1.0 };
    let r = direction * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, qfac));
    let trace = r[(0, 0)] + r[(1, 1)] + r[(2, 2)];
    // Choose the largest of 4a², 4b², 4c², 4d² as pivot for a well-conditioned division.
    let (a, b, c, d) = if trace > 0.0 {
        let s = 2.0 * (1.0 + trace).sqrt(); // s = 4a
        (0.25 * s, (r[(2, 1)] - r[(1, 2)]) / s, (r[(0, 2)] - r[(2, 0)]) / s, (r[(1, 0)] - r[(0, 1)]) / s)
    } else if r[(0, 0)] > r[(1, 1)] && r[(0, 0)] > r[(2, 2)] {
        let s = 2.0 * (1.0 + r[(0, 0)] - r[(1, 1)] - r[(2, 2)]).sqrt(); // 4b
        ((r[(2, 1)] - r[(1, 2)]) / s, 0.25 * s, (r[(0, 1)] + r[(1, 0)]) / s, (r[(0, 2)] + r[(2, 0)]) / s)
    } else if r[(1, 1)] > r[(2, 2)] {
        let s = 2.0 * (1.0 - r[(0, 0)] + r[(1, 1)] - r[(2, 2)]).sqrt(); // 4c
        ((r[(0, 2)] - r[(2, 0)]) / s, (r[(0, 1)] + r[(1, 0)]) / s, 0.25 * s, (r[(1, 2)] + r[(2, 1)]) / s)
    } else {
        let s = 2.0 * (1.0 - r[(0, 0)] - r[(1, 1)] + r[(2, 2)]).sqrt(); // 4d
        ((r[(1, 0)] - r[(0, 1)]) / s, (r[(0, 2)] + r[(2, 0)]) / s, (r[(1, 2)] + r[(2, 1)]) / s, 0.25 * s)
    };
    let sign = if a < 0.0 { -1.0 } else { 1.0 };
    ([b * sign, c * sign, d * sign], qfac)
}
