//! Reading NIfTI-1 files (`.nii`, `.nii.gz`) into volumes.
//!
//! Only the requested frame is held in memory. Before any voxel buffer is
//! allocated the header's claimed size is checked against the voxel limit and
//! against what the file can hold (its length, or for gzip the deflate
//! maximum ratio), so a lying header cannot make us allocate gigabytes.

use std::io::Read;
use std::path::Path;

use nifti::NiftiHeader;
use rayon::prelude::*;

use super::header::{interpret, NiftiInfo, VoxelType};
use super::source::Source;
use crate::{GrayVolume, LabelVolume, Volume, VolumeError};

/// Deflate cannot expand more than ~1032:1; anything claiming more is not in the file.
const MAX_DEFLATE_RATIO: u64 = 1100;

fn file_error(path: &Path, message: impl Into<String>) -> VolumeError {
    VolumeError::File { path: path.to_path_buf(), message: message.into() }
}

/// Reads and checks the header only.
pub fn read_header(path: impl AsRef<Path>) -> Result<NiftiInfo, VolumeError> {
    Ok(open_checked(Source::File(path.as_ref()))?.0)
}

/// [`read_header`] of a file held in memory (`.nii` or `.nii.gz` bytes); `name` is only
/// used in messages.
pub fn read_header_bytes(bytes: &[u8], name: impl AsRef<Path>) -> Result<NiftiInfo, VolumeError> {
    Ok(open_checked(Source::Bytes { name: name.as_ref(), bytes })?.0)
}

/// Opens a source, parses and checks its header, and leaves the stream positioned
/// right after the 348 header bytes.
pub(super) fn open_checked<'a>(source: Source<'a>) -> Result<(NiftiInfo, Box<dyn Read + 'a>), VolumeError> {
    let path = source.name();
    let opened = source.open()?;
    let (file_len, gzip, mut stream) = (opened.stored_len, opened.gzip, opened.stream);
    let header = NiftiHeader::from_reader(&mut stream).map_err(|e| header_error(path, gzip, e))?;
    let info = interpret(path, &header)?;
    let required = info.required_bytes();
    let capacity = if gzip { file_len.saturating_mul(MAX_DEFLATE_RATIO) } else { file_len };
    if required > capacity {
        let what = if gzip { "can decompress to at most" } else { "has" };
        return Err(file_error(
            path,
            format!(
                "header fields dim/datatype/vox_offset claim {required} bytes, but the file {what} {capacity} bytes (truncated file or corrupt header)"
            ),
        ));
    }
    Ok((info, stream))
}

fn header_error(path: &Path, gzip: bool, e: nifti::NiftiError) -> VolumeError {
    match e {
        nifti::NiftiError::InvalidFormat => {
            file_error(path, "not a NIfTI-1 file: header field magic is not \"n+1\" or \"ni1\"")
        }
        nifti::NiftiError::Io(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => file_error(
            path,
            if gzip {
                "truncated: the gzip stream ends inside the 348-byte NIfTI header"
            } else {
                "truncated or not a NIfTI file: shorter than the 348-byte NIfTI header"
            },
        ),
        nifti::NiftiError::Io(io) => file_error(path, format!("cannot read the header: {io}")),
        other => file_error(path, format!("cannot parse the NIfTI header: {other}")),
    }
}

/// Reads the bytes of one frame and verifies the rest of the file is present
/// (for gzip this also checks the stream's CRC).
fn read_frame_bytes(source: Source, frame: Option<usize>) -> Result<(NiftiInfo, Vec<u8>), VolumeError> {
    let path = source.name();
    let (info, mut stream) = open_checked(source)?;
    let frame = match frame {
        Some(f) if f >= info.frames => {
            return Err(file_error(
                path,
                format!("frame index {f} is out of range: header field dim[4] gives {} frames", info.frames),
            ))
        }
        Some(f) => f,
        None if info.frames == 1 => 0,
        None => {
            return Err(file_error(
                path,
                format!("is 4D with {} frames (header field dim[4]); a frame index is needed", info.frames),
            ))
        }
    };
    let io_error =
        |e: std::io::Error| file_error(path, format!("truncated or corrupt file while reading voxel data: {e}"));
    let skip = info.vox_offset - 348 + frame as u64 * info.frame_bytes();
    let skipped = std::io::copy(&mut (&mut stream).take(skip), &mut std::io::sink()).map_err(io_error)?;
    let mut bytes = Vec::new();
    (&mut stream).take(info.frame_bytes()).read_to_end(&mut bytes).map_err(io_error)?;
    let rest = info.required_bytes() - info.vox_offset - (frame as u64 + 1) * info.frame_bytes();
    let tail = std::io::copy(&mut stream, &mut std::io::sink()).map_err(io_error)?;
    if skipped < skip || (bytes.len() as u64) < info.frame_bytes() || tail < rest {
        return Err(file_error(
            path,
            format!(
                "truncated: header fields dim/datatype/vox_offset claim {} bytes, the file holds {}",
                info.required_bytes(),
                348 + skipped + bytes.len() as u64 + tail
            ),
        ));
    }
    Ok((info, bytes))
}

/// Decodes stored values as f64 (exact for every supported type) and maps them.
pub(super) fn decode<R: Send>(bytes: &[u8], info: &NiftiInfo, f: impl Fn(f64) -> R + Sync) -> Vec<R> {
    macro_rules! typed {
        ($t:ty) => {{
            const N: usize = std::mem::size_of::<$t>();
            let big = info.big_endian;
            bytes
                .par_chunks_exact(N)
                .map(|c| {
                    let mut a = [0u8; N];
                    a.copy_from_slice(c);
                    let v = if big { <$t>::from_be_bytes(a) } else { <$t>::from_le_bytes(a) };
                    f(v as f64)
                })
                .collect()
        }};
    }
    match info.datatype {
        VoxelType::U8 => typed!(u8),
        VoxelType::I16 => typed!(i16),
        VoxelType::U16 => typed!(u16),
        VoxelType::I32 => typed!(i32),
        VoxelType::F32 => typed!(f32),
        VoxelType::F64 => typed!(f64),
    }
}

/// Reads a grayscale volume (one frame of a 4D file), applying scl_slope/scl_inter.
pub fn read_gray(path: impl AsRef<Path>, frame: Option<usize>) -> Result<GrayVolume, VolumeError> {
    gray_from(Source::File(path.as_ref()), frame)
}

/// [`read_gray`] of a file held in memory; `name` is only used in messages.
pub fn read_gray_bytes(bytes: &[u8], name: impl AsRef<Path>, frame: Option<usize>) -> Result<GrayVolume, VolumeError> {
    gray_from(Source::Bytes { name: name.as_ref(), bytes }, frame)
}

fn gray_from(source: Source, frame: Option<usize>) -> Result<GrayVolume, VolumeError> {
    let (info, bytes) = read_frame_bytes(source, frame)?;
    let (slope, inter) = (info.scl_slope, info.scl_inter);
    let data = decode(&bytes, &info, |v| (slope * v + inter) as f32);
    Volume::from_vec(info.geometry, data)
}

/// [`read_gray`] in double precision: exact for every stored type, float64 included
/// (`read_gray` rounds float64 and large int32 values to f32).
pub fn read_gray_f64(path: impl AsRef<Path>, frame: Option<usize>) -> Result<Volume<f64>, VolumeError> {
    let (info, bytes) = read_frame_bytes(Source::File(path.as_ref()), frame)?;
    let (slope, inter) = (info.scl_slope, info.scl_inter);
    let data = decode(&bytes, &info, |v| slope * v + inter);
    Volume::from_vec(info.geometry, data)
}

/// A stored float32 printed as written (2.3, not 2.299999952316284).
fn shortest(x: f64) -> String {
    if (x as f32) as f64 == x {
        format!("{}", x as f32)
    } else {
        format!("{x}")
    }
}

/// Why one stored value is no label.
enum BadLabel {
    NotInteger(f64),
    OutOfRange(f64),
}

/// Reads a label map (one frame of a 4D file). scl_slope/scl_inter are ignored:
/// labels are stored values. Integer types must hold values in 0..=65535; float
/// types must hold integers (within 1e-3, then rounded) in that range.
pub fn read_labels(path: impl AsRef<Path>, frame: Option<usize>) -> Result<LabelVolume, VolumeError> {
    labels_from(Source::File(path.as_ref()), frame)
}

/// [`read_labels`] of a file held in memory; `name` is only used in messages.
pub fn read_labels_bytes(
    bytes: &[u8],
    name: impl AsRef<Path>,
    frame: Option<usize>,
) -> Result<LabelVolume, VolumeError> {
    labels_from(Source::Bytes { name: name.as_ref(), bytes }, frame)
}

fn labels_from(source: Source, frame: Option<usize>) -> Result<LabelVolume, VolumeError> {
    let path = source.name();
    let (info, bytes) = read_frame_bytes(source, frame)?;
    let values = decode(&bytes, &info, |v| {
        let r = v.round();
        if !v.is_finite() || (v - r).abs() > 1e-3 {
            Err(BadLabel::NotInteger(v))
        } else if !(0.0..=65535.0).contains(&r) {
            Err(BadLabel::OutOfRange(v))
        } else {
            Ok(r as u16)
        }
    });
    let mut data = Vec::with_capacity(values.len());
    for (n, v) in values.into_iter().enumerate() {
        match v {
            Ok(l) => data.push(l),
            Err(bad) => {
                let [i, j, k] = info.geometry.ijk(n);
                let what = match bad {
                    BadLabel::NotInteger(x) => {
                        format!("value {} is not an integer label", shortest(x))
                    }
                    BadLabel::OutOfRange(x) => {
                        format!("value {} is outside the label range 0..=65535", shortest(x))
                    }
                };
                return Err(file_error(path, format!("label map voxel ({i}, {j}, {k}): {what}")));
            }
        }
    }
    Volume::from_vec(info.geometry, data)
}
