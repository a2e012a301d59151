//! Writing NIfTI-1 single files, atomically, gzip-compressed when the name ends in `.gz`.
//!
//! Every written header is built fresh (never copied from an input): no free-text
//! field is set, so no patient data can travel along. sform and qform carry the
//! same voxel → RAS affine (codes 1, scanner anatomical), units are mm and s.

use std::io::Write;
use std::path::Path;

use flate2::write::GzEncoder;
use flate2::Compression;
use nifti::NiftiHeader;
use rayon::prelude::*;

use super::header::{direction_to_quaternion, VoxelType};
use crate::{BinaryVolume, Geometry, GrayVolume, LabelVolume, Volume, VolumeError, GRID_TOLERANCE_MM};

fn file_error(path: &Path, message: impl Into<String>) -> VolumeError {
    VolumeError::File { path: path.to_path_buf(), message: message.into() }
}

/// Writes a grayscale volume as `datatype`. For integer types values are rounded
/// to nearest and clamped to the type's range (NaN becomes 0); float types store
/// values as they are (f32 exactly, f64 widened). Never fails on values.
pub fn write_gray(path: impl AsRef<Path>, volume: &GrayVolume, datatype: VoxelType) -> Result<(), VolumeError> {
    write_scalar(path, volume, datatype)
}

/// [`write_gray`] for any scalar voxel type that widens to f64 exactly (f32, f64):
/// a float64 volume is stored without loss as `VoxelType::F64`.
pub fn write_scalar<T: Copy + Sync + Into<f64>>(
    path: impl AsRef<Path>,
    volume: &Volume<T>,
    datatype: VoxelType,
) -> Result<(), VolumeError> {
    let bytes = encode_gray(path.as_ref(), volume.data(), datatype)?;
    write_file(path.as_ref(), volume.geometry(), datatype, Frames::ONE, &bytes)
}

/// Writes a label map as `datatype`; a label that does not fit the type
/// (e.g. 300 as U8) is an error naming the voxel, nothing is written then.
pub fn write_labels(path: impl AsRef<Path>, labels: &LabelVolume, datatype: VoxelType) -> Result<(), VolumeError> {
    let path = path.as_ref();
    let bytes = encode(labels.data(), datatype, true, f64::from).map_err(|(n, v)| {
        let [i, j, k] = labels.geometry().ijk(n);
        file_error(path, format!("label {v} at voxel ({i}, {j}, {k}) does not fit the output datatype {datatype:?}"))
    })?;
    write_file(path, labels.geometry(), datatype, Frames::ONE, &bytes)
}

/// Writes a binary mask as uint8, values unchanged.
pub fn write_binary(path: impl AsRef<Path>, mask: &BinaryVolume) -> Result<(), VolumeError> {
    write_file(path.as_ref(), mask.geometry(), VoxelType::U8, Frames::ONE, mask.data())
}

/// Writes a 4D file (e.g. a cine) from frames on one grid, stored as `datatype`
/// with the value handling of [`write_gray`]; `frame_interval_s` goes to `pixdim[4]`.
pub fn write_gray_frames(
    path: impl AsRef<Path>,
    frames: &[GrayVolume],
    datatype: VoxelType,
    frame_interval_s: f64,
) -> Result<(), VolumeError> {
    let path = path.as_ref();
    let first = frames.first().ok_or_else(|| VolumeError::Invalid("no frames to write".into()))?;
    if let Some(n) = frames.iter().position(|f| !f.geometry().same_grid(first.geometry(), GRID_TOLERANCE_MM)) {
        return Err(VolumeError::GridMismatch(format!("{}: frame {n} is not on the grid of frame 0", path.display())));
    }
    let mut bytes = Vec::new();
    for frame in frames {
        bytes.extend(encode_gray(path, frame.data(), datatype)?);
    }
    let count = Frames { count: frames.len(), interval: frame_interval_s };
    write_file(path, first.geometry(), datatype, count, &bytes)
}

/// Gray values as stored: rounded and clamped for integer types, NaN → 0.
fn encode_gray<T: Copy + Sync + Into<f64>>(
    path: &Path,
    values: &[T],
    datatype: VoxelType,
) -> Result<Vec<u8>, VolumeError> {
    let float = datatype.is_float();
    let to_stored = |v: T| match v.into() {
        v if float => v,
        v if v.is_nan() => 0.0,
        v => v.round(),
    };
    encode(values, datatype, false, to_stored)
        .map_err(|(n, v)| file_error(path, format!("value {v} at voxel {n} cannot be stored")))
}

/// How many 3D frames a file holds, and the time between them (s).
#[derive(Clone, Copy)]
pub(crate) struct Frames {
    pub count: usize,
    pub interval: f64,
}

impl Frames {
    pub const ONE: Frames = Frames { count: 1, interval: 0.0 };
}

/// Little-endian bytes of `values` as `datatype`, via `to_stored`. Integer types
/// clamp, or with `strict` report the first value outside the range as
/// `(index, value)` (first in voxel order: chunks are scanned in order).
fn encode<T: Copy + Sync>(
    values: &[T],
    datatype: VoxelType,
    strict: bool,
    to_stored: impl Fn(T) -> f64 + Sync,
) -> Result<Vec<u8>, (usize, f64)> {
    const CHUNK: usize = 4096;
    let size = datatype.bytes();
    let mut out = vec![0u8; values.len() * size];
    let failures: Vec<Option<(usize, f64)>> = out
        .par_chunks_mut(size * CHUNK)
        .enumerate()
        .map(|(chunk, bytes)| {
            for (n, b) in bytes.chunks_exact_mut(size).enumerate() {
                let index = chunk * CHUNK + n;
                if let Err(v) = store(b, datatype, to_stored(values[index]), strict) {
                    return Some((index, v));
                }
            }
            None
        })
        .collect();
    match failures.into_iter().flatten().next() {
        Some(f) => Err(f),
        None => Ok(out),
    }
}

/// Stores one value; integer types clamp, or refuse out-of-range values when `strict`.
fn store(b: &mut [u8], datatype: VoxelType, v: f64, strict: bool) -> Result<(), f64> {
    macro_rules! int {
        ($t:ty) => {{
            let (lo, hi) = (<$t>::MIN as f64, <$t>::MAX as f64);
            if strict && !(lo..=hi).contains(&v) {
                return Err(v);
            }
            b.copy_from_slice(&(v.clamp(lo, hi) as $t).to_le_bytes());
        }};
    }
    match datatype {
        VoxelType::U8 => int!(u8),
        VoxelType::I16 => int!(i16),
        VoxelType::U16 => int!(u16),
        VoxelType::I32 => int!(i32),
        VoxelType::F32 => b.copy_from_slice(&(v as f32).to_le_bytes()),
        VoxelType::F64 => b.copy_from_slice(&v.to_le_bytes()),
    }
    Ok(())
}

/// A fresh header for `geometry` and `datatype` (nothing copied from any input).
pub(crate) fn build_header(
    path: &Path,
    geometry: &Geometry,
    datatype: VoxelType,
    frames: Frames,
) -> Result<NiftiHeader, VolumeError> {
    let mut dim = [3u16, 1, 1, 1, 1, 1, 1, 1];
    if frames.count > 1 {
        dim[0] = 4;
    }
    let sizes = [geometry.dims[0], geometry.dims[1], geometry.dims[2], frames.count];
    for (axis, &d) in sizes.iter().enumerate() {
        if d > i16::MAX as usize {
            return Err(file_error(path, format!("dimension {d} of axis {axis} exceeds the NIfTI-1 limit 32767")));
        }
        dim[axis + 1] = d as u16;
    }
    let (quaternion, qfac) = direction_to_quaternion(&geometry.direction);
    let affine = geometry.affine();
    let row = |r: usize| [0, 1, 2, 3].map(|c| affine[(r, c)] as f32);
    let s = geometry.spacing;
    Ok(NiftiHeader {
        dim,
        datatype: datatype.code(),
        bitpix: (datatype.bytes() * 8) as i16,
        pixdim: [qfac as f32, s.x as f32, s.y as f32, s.z as f32, frames.interval as f32, 0.0, 0.0, 0.0],
        vox_offset: 352.0,
        scl_slope: 1.0,
        scl_inter: 0.0,
        xyzt_units: 2 | 8,
        qform_code: 1,
        sform_code: 1,
        quatern_b: quaternion[0] as f32,
        quatern_c: quaternion[1] as f32,
        quatern_d: quaternion[2] as f32,
        quatern_x: geometry.origin.x as f32,
        quatern_y: geometry.origin.y as f32,
        quatern_z: geometry.origin.z as f32,
        srow_x: row(0),
        srow_y: row(1),
        srow_z: row(2),
        magic: *b"n+1\0",
        endianness: nifti::Endianness::Little,
        ..NiftiHeader::default()
    })
}

/// The 348 header bytes (little-endian) plus the 4-byte "no extensions" flag.
pub(crate) fn header_bytes(h: &NiftiHeader) -> Vec<u8> {
    let mut b = Vec::with_capacity(352);
    b.extend_from_slice(&h.sizeof_hdr.to_le_bytes());
    b.extend_from_slice(&h.data_type);
    b.extend_from_slice(&h.db_name);
    b.extend_from_slice(&h.extents.to_le_bytes());
    b.extend_from_slice(&h.session_error.to_le_bytes());
    b.push(h.regular);
    b.push(h.dim_info);
    h.dim.iter().for_each(|d| b.extend_from_slice(&d.to_le_bytes()));
    for v in [h.intent_p1, h.intent_p2, h.intent_p3] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    for v in [h.intent_code, h.datatype, h.bitpix, h.slice_start] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    h.pixdim.iter().for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
    for v in [h.vox_offset, h.scl_slope, h.scl_inter] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b.extend_from_slice(&h.slice_end.to_le_bytes());
    b.push(h.slice_code);
    b.push(h.xyzt_units);
    for v in [h.cal_max, h.cal_min, h.slice_duration, h.toffset] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b.extend_from_slice(&h.glmax.to_le_bytes());
    b.extend_from_slice(&h.glmin.to_le_bytes());
    let mut descrip = [0u8; 80];
    let n = h.descrip.len().min(80);
    descrip[..n].copy_from_slice(&h.descrip[..n]);
    b.extend_from_slice(&descrip);
    b.extend_from_slice(&h.aux_file);
    b.extend_from_slice(&h.qform_code.to_le_bytes());
    b.extend_from_slice(&h.sform_code.to_le_bytes());
    for v in [h.quatern_b, h.quatern_c, h.quatern_d, h.quatern_x, h.quatern_y, h.quatern_z] {
        b.extend_from_slice(&v.to_le_bytes());
    }
    for row in [h.srow_x, h.srow_y, h.srow_z] {
        row.iter().for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
    }
    b.extend_from_slice(&h.intent_name);
    b.extend_from_slice(&h.magic);
    debug_assert_eq!(b.len(), 348);
    b.extend_from_slice(&[0, 0, 0, 0]);
    b
}

fn is_gz(path: &Path) -> bool {
    path.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase().ends_with(".gz")).unwrap_or(false)
}

/// Header + data into a temporary file beside `path`, then renamed over it.
fn write_file(
    path: &Path,
    geometry: &Geometry,
    datatype: VoxelType,
    frames: Frames,
    data: &[u8],
) -> Result<(), VolumeError> {
    let name = path.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    if !(name.ends_with(".nii") || name.ends_with(".nii.gz")) {
        return Err(file_error(path, "output file name must end in .nii or .nii.gz"));
    }
    let header = header_bytes(&build_header(path, geometry, datatype, frames)?);
    let io = |source: std::io::Error| VolumeError::Io { path: path.to_path_buf(), source };
    vt_atomic_file::write_with(path, |file| {
        if is_gz(path) {
            let mut gz = GzEncoder::new(file, Compression::new(6));
            gz.write_all(&header)?;
            gz.write_all(data)?;
            gz.finish()?;
        } else {
            file.write_all(&header)?;
            file.write_all(data)?;
        }
        Ok(())
    })
    .map_err(io)
}
