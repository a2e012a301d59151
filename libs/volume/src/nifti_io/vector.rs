//! NIfTI-1 vector images with three components per voxel, the layout ITK (and so
//! Greedy) writes for `itk::VectorImage<float, 3>` displacement fields:
//! `dim = (5, nx, ny, nz, 1, 3)`, intent code 1007 (vector), component planes
//! stored one after the other (all x components, then all y, then all z).
//!
//! Values are returned exactly as stored (after scl_slope/scl_inter); what the
//! components mean (e.g. LPS displacements in mm) is the caller's business.
//! The header checks and size limits are those of the scalar reader.

use std::io::{Read, Write};
use std::path::Path;

use flate2::write::GzEncoder;
use flate2::Compression;
use nifti::NiftiHeader;
use rayon::prelude::*;

use super::header::{interpret, NiftiInfo, VoxelType, MAX_VOXELS};
use super::source::Source;
use super::write::{build_header, header_bytes, Frames};
use crate::{Volume, VolumeError};

/// NIfTI intent codes that may label a 3-vector image: none, displacement vector, vector.
const INTENT_NONE: i16 = 0;
const INTENT_DISPVECT: i16 = 1006;
const INTENT_VECTOR: i16 = 1007;
/// Deflate cannot expand more than ~1032:1 (as in the scalar reader).
const MAX_DEFLATE_RATIO: u64 = 1100;

fn file_error(path: &Path, message: impl Into<String>) -> VolumeError {
    VolumeError::File { path: path.to_path_buf(), message: message.into() }
}

/// Checks the 5D layout and returns the header's spatial interpretation (as if 3D).
fn interpret_vector(path: &Path, h: &NiftiHeader) -> Result<NiftiInfo, VolumeError> {
    let ndim = h.dim[0] as i16;
    let d = |axis: usize| h.dim[axis] as i16;
    if ndim != 5 {
        return Err(file_error(
            path,
            format!(
                "header field dim[0] is {ndim}, expected 5 for a vector image (dim = nx, ny, nz, 1, 3); \
                 a scalar volume is read with read_gray"
            ),
        ));
    }
    if d(4) != 1 {
        return Err(file_error(
            path,
            format!("header field dim[4] is {}, expected 1: time series of vector images are not supported", d(4)),
        ));
    }
    if d(5) != 3 {
        return Err(file_error(path, format!("header field dim[5] is {}, expected 3 vector components", d(5))));
    }
    if ![INTENT_NONE, INTENT_DISPVECT, INTENT_VECTOR].contains(&h.intent_code) {
        return Err(file_error(
            path,
            format!("header field intent_code is {}, expected 1007 (vector) or 1006 (displacement)", h.intent_code),
        ));
    }
    let mut spatial = h.clone();
    spatial.dim = [3, h.dim[1], h.dim[2], h.dim[3], 1, 1, 1, 1];
    let info = interpret(path, &spatial)?;
    let total = info.frame_voxels() as u64 * 3;
    if total > MAX_VOXELS {
        return Err(file_error(path, format!("header field dim claims {total} values, more than the limit 2^31")));
    }
    Ok(info)
}

/// Reads a 3-component vector image: one `[c0, c1, c2]` per voxel, as stored.
pub fn read_vector3(path: impl AsRef<Path>) -> Result<Volume<[f64; 3]>, VolumeError> {
    vector3_from(Source::File(path.as_ref()))
}

/// [`read_vector3`] of a file held in memory; `name` is only used in messages.
pub fn read_vector3_bytes(bytes: &[u8], name: impl AsRef<Path>) -> Result<Volume<[f64; 3]>, VolumeError> {
    vector3_from(Source::Bytes { name: name.as_ref(), bytes })
}

fn vector3_from(source: Source) -> Result<Volume<[f64; 3]>, VolumeError> {
    let path = source.name();
    let opened = source.open()?;
    let (file_len, gzip, mut stream) = (opened.stored_len, opened.gzip, opened.stream);
    let header = NiftiHeader::from_reader(&mut stream)
        .map_err(|e| file_error(path, format!("cannot read the NIfTI-1 header: {e}")))?;
    let info = interpret_vector(path, &header)?;
    let plane = info.frame_bytes();
    let required = info.vox_offset + 3 * plane;
    let capacity = if gzip { file_len.saturating_mul(MAX_DEFLATE_RATIO) } else { file_len };
    if required > capacity {
        return Err(file_error(
            path,
            format!("header fields dim/datatype/vox_offset claim {required} bytes, the file cannot hold them (truncated or corrupt)"),
        ));
    }
    let read_error =
        |e: std::io::Error| file_error(path, format!("truncated or corrupt file while reading voxel data: {e}"));
    let skip = info.vox_offset - 348;
    let skipped = std::io::copy(&mut (&mut stream).take(skip), &mut std::io::sink()).map_err(read_error)?;
    let mut bytes = Vec::new();
    (&mut stream).take(3 * plane).read_to_end(&mut bytes).map_err(read_error)?;
    std::io::copy(&mut stream, &mut std::io::sink()).map_err(read_error)?;
    if skipped < skip || (bytes.len() as u64) < 3 * plane {
        return Err(file_error(
            path,
            format!("truncated: header claims {required} bytes, the file holds {}", 348 + skipped + bytes.len() as u64),
        ));
    }
    let (slope, inter) = (info.scl_slope, info.scl_inter);
    let values = super::read::decode(&bytes, &info, |v| slope * v + inter);
    let n = info.frame_voxels();
    let data = (0..n).into_par_iter().map(|v| [values[v], values[n + v], values[2 * n + v]]).collect();
    Volume::from_vec(info.geometry, data)
}

/// Writes a 3-component vector image as ITK does: float32, `dim = (5, nx, ny, nz, 1, 3)`,
/// intent 1007, component planes, the fresh header of the scalar writer (sform = qform,
/// no text fields); gzip when the name ends in `.gz`; atomic.
pub fn write_vector3(path: impl AsRef<Path>, volume: &Volume<[f64; 3]>) -> Result<(), VolumeError> {
    let path = path.as_ref();
    let name = path.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    if !(name.ends_with(".nii") || name.ends_with(".nii.gz")) {
        return Err(file_error(path, "output file name must end in .nii or .nii.gz"));
    }
    let mut header = build_header(path, volume.geometry(), VoxelType::F32, Frames::ONE)?;
    header.dim[0] = 5;
    header.dim[4] = 1;
    header.dim[5] = 3;
    header.intent_code = INTENT_VECTOR;
    let head = header_bytes(&header);
    let n = volume.data().len();
    let mut data = vec![0u8; 3 * n * 4];
    data.par_chunks_mut(4).enumerate().for_each(|(m, b)| {
        let (component, voxel) = (m / n, m % n);
        b.copy_from_slice(&(volume.data()[voxel][component] as f32).to_le_bytes());
    });
    let gz = name.ends_with(".gz");
    vt_atomic_file::write_with(path, |file| {
        if gz {
            let mut enc = GzEncoder::new(file, Compression::new(6));
            enc.write_all(&head)?;
            enc.write_all(&data)?;
            enc.finish()?;
        } else {
            file.write_all(&head)?;
            file.write_all(&data)?;
        }
        Ok(())
    })
    .map_err(|source| VolumeError::Io { path: path.to_path_buf(), source })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Geometry;
    use nalgebra::Rotation3;

    fn field() -> Volume<[f64; 3]> {
        let r = Rotation3::from_euler_angles(0.1, -0.2, 0.3).into_inner();
        let g = Geometry::with_direction([5, 4, 3], [0.5, 1.0, 1.5], [10.0, -3.0, 2.0], r).unwrap();
        let data = (0..g.len()).map(|n| [n as f64 * 0.25, -(n as f64), 1.0 / (n as f64 + 1.0)]).collect();
        Volume::from_vec(g, data).unwrap()
    }

    #[test]
    fn round_trip_and_itk_layout() {
        let dir = tempfile::tempdir().unwrap();
        let v = field();
        for name in ["w.nii", "w.nii.gz"] {
            let p = dir.path().join(name);
            write_vector3(&p, &v).unwrap();
            let back = read_vector3(&p).unwrap();
            assert!(back.geometry().same_grid(v.geometry(), 1e-5));
            for (a, b) in back.data().iter().zip(v.data()) {
                for c in 0..3 {
                    assert_eq!(a[c], b[c] as f32 as f64);
                }
            }
        }
        // Raw layout: dim, intent, datatype and component planes (x plane first).
        let raw = std::fs::read(dir.path().join("w.nii")).unwrap();
        let i16_at = |o: usize| i16::from_le_bytes([raw[o], raw[o + 1]]);
        assert_eq!((40..56).step_by(2).map(i16_at).collect::<Vec<_>>(), vec![5, 5, 4, 3, 1, 3, 1, 1]);
        assert_eq!(i16_at(68), 1007);
        assert_eq!(i16_at(70), 16);
        let f32_at = |o: usize| f32::from_le_bytes([raw[o], raw[o + 1], raw[o + 2], raw[o + 3]]);
        let n = 60;
        assert_eq!(f32_at(352 + 4 * 7), 7.0 * 0.25);
        assert_eq!(f32_at(352 + 4 * (n + 7)), -7.0);
        assert_eq!(f32_at(352 + 4 * (2 * n + 7)), 1.0 / 8.0);
        assert_eq!(raw.len(), 352 + 3 * n * 4);
    }

    #[test]
    fn other_layouts_and_truncation_are_refused_with_the_field_named() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("w.nii");
        write_vector3(&p, &field()).unwrap();
        let raw = std::fs::read(&p).unwrap();
        let patched = |offset: usize, value: i16| {
            let mut b = raw.clone();
            b[offset..offset + 2].copy_from_slice(&value.to_le_bytes());
            let q = dir.path().join(format!("bad{offset}_{value}.nii"));
            std::fs::write(&q, b).unwrap();
            read_vector3(&q).unwrap_err().to_string()
        };
        assert!(patched(50, 2).contains("dim[5] is 2"), "{}", patched(50, 2));
        assert!(patched(48, 4).contains("dim[4] is 4"));
        assert!(patched(40, 3).contains("dim[0] is 3"));
        assert!(patched(68, 1005).contains("intent_code is 1005"));
        let short = dir.path().join("short.nii");
        std::fs::write(&short, &raw[..raw.len() - 10]).unwrap();
        assert!(read_vector3(&short).unwrap_err().to_string().contains("claim"));
        // A header claiming 32767³ voxels is refused before any allocation.
        let mut huge = raw.clone();
        for o in [42, 44, 46] {
            huge[o..o + 2].copy_from_slice(&32767i16.to_le_bytes());
        }
        let hp = dir.path().join("huge.nii");
        std::fs::write(&hp, huge).unwrap();
        assert!(read_vector3(&hp).unwrap_err().to_string().contains("limit"));
    }
}
