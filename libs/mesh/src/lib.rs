//! Triangle meshes of valve leaflets (mid-surfaces): the type with its tags, geometry
//! queries, files (VTK legacy, VTK XML .vtp, PLY, STL, OBJ) and rasterisation of a
//! shell (mid-surface plus thickness) into volumes.
//!
//! Conventions: vertices in RAS mm; triangle normals of a leaflet point to its aortic side.

mod trimesh;

pub use trimesh::{BoundaryTag, DataArray, TriMesh};

/// Errors from mesh construction, files and operations. Each names what and where.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("invalid mesh: {0}")]
    Invalid(String),
    #[error("{path}: {message}")]
    File { path: std::path::PathBuf, message: String },
    #[error("{path}: {source}")]
    Io { path: std::path::PathBuf, source: std::io::Error },
    #[error(transparent)]
    Volume(#[from] vt_volume::VolumeError),
}
