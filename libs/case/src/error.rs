//! Errors and warnings about a case. Each names the file, the field and what was expected.

use std::fmt;
use std::path::PathBuf;

use vt_volume::VolumeError;

/// Something accepted but worth telling the user (unknown key, implausible value).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Warning {
    /// The file the warning is about (the manifest, or an image).
    pub file: PathBuf,
    /// The manifest key concerned, if any.
    pub field: Option<String>,
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.field {
            Some(field) => write!(f, "{}: field `{field}`: {}", self.file.display(), self.message),
            None => write!(f, "{}: {}", self.file.display(), self.message),
        }
    }
}

/// One of two files whose grids differ.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GridSide {
    /// The manifest key naming the file.
    pub field: String,
    pub file: PathBuf,
    /// The grid in words: dims, spacing, origin (and direction when not the identity).
    pub grid: String,
}

#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },

    /// The file is not YAML, not a mapping, or lacks a required key.
    #[error("{}: {message}", path.display())]
    Manifest { path: PathBuf, message: String },

    /// A key holds a value of the wrong kind or an invalid value.
    #[error("{}: field `{field}`: {message}", path.display())]
    Field { path: PathBuf, field: String, message: String },

    /// A file named by the manifest cannot be read or parsed.
    #[error("{}: field `{field}`: {}: {source}", manifest.display(), file.display())]
    Volume { manifest: PathBuf, field: String, file: PathBuf, source: VolumeError },

    /// A mesh named by the manifest cannot be read, or its copy cannot be written.
    #[error("{}: field `{field}`: {}: {source}", manifest.display(), file.display())]
    Mesh { manifest: PathBuf, field: String, file: PathBuf, source: vt_mesh::MeshError },

    /// A file named by the manifest does not exist.
    #[error("{}: field `{field}`: file {} does not exist", manifest.display(), file.display())]
    MissingFile { manifest: PathBuf, field: String, file: PathBuf },

    #[error(
        "{}: field `{field}`: frame {frame} is out of range: {} has {frames} frames (valid 0..={})",
        manifest.display(), image.display(), frames.saturating_sub(1)
    )]
    FrameOutOfRange { manifest: PathBuf, field: String, image: PathBuf, frame: usize, frames: usize },

    #[error(
        "{}: `{}` ({}) and `{}` ({}) are on different grids: {} vs {}; \
         expected the same dims, spacing, origin and direction",
        manifest.display(), a.field, a.file.display(), b.field, b.file.display(), a.grid, b.grid
    )]
    GridMismatch { manifest: PathBuf, a: Box<GridSide>, b: Box<GridSide> },

    /// Leaflets of `leaflet_labels` with no voxel in a segmentation.
    #[error(
        "{}: field `{field}`: leaflet label(s) {missing} from `leaflet_labels` have no voxel in {}",
        manifest.display(), segmentation.display()
    )]
    MissingLeafletLabels { manifest: PathBuf, field: String, segmentation: PathBuf, missing: String },

    /// Non-zero labels in a segmentation that `leaflet_labels` does not map.
    #[error(
        "{}: field `{field}`: {} contains label value(s) {values} that `leaflet_labels` does not map \
         (map every non-zero label to a leaflet, or remove it from the segmentation)",
        manifest.display(), segmentation.display()
    )]
    UnmappedLabels { manifest: PathBuf, field: String, segmentation: PathBuf, values: String },
}
