//! Triangle meshes of valve leaflets (mid-surfaces): the type with its tags, geometry
//! queries, files (VTK legacy, VTK XML .vtp, PLY, STL, OBJ) and rasterisation of a
//! shell (mid-surface plus thickness) into volumes.
//!
//! Conventions: vertices in RAS mm; triangle normals of a leaflet point to its aortic side.

mod closest;
pub mod geometry;
pub mod io;
mod locator;
pub mod rasterise;
mod trimesh;

pub use closest::{barycentric, closest_point_on_triangle, point_triangle_distance};
pub use geometry::{BoundaryLengths, MeshStats, TriangleQuality};
pub use io::{read_mesh, read_mesh_bytes, write_mesh, write_mesh_auto, MeshFormat};
pub use locator::TriangleLocator;
pub use rasterise::{rasterise_shell, rasterise_shell_labels, ShellFill};
pub use trimesh::{BoundaryTag, DataArray, TriMesh};

/// Errors from mesh construction, files and operations. Each names what and where.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("invalid mesh: {0}")]
    Invalid(String),
    /// An edge used by more than two triangles: boundaries and orientation are undefined.
    #[error("non-manifold edge ({}, {}) is shared by {triangles} triangles (at most 2 allowed)", edge[0], edge[1])]
    NonManifoldEdge { edge: [u32; 2], triangles: usize },
    /// A vertex where more than two boundary edges meet (two boundary loops touch there).
    #[error("non-manifold vertex {vertex}: {boundary_edges} boundary edges meet there (expected 2)")]
    NonManifoldVertex { vertex: u32, boundary_edges: usize },
    #[error("{path}: {message}")]
    File { path: std::path::PathBuf, message: String },
    #[error("{path}: {source}")]
    Io { path: std::path::PathBuf, source: std::io::Error },
    #[error(transparent)]
    Volume(#[from] vt_volume::VolumeError),
}
