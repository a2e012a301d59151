//! Errors of the pipeline. Each names the step and, where there is one, the file.

use std::path::PathBuf;

/// Why a step (or the whole case) failed.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    #[error("parameter `{name}`: {message}")]
    Parameter { name: &'static str, message: String },
    #[error(transparent)]
    Case(#[from] vt_case::CaseError),
    /// The open segmentation's leaflet voxels all lie outside the open image.
    #[error(
        "{}: field `open_segmentation`: {}: no leaflet voxel lies inside the open image {} \
         (segmentation leaflets span {segmentation_box}, the image spans {image_box}); expected the segmentation \
         of that image, in the same world (RAS mm) space",
        manifest.display(), segmentation.display(), image.display()
    )]
    SegmentationOutsideImage {
        manifest: PathBuf,
        segmentation: PathBuf,
        image: PathBuf,
        segmentation_box: String,
        image_box: String,
    },
    /// The open segmentation holds none of the manifest's leaflet labels.
    #[error(
        "{}: field `open_segmentation`: {} has no voxel with any leaflet label {labels:?} of `leaflet_labels`",
        manifest.display(), segmentation.display()
    )]
    EmptySegmentation { manifest: PathBuf, segmentation: PathBuf, labels: Vec<u16> },
    #[error("{}: field `leaflet_labels` is empty: expected at least one leaflet label", manifest.display())]
    NoLeafletLabels { manifest: PathBuf },
    #[error("{step}: {source}")]
    Registration { step: &'static str, source: vt_registration::RegistrationError },
    #[error("{step}: {source}")]
    Transform { step: &'static str, source: vt_transform::TransformError },
    #[error("medial surface: {0}")]
    Medial(#[from] vt_medial::MedialError),
    /// The FE closure failed; `summary` tells how far it got when it ran at all.
    #[error("FE closure: {message}")]
    Fe { message: String, summary: Option<vt_report::FeSummary> },
    /// The tracking ran but its result cannot be right (it is not used for strain or scores).
    #[error("tracking result rejected: {0}")]
    ImplausibleTracking(String),
    #[error("{step}: {source}")]
    Mesh { step: &'static str, source: vt_mesh::MeshError },
    #[error("{step}: {source}")]
    Strain { step: &'static str, source: vt_strain::StrainError },
    #[error("{step}: {source}")]
    Metrics { step: &'static str, source: vt_metrics::MetricsError },
    #[error("{step}: {source}")]
    Volume { step: &'static str, source: vt_volume::VolumeError },
    /// A phantom's truth/ folder is present but unusable.
    #[error("{}: {message}", path.display())]
    Truth { path: PathBuf, message: String },
    #[error("{}: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{}: {message}", path.display())]
    Output { path: PathBuf, message: String },
}

impl PipelineError {
    pub(crate) fn registration(step: &'static str) -> impl FnOnce(vt_registration::RegistrationError) -> Self {
        move |source| PipelineError::Registration { step, source }
    }

    pub(crate) fn transform(step: &'static str) -> impl FnOnce(vt_transform::TransformError) -> Self {
        move |source| PipelineError::Transform { step, source }
    }

    pub(crate) fn mesh(step: &'static str) -> impl FnOnce(vt_mesh::MeshError) -> Self {
        move |source| PipelineError::Mesh { step, source }
    }

    pub(crate) fn strain(step: &'static str) -> impl FnOnce(vt_strain::StrainError) -> Self {
        move |source| PipelineError::Strain { step, source }
    }
}
