//! NIfTI tests. Files "from another writer" are built byte by byte at the
//! offsets of the NIfTI-1 specification, independently of our writer.

use std::io::Write;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};

use super::*;
use crate::{Geometry, GrayVolume, LabelVolume, Volume, VolumeError};

/// A NIfTI-1 file assembled field by field (offsets from nifti1.h).
struct RawNifti {
    bytes: Vec<u8>,
    big: bool,
}

impl RawNifti {
    fn new(dim: &[i16], datatype: i16, bitpix: i16, big: bool) -> Self {
        let mut r = RawNifti { bytes: vec![0; 352], big };
        r.i32(0, 348);
        r.i16(40, dim.len() as i16);
        for (n, &d) in dim.iter().enumerate() {
            r.i16(42 + 2 * n, d);
        }
        for n in dim.len() + 1..8 {
            r.i16(40 + 2 * n, 1);
        }
        r.i16(70, datatype);
        r.i16(72, bitpix);
        r.pixdim(&[1.0, 1.0, 1.0, 1.0]);
        r.f32(108, 352.0);
        r.bytes[344..348].copy_from_slice(b"n+1\0");
        r
    }
    fn put(&mut self, off: usize, le: &[u8]) {
        let mut b = le.to_vec();
        if self.big {
            b.reverse();
        }
        self.bytes[off..off + b.len()].copy_from_slice(&b);
    }
    fn i16(&mut self, off: usize, v: i16) {
        self.put(off, &v.to_le_bytes());
    }
    fn i32(&mut self, off: usize, v: i32) {
        self.put(off, &v.to_le_bytes());
    }
    fn f32(&mut self, off: usize, v: f32) {
        self.put(off, &v.to_le_bytes());
    }
    fn pixdim(&mut self, p: &[f32]) {
        for (n, &v) in p.iter().enumerate() {
            self.f32(76 + 4 * n, v);
        }
    }
    fn sform(&mut self, rows: [[f32; 4]; 3]) {
        self.i16(254, 1);
        for (r, row) in rows.iter().enumerate() {
            for (c, &v) in row.iter().enumerate() {
                self.f32(280 + 16 * r + 4 * c, v);
            }
        }
    }
    fn qform(&mut self, bcd: [f32; 3], offset: [f32; 3]) {
        self.i16(252, 1);
        for (n, &v) in bcd.iter().chain(&offset).enumerate() {
            self.f32(256 + 4 * n, v);
        }
    }
    fn data_i16(&mut self, values: &[i16]) {
        for &v in values {
            let b = if self.big { v.to_be_bytes() } else { v.to_le_bytes() };
            self.bytes.extend_from_slice(&b);
        }
    }
    fn data_f32(&mut self, values: &[f32]) {
        for &v in values {
            let b = if self.big { v.to_be_bytes() } else { v.to_le_bytes() };
            self.bytes.extend_from_slice(&b);
        }
    }
    fn write(&self, dir: &Path, name: &str) -> PathBuf {
        let path = dir.join(name);
        let mut f = std::fs::File::create(&path).unwrap();
        if name.ends_with(".gz") {
            let mut gz = flate2::write::GzEncoder::new(f, flate2::Compression::fast());
            gz.write_all(&self.bytes).unwrap();
            gz.finish().unwrap();
        } else {
            f.write_all(&self.bytes).unwrap();
        }
        path
    }
}

fn message(e: VolumeError) -> String {
    e.to_string()
}

fn assert_err_contains<T: std::fmt::Debug>(r: Result<T, VolumeError>, path: &Path, parts: &[&str]) {
    let m = message(r.expect_err("expected an error"));
    assert!(m.contains(&path.display().to_string()), "message lacks the path: {m}");
    for p in parts {
        assert!(m.contains(p), "message lacks {p:?}: {m}");
    }
}

fn ramp(n: usize) -> Vec<i16> {
    (0..n as i16).collect()
}

#[test]
fn sform_only_file_gives_the_stored_affine() {
    let dir = tempfile::tempdir().unwrap();
    // A rotation of 30° about x, spacings 0.5, 0.8, 1.2, and pixdim that disagree (ignored).
    let (c, s) = (30f32.to_radians().cos(), 30f32.to_radians().sin());
    let mut raw = RawNifti::new(&[3, 4, 5], 4, 16, false);
    raw.pixdim(&[1.0, 9.0, 9.0, 9.0]);
    raw.sform([[0.5, 0.0, 0.0, -10.0], [0.0, 0.8 * c, -1.2 * s, 5.0], [0.0, 0.8 * s, 1.2 * c, 7.5]]);
    raw.data_i16(&ramp(60));
    let path = raw.write(dir.path(), "sform.nii");
    let info = read_header(&path).unwrap();
    assert_eq!(info.geometry_source, GeometrySource::Sform);
    assert_eq!((info.dims, info.frames, info.datatype), ([3, 4, 5], 1, VoxelType::I16));
    let g = &info.geometry;
    let p = g.voxel_to_world(&Point3::new(1.0, 2.0, 3.0));
    let (c, s) = (c as f64, s as f64);
    let expect = Point3::new(-10.0 + 0.5, 5.0 + 0.8 * c * 2.0 - 1.2 * s * 3.0, 7.5 + 0.8 * s * 2.0 + 1.2 * c * 3.0);
    assert!((p - expect).norm() < 1e-5, "{p} vs {expect}");
    assert!((g.spacing - Vector3::new(0.5, 0.8, 1.2)).norm() < 1e-6);
    let v = read_gray(&path, None).unwrap();
    assert_eq!(*v.get(2, 3, 4), (2 + 3 * 3 + 4 * 12) as f32);
}

#[test]
fn qform_only_file_with_negative_qfac() {
    let dir = tempfile::tempdir().unwrap();
    // 90° about z: a = cos 45°, d = sin 45°; R maps x→y, y→−x. qfac −1 flips k.
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let mut raw = RawNifti::new(&[3, 4, 5], 4, 16, false);
    raw.pixdim(&[-1.0, 2.0, 3.0, 4.0]);
    raw.qform([0.0, 0.0, h], [10.0, 20.0, 30.0]);
    raw.data_i16(&ramp(60));
    let path = raw.write(dir.path(), "qform.nii.gz");
    let info = read_header(&path).unwrap();
    assert_eq!(info.geometry_source, GeometrySource::Qform);
    let p = info.geometry.voxel_to_world(&Point3::new(1.0, 2.0, 3.0));
    // origin + R·(2·1, 3·2, −4·3) = (10 − 6, 20 + 2, 30 − 12)
    assert!((p - Point3::new(4.0, 22.0, 18.0)).norm() < 1e-5, "{p}");
    assert!(info.geometry.direction.determinant() < 0.0);
}

#[test]
fn pixdim_only_file_is_axis_aligned_from_zero() {
    let dir = tempfile::tempdir().unwrap();
    let mut raw = RawNifti::new(&[3, 4, 5], 4, 16, false);
    raw.pixdim(&[1.0, 0.7, 1.1, 2.5]);
    raw.data_i16(&ramp(60));
    let path = raw.write(dir.path(), "pixdim.nii");
    let info = read_header(&path).unwrap();
    assert_eq!(info.geometry_source, GeometrySource::Pixdim);
    let p = info.geometry.voxel_to_world(&Point3::new(3.0, 1.0, 2.0));
    assert!((p - Point3::new(2.1, 1.1, 5.0)).norm() < 1e-6, "{p}");
}

#[test]
fn big_endian_file_with_scaling() {
    let dir = tempfile::tempdir().unwrap();
    let mut raw = RawNifti::new(&[2, 2, 2], 4, 16, true);
    raw.f32(112, 0.5); // scl_slope
    raw.f32(116, -3.0); // scl_inter
    raw.data_i16(&[-4, 0, 1, 2, 100, 7, -32768, 32767]);
    let path = raw.write(dir.path(), "be.nii");
    let v = read_gray(&path, None).unwrap();
    assert_eq!(v.data(), &[-5.0, -3.0, -2.5, -2.0, 47.0, 0.5, -16387.0, 16380.5]);
    // Labels ignore scaling: the stored -4 is an error, naming the voxel and value.
    assert_err_contains(read_labels(&path, None), &path, &["(0, 0, 0)", "-4"]);
}

#[test]
fn zero_slope_means_no_scaling() {
    let dir = tempfile::tempdir().unwrap();
    let mut raw = RawNifti::new(&[2, 1, 1], 4, 16, false);
    raw.f32(116, 9.0); // scl_inter without a slope: ignored
    raw.data_i16(&[3, 4]);
    let path = raw.write(dir.path(), "noscale.nii");
    assert_eq!(read_gray(&path, None).unwrap().data(), &[3.0, 4.0]);
    assert_eq!(read_labels(&path, None).unwrap().data(), &[3, 4]);
}

#[test]
fn four_d_frames() {
    let dir = tempfile::tempdir().unwrap();
    let mut raw = RawNifti::new(&[2, 2, 1, 3], 16, 32, false);
    raw.data_f32(&(0..12).map(|v| v as f32).collect::<Vec<_>>());
    let path = raw.write(dir.path(), "cine.nii.gz");
    let info = read_header(&path).unwrap();
    assert_eq!((info.dims, info.frames), ([2, 2, 1], 3));
    assert_eq!(read_gray(&path, Some(2)).unwrap().data(), &[8.0, 9.0, 10.0, 11.0]);
    assert_eq!(read_labels(&path, Some(1)).unwrap().data(), &[4, 5, 6, 7]);
    assert_err_contains(read_gray(&path, None), &path, &["dim[4]", "3 frames"]);
    assert_err_contains(read_gray(&path, Some(3)), &path, &["frame index 3", "dim[4]"]);
    // A 4D file of one frame reads as 3D.
    let mut one = RawNifti::new(&[2, 1, 1, 1], 16, 32, false);
    one.data_f32(&[1.5, 2.5]);
    let path1 = one.write(dir.path(), "oneframe.nii");
    assert_eq!(read_gray(&path1, None).unwrap().data(), &[1.5, 2.5]);
}

#[test]
fn float_labels_round_or_fail() {
    let dir = tempfile::tempdir().unwrap();
    let mut ok = RawNifti::new(&[3, 1, 1], 16, 32, false);
    ok.data_f32(&[0.0, 2.0004, 65535.0]);
    let p = ok.write(dir.path(), "ok.nii");
    assert_eq!(read_labels(&p, None).unwrap().data(), &[0, 2, 65535]);
    let mut frac = RawNifti::new(&[3, 1, 1], 16, 32, false);
    frac.data_f32(&[0.0, 1.0, 2.3]);
    let p = frac.write(dir.path(), "frac.nii");
    assert_err_contains(read_labels(&p, None), &p, &["(2, 0, 0)", "2.3", "not an integer"]);
    let mut neg = RawNifti::new(&[3, 1, 1], 16, 32, false);
    neg.data_f32(&[0.0, -1.0, 2.0]);
    let p = neg.write(dir.path(), "neg.nii");
    assert_err_contains(read_labels(&p, None), &p, &["(1, 0, 0)", "-1", "0..=65535"]);
    let mut big = RawNifti::new(&[2, 1, 1], 8, 32, false);
    big.bytes.extend_from_slice(&5i32.to_le_bytes());
    big.bytes.extend_from_slice(&70000i32.to_le_bytes());
    let p = big.write(dir.path(), "big.nii.gz");
    assert_err_contains(read_labels(&p, None), &p, &["70000", "0..=65535"]);
}

fn rotated_geometry(flip: bool) -> Geometry {
    let r = Rotation3::from_euler_angles(0.3, -0.5, 1.1).into_inner();
    let d = if flip { r * Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0)) } else { r };
    Geometry::with_direction([5, 4, 3], [0.4, 0.9, 1.7], [-12.5, 33.0, 4.25], d).unwrap()
}

#[test]
fn gray_round_trip_every_type_and_compression() {
    let dir = tempfile::tempdir().unwrap();
    for flip in [false, true] {
        let g = rotated_geometry(flip);
        let values: Vec<f32> = (0..g.len()).map(|n| n as f32 * 1.75 - 20.0).collect();
        let v = GrayVolume::from_vec(g.clone(), values.clone()).unwrap();
        for t in [VoxelType::U8, VoxelType::I16, VoxelType::U16, VoxelType::I32, VoxelType::F32, VoxelType::F64] {
            for ext in ["nii", "nii.gz"] {
                let path = dir.path().join(format!("g_{flip}_{t:?}.{ext}"));
                write_gray(&path, &v, t).unwrap();
                let info = read_header(&path).unwrap();
                assert_eq!(info.datatype, t);
                assert!(!info.has_text_fields);
                assert!(info.geometry.same_grid(&g, 1e-4), "{t:?} {ext} flip {flip}");
                let back = read_gray(&path, None).unwrap();
                let (lo, hi) = match t {
                    VoxelType::U8 => (0.0, 255.0),
                    VoxelType::U16 => (0.0, 65535.0),
                    _ => (f32::MIN, f32::MAX),
                };
                for (a, b) in values.iter().zip(back.data()) {
                    let expect = if t.is_float() { *a } else { a.round().clamp(lo, hi) };
                    assert_eq!(expect, *b, "{t:?} {ext}");
                }
            }
        }
    }
}

#[test]
fn written_header_has_identical_sform_and_qform() {
    let dir = tempfile::tempdir().unwrap();
    for flip in [false, true] {
        let g = rotated_geometry(flip);
        let path = dir.path().join(format!("h{flip}.nii.gz"));
        write_binary(&path, &Volume::filled(g.clone(), 1u8)).unwrap();
        let mut h = nifti::NiftiHeader::from_file(&path).unwrap();
        assert_eq!((h.sform_code, h.qform_code, h.xyzt_units, h.datatype), (1, 1, 10, 2));
        assert!(h.descrip.iter().all(|&c| c == 0));
        assert_eq!(h.pixdim[0], if flip { -1.0 } else { 1.0 });
        assert_eq!(&h.pixdim[1..4], &[0.4f32, 0.9, 1.7]);
        h.sform_code = 0;
        let from_qform = header::interpret(&path, &h).unwrap();
        assert_eq!(from_qform.geometry_source, GeometrySource::Qform);
        assert!(from_qform.geometry.same_grid(&g, 1e-4), "qform differs, flip {flip}");
    }
}

#[test]
fn label_round_trip_and_range_errors() {
    let dir = tempfile::tempdir().unwrap();
    let g = rotated_geometry(false);
    let labels: Vec<u16> = (0..g.len()).map(|n| [0u16, 1, 2, 3, 300, 40000][n % 6]).collect();
    let v = LabelVolume::from_vec(g, labels).unwrap();
    for t in [VoxelType::U16, VoxelType::I32, VoxelType::F32, VoxelType::F64] {
        let path = dir.path().join(format!("l{t:?}.nii.gz"));
        write_labels(&path, &v, t).unwrap();
        assert_eq!(read_labels(&path, None).unwrap().data(), v.data());
    }
    let p = dir.path().join("u8.nii");
    assert_err_contains(write_labels(&p, &v, VoxelType::U8), &p, &["300", "(4, 0, 0)", "U8"]);
    assert!(!p.exists());
    let p = dir.path().join("i16.nii");
    assert_err_contains(write_labels(&p, &v, VoxelType::I16), &p, &["40000"]);
    let p = dir.path().join("bad.img");
    assert!(write_labels(&p, &v, VoxelType::U16).is_err());
}

#[test]
fn truncated_files() {
    let dir = tempfile::tempdir().unwrap();
    let g = Geometry::new([20, 20, 20], [1.0; 3], [0.0; 3]).unwrap();
    let values: Vec<f32> = (0..g.len()).map(|n| (n * 7919 % 1000) as f32).collect();
    let v = GrayVolume::from_vec(g, values).unwrap();
    for name in ["t.nii", "t.nii.gz"] {
        let path = dir.path().join(name);
        write_gray(&path, &v, VoxelType::F32).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        for keep in [bytes.len() - 9, bytes.len() / 2, 200] {
            let cut = dir.path().join(format!("cut{keep}_{name}"));
            std::fs::write(&cut, &bytes[..keep]).unwrap();
            assert_err_contains(read_gray(&cut, None), &cut, &["truncated"]);
        }
    }
}

#[test]
fn not_nifti_and_bad_sizeof_hdr() {
    let dir = tempfile::tempdir().unwrap();
    let mut raw = RawNifti::new(&[2, 2, 2], 2, 8, false);
    raw.bytes.extend_from_slice(&[0; 8]);
    raw.bytes[344..348].copy_from_slice(b"abcd");
    let p = raw.write(dir.path(), "magic.nii");
    assert_err_contains(read_header(&p), &p, &["magic"]);
    let mut raw = RawNifti::new(&[2, 2, 2], 2, 8, false);
    raw.bytes.extend_from_slice(&[0; 8]);
    raw.i32(0, 540);
    let p = raw.write(dir.path(), "size.nii");
    assert_err_contains(read_header(&p), &p, &["sizeof_hdr", "540"]);
    let p = dir.path().join("text.nii");
    std::fs::write(&p, b"just some text, not an image").unwrap();
    assert_err_contains(read_header(&p), &p, &["348"]);
}

#[test]
fn bad_spacing_dimensionality_size_and_type() {
    let dir = tempfile::tempdir().unwrap();
    for (n, bad) in [0.0f32, -1.0, f32::NAN].into_iter().enumerate() {
        let mut raw = RawNifti::new(&[2, 2, 2], 2, 8, false);
        raw.pixdim(&[1.0, 1.0, bad, 1.0]);
        raw.bytes.extend_from_slice(&[0; 8]);
        let p = raw.write(dir.path(), &format!("spacing{n}.nii"));
        assert_err_contains(read_header(&p), &p, &["pixdim[2]"]);
    }
    // sform with a zero column is a zero spacing too.
    let mut raw = RawNifti::new(&[2, 2, 2], 2, 8, false);
    raw.sform([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]]);
    raw.bytes.extend_from_slice(&[0; 8]);
    let p = raw.write(dir.path(), "sform0.nii");
    assert_err_contains(read_header(&p), &p, &["srow", "column 1"]);

    let mut raw = RawNifti::new(&[2, 2, 2, 1, 3], 16, 32, false);
    raw.i16(68, 1007); // NIFTI_INTENT_VECTOR
    raw.data_f32(&[0.0; 24]);
    let p = raw.write(dir.path(), "vector.nii.gz");
    assert_err_contains(read_gray(&p, None), &p, &["dim[5]", "vector"]);

    let mut raw = RawNifti::new(&[2000, 2000, 2000], 2, 8, false);
    raw.bytes.extend_from_slice(&[0; 64]);
    let p = raw.write(dir.path(), "huge.nii.gz");
    assert_err_contains(read_gray(&p, None), &p, &["dim", "2^31"]);
    let mut raw = RawNifti::new(&[100, 100, 100], 64, 64, false);
    raw.bytes.extend_from_slice(&[0; 64]);
    let p = raw.write(dir.path(), "lying.nii");
    assert_err_contains(read_gray(&p, None), &p, &["claim", "8000352"]);
    let p = raw.write(dir.path(), "lying.nii.gz");
    assert_err_contains(read_gray(&p, None), &p, &["claim", "8000352"]);

    let mut raw = RawNifti::new(&[2, 2, 2], 32, 64, false);
    raw.bytes.extend_from_slice(&[0; 64]);
    let p = raw.write(dir.path(), "complex.nii");
    assert_err_contains(read_header(&p), &p, &["datatype", "32"]);
    let mut raw = RawNifti::new(&[2, -2, 2], 2, 8, false);
    raw.bytes.extend_from_slice(&[0; 8]);
    let p = raw.write(dir.path(), "negdim.nii");
    assert_err_contains(read_header(&p), &p, &["dim[2]", "-2"]);
}

#[test]
fn header_text_fields_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    let mut raw = RawNifti::new(&[2, 1, 1], 2, 8, false);
    raw.bytes[148..156].copy_from_slice(b"DOE^JOHN");
    raw.bytes.extend_from_slice(&[1, 2]);
    let p = raw.write(dir.path(), "text.nii");
    assert!(read_header(&p).unwrap().has_text_fields);
    // Re-writing never carries the text along.
    let v = read_gray(&p, None).unwrap();
    let out = dir.path().join("clean.nii");
    write_gray(&out, &v, VoxelType::U8).unwrap();
    assert!(!read_header(&out).unwrap().has_text_fields);
    assert_eq!(read_gray(&out, None).unwrap().data(), &[1.0, 2.0]);
}

#[test]
fn four_d_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let g = rotated_geometry(true);
    let frames: Vec<GrayVolume> = (0..3)
        .map(|f| GrayVolume::from_vec(g.clone(), (0..g.len()).map(|n| (n * 10 + f) as f32).collect()).unwrap())
        .collect();
    let path = dir.path().join("cine.nii.gz");
    write_gray_frames(&path, &frames, VoxelType::I32, 0.04).unwrap();
    let info = read_header(&path).unwrap();
    assert_eq!((info.frames, info.frame_interval as f32), (3, 0.04));
    for (f, frame) in frames.iter().enumerate() {
        assert_eq!(read_gray(&path, Some(f)).unwrap().data(), frame.data());
    }
    let other = GrayVolume::filled(rotated_geometry(false), 0.0);
    let p = dir.path().join("mixed.nii");
    assert!(matches!(
        write_gray_frames(&p, &[frames[0].clone(), other], VoxelType::F32, 1.0),
        Err(VolumeError::GridMismatch(_))
    ));
    assert!(write_gray_frames(&p, &[], VoxelType::F32, 1.0).is_err());
}

#[test]
fn extension_bytes_before_the_data_are_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let mut raw = RawNifti::new(&[2, 1, 1], 4, 16, false);
    raw.f32(108, 368.0); // vox_offset after a 16-byte extension
    raw.bytes[348] = 1; // extension flag
    raw.bytes.extend_from_slice(&[0xAB; 16]);
    raw.data_i16(&[-7, 300]);
    for name in ["ext.nii", "ext.nii.gz"] {
        let p = raw.write(dir.path(), name);
        assert_eq!(read_gray(&p, None).unwrap().data(), &[-7.0, 300.0]);
    }
    raw.f32(108, 100.0);
    let p = raw.write(dir.path(), "offset.nii");
    assert_err_contains(read_header(&p), &p, &["vox_offset", "100"]);
}

#[test]
fn quaternion_round_trip_covers_every_pivot() {
    use std::f64::consts::PI;
    let axes = [Vector3::x_axis(), Vector3::y_axis(), Vector3::z_axis()];
    let mut directions = vec![Matrix3::identity()];
    for axis in &axes {
        for angle in [PI, 0.999 * PI, -2.5, 0.4] {
            directions.push(Rotation3::from_axis_angle(axis, angle).into_inner());
        }
    }
    let tilted = Vector3::new(1.0, -2.0, 0.5).normalize();
    directions.push(Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(tilted), 3.0).into_inner());
    let path = Path::new("in-memory.nii");
    for d in directions {
        for flip in [1.0, -1.0] {
            let dir = d * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, flip));
            let g = Geometry::with_direction([3, 4, 5], [0.5, 1.0, 2.0], [1.0, 2.0, 3.0], dir).unwrap();
            let mut h = write::build_header(path, &g, VoxelType::F32, write::Frames::ONE).unwrap();
            h.sform_code = 0;
            let info = header::interpret(path, &h).unwrap();
            // Near 180° the implied a = √(1 − b² − c² − d²) loses digits to the
            // float32 storage of b, c, d (≈ 2e-5 at 0.999π): a limit of the format.
            let err = (info.geometry.direction - dir).abs().max();
            assert!(err < 1e-4, "direction {dir} came back as {} ({err})", info.geometry.direction);
        }
    }
}
