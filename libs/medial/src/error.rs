//! The one error type of the crate.

/// Errors of medial-surface extraction, meshing and import. Each names the leaflet, the
/// file or the parameter at fault and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum MedialError {
    #[error("parameter {name} = {value}: expected {expected}")]
    Parameter { name: &'static str, value: f64, expected: &'static str },
    #[error("the segmentation has no voxel of any leaflet label {labels:?}: expected a non-empty open segmentation")]
    NoLeafletVoxels { labels: Vec<u16> },
    #[error("leaflet label {label}: the segmentation has no voxel with this label")]
    EmptyLabel { label: u16 },
    #[error("leaflet label {label}: {reason}; expected a thin sheet spanning an arc about the valve axis")]
    NotLeafletLike { label: u16, reason: String },
    #[error("valve axis: {0}")]
    Axis(String),
    #[error("imported surface {path}: {reason}")]
    Import { path: String, reason: String },
    #[error("meshing leaflet {label}: {reason}")]
    Meshing { label: u16, reason: String },
    #[error(transparent)]
    Mesh(#[from] vt_mesh::MeshError),
}
