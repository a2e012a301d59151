//! Grids, volumes, displacement fields, affine maps and registrations ↔ messages.
//!
//! Volumes travel as little-endian bytes, x fastest (Volume.msg): f32 for grayscale, u16 for
//! labels, u8 0/1 for binary masks. A [`GrayVolume`] that holds only 0 and 1 (the rasterised
//! FE frames) can travel as a binary mask ([`binary_gray_to_msg`]) and comes back as the
//! same f32 values.

use std::sync::Arc;

use nalgebra::{Matrix3, Matrix4, Vector3};
use vt_msgs::{AffineTransform, RosMessage};
use vt_transform::{Affine, DisplacementField};
use vt_volume::{BinaryVolume, Geometry, GrayVolume, LabelVolume, Volume};

use crate::GraphError;

type VolumeMsg = vt_msgs::Volume;
type FieldMsg = vt_msgs::DisplacementField;
type RegistrationMsg = vt_msgs::Registration;

/// The grid of a volume or field.
pub fn geometry_to_msg(g: &Geometry) -> Result<vt_msgs::VolumeGeometry, GraphError> {
    let mut dims = [0u32; 3];
    for (a, d) in g.dims.iter().enumerate() {
        dims[a] = u32::try_from(*d)
            .map_err(|_| GraphError::Unrepresentable { what: "a grid", problem: format!("dimension {a} is {d}") })?;
    }
    let mut direction = [0.0; 9];
    for r in 0..3 {
        for c in 0..3 {
            direction[3 * r + c] = g.direction[(r, c)];
        }
    }
    Ok(vt_msgs::VolumeGeometry {
        dims,
        spacing: [g.spacing.x, g.spacing.y, g.spacing.z],
        origin: [g.origin.x, g.origin.y, g.origin.z],
        direction,
    })
}

/// A grid from its message (checked: dims ≥ 1, finite positive spacing, orthonormal
/// direction); errors name the field `geometry` of `T`.
pub fn geometry_from_msg<T: RosMessage>(m: &vt_msgs::VolumeGeometry) -> Result<Geometry, GraphError> {
    let dims = m.dims.map(|d| d as usize);
    if dims.iter().try_fold(1usize, |n, &d| n.checked_mul(d)).is_none() {
        return Err(GraphError::malformed::<T>("geometry.dims", format!("{dims:?} overflows the voxel count")));
    }
    let direction = Matrix3::from_row_slice(&m.direction);
    let g = Geometry { dims, spacing: Vector3::from(m.spacing), origin: Vector3::from(m.origin), direction };
    g.validate().map_err(|e| GraphError::malformed::<T>("geometry", e.to_string()))?;
    Ok(g)
}

fn volume_msg(role: &str, g: &Geometry, encoding: u8, data: Vec<u8>) -> Result<VolumeMsg, GraphError> {
    Ok(VolumeMsg { header: Default::default(), role: role.to_string(), geometry: geometry_to_msg(g)?, encoding, data })
}

/// A grayscale volume as f32 little-endian bytes.
pub fn gray_to_msg(v: &GrayVolume, role: &str) -> Result<VolumeMsg, GraphError> {
    let data = v.data().iter().flat_map(|x| x.to_le_bytes()).collect();
    volume_msg(role, v.geometry(), VolumeMsg::ENCODING_GRAY_F32, data)
}

/// A label map as u16 little-endian bytes.
pub fn label_to_msg(v: &LabelVolume, role: &str) -> Result<VolumeMsg, GraphError> {
    let data = v.data().iter().flat_map(|x| x.to_le_bytes()).collect();
    volume_msg(role, v.geometry(), VolumeMsg::ENCODING_LABEL_U16, data)
}

/// A binary mask (values 0/1) as bytes.
pub fn binary_to_msg(v: &BinaryVolume, role: &str) -> Result<VolumeMsg, GraphError> {
    if let Some(bad) = v.data().iter().find(|&&x| x > 1) {
        return Err(GraphError::Unrepresentable { what: "a binary mask", problem: format!("voxel value {bad}") });
    }
    volume_msg(role, v.geometry(), VolumeMsg::ENCODING_BINARY_U8, v.data().to_vec())
}

/// A grayscale volume of exact 0.0 / 1.0 values as a binary mask.
pub fn binary_gray_to_msg(v: &GrayVolume, role: &str) -> Result<VolumeMsg, GraphError> {
    let mut data = Vec::with_capacity(v.data().len());
    for &x in v.data() {
        match x.to_bits() {
            0 => data.push(0),
            b if b == 1f32.to_bits() => data.push(1),
            _ => {
                return Err(GraphError::Unrepresentable {
                    what: "a binary frame",
                    problem: format!("voxel value {x} is neither 0 nor 1"),
                })
            }
        }
    }
    volume_msg(role, v.geometry(), VolumeMsg::ENCODING_BINARY_U8, data)
}

fn encoding_name(encoding: u8) -> &'static str {
    match encoding {
        VolumeMsg::ENCODING_GRAY_F32 => "gray f32",
        VolumeMsg::ENCODING_LABEL_U16 => "label u16",
        VolumeMsg::ENCODING_BINARY_U8 => "binary u8",
        _ => "unknown",
    }
}

/// The checked grid and bytes of a volume message with the expected encoding.
fn checked_bytes(m: &VolumeMsg, expected: u8, bytes_per_voxel: usize) -> Result<(Geometry, &[u8]), GraphError> {
    let geometry = geometry_from_msg::<VolumeMsg>(&m.geometry)?;
    if ![VolumeMsg::ENCODING_GRAY_F32, VolumeMsg::ENCODING_LABEL_U16, VolumeMsg::ENCODING_BINARY_U8]
        .contains(&m.encoding)
    {
        return Err(GraphError::malformed::<VolumeMsg>(
            "encoding",
            format!("{} is not a known encoding (0, 1, 2)", m.encoding),
        ));
    }
    if m.encoding != expected {
        return Err(GraphError::malformed::<VolumeMsg>(
            "encoding",
            format!(
                "{} ({}) where {} ({}) was expected for `{}`",
                m.encoding,
                encoding_name(m.encoding),
                expected,
                encoding_name(expected),
                m.role
            ),
        ));
    }
    let expected_len = geometry.len().checked_mul(bytes_per_voxel);
    if expected_len != Some(m.data.len()) {
        return Err(GraphError::malformed::<VolumeMsg>(
            "data",
            format!(
                "{} bytes for {:?} voxels of {bytes_per_voxel} byte(s) (expected {})",
                m.data.len(),
                geometry.dims,
                expected_len.map_or_else(|| "more than fits in memory".to_string(), |n| n.to_string())
            ),
        ));
    }
    Ok((geometry, &m.data))
}

fn volume<T>(geometry: Geometry, data: Vec<T>) -> Result<Volume<T>, GraphError> {
    Volume::from_vec(geometry, data).map_err(|e| GraphError::malformed::<VolumeMsg>("data", e.to_string()))
}

/// A grayscale volume (encoding GRAY_F32).
pub fn gray_from_msg(m: &VolumeMsg) -> Result<GrayVolume, GraphError> {
    let (g, bytes) = checked_bytes(m, VolumeMsg::ENCODING_GRAY_F32, 4)?;
    volume(g, bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect())
}

/// A label map (encoding LABEL_U16).
pub fn label_from_msg(m: &VolumeMsg) -> Result<LabelVolume, GraphError> {
    let (g, bytes) = checked_bytes(m, VolumeMsg::ENCODING_LABEL_U16, 2)?;
    volume(g, bytes.chunks_exact(2).map(|b| u16::from_le_bytes([b[0], b[1]])).collect())
}

fn binary_bytes(m: &VolumeMsg) -> Result<(Geometry, &[u8]), GraphError> {
    let (g, bytes) = checked_bytes(m, VolumeMsg::ENCODING_BINARY_U8, 1)?;
    if let Some(n) = bytes.iter().position(|&b| b > 1) {
        return Err(GraphError::malformed::<VolumeMsg>("data", format!("voxel {n} is {}, expected 0 or 1", bytes[n])));
    }
    Ok((g, bytes))
}

/// A binary mask (encoding BINARY_U8, values 0/1).
pub fn binary_from_msg(m: &VolumeMsg) -> Result<BinaryVolume, GraphError> {
    let (g, bytes) = binary_bytes(m)?;
    volume(g, bytes.to_vec())
}

/// A binary mask as the grayscale 0.0 / 1.0 volume it was made from.
pub fn binary_gray_from_msg(m: &VolumeMsg) -> Result<GrayVolume, GraphError> {
    let (g, bytes) = binary_bytes(m)?;
    volume(g, bytes.iter().map(|&b| b as f32).collect())
}

/// u of φ(x) = x + u(x): three f64 per voxel, x fastest.
pub fn field_to_msg(f: &DisplacementField, name: &str) -> Result<FieldMsg, GraphError> {
    Ok(FieldMsg {
        name: name.to_string(),
        geometry: geometry_to_msg(f.geometry())?,
        data: f.data().iter().flat_map(|u| [u.x, u.y, u.z]).collect(),
    })
}

pub fn field_from_msg(m: &FieldMsg) -> Result<DisplacementField, GraphError> {
    let geometry = geometry_from_msg::<FieldMsg>(&m.geometry)?;
    if geometry.len().checked_mul(3) != Some(m.data.len()) {
        return Err(GraphError::malformed::<FieldMsg>(
            "data",
            format!("{} values for {:?} voxels × 3 components", m.data.len(), geometry.dims),
        ));
    }
    let data = m.data.chunks_exact(3).map(|u| Vector3::new(u[0], u[1], u[2])).collect();
    DisplacementField::from_vec(geometry, data).map_err(|e| GraphError::malformed::<FieldMsg>("data", e.to_string()))
}

/// The 4x4 matrix, row-major.
pub fn affine_to_msg(a: &Affine, name: &str) -> AffineTransform {
    let mut matrix = [0.0; 16];
    for r in 0..4 {
        for c in 0..4 {
            matrix[4 * r + c] = a.matrix[(r, c)];
        }
    }
    AffineTransform { name: name.to_string(), matrix }
}

/// The affine map (its last row must be 0 0 0 1).
pub fn affine_from_msg(m: &AffineTransform) -> Result<Affine, GraphError> {
    if m.matrix[12..] != [0.0, 0.0, 0.0, 1.0] {
        return Err(GraphError::malformed::<AffineTransform>(
            "matrix",
            format!("last row is {:?}, expected [0, 0, 0, 1]", &m.matrix[12..]),
        ));
    }
    Ok(Affine { matrix: Matrix4::from_row_slice(&m.matrix) })
}

/// A registration named `prefix` (`direct`, `phi1`, …): affine `prefix`, fields
/// `prefix_warp` and `prefix_warp_inv` (the names of its files).
pub fn registration_to_msg(r: &vt_pipeline::Registration, prefix: &str) -> Result<RegistrationMsg, GraphError> {
    Ok(RegistrationMsg {
        affine: affine_to_msg(&r.affine, prefix),
        warp: field_to_msg(&r.warp, &format!("{prefix}_warp"))?,
        inverse_warp: field_to_msg(&r.inverse_warp, &format!("{prefix}_warp_inv"))?,
    })
}

pub fn registration_from_msg(m: &RegistrationMsg) -> Result<vt_pipeline::Registration, GraphError> {
    Ok(vt_pipeline::Registration {
        affine: affine_from_msg(&m.affine).map_err(|e| e.within::<RegistrationMsg>("affine"))?,
        warp: Arc::new(field_from_msg(&m.warp).map_err(|e| e.within::<RegistrationMsg>("warp"))?),
        inverse_warp: Arc::new(
            field_from_msg(&m.inverse_warp).map_err(|e| e.within::<RegistrationMsg>("inverse_warp"))?,
        ),
    })
}
