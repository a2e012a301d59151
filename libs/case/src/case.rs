//! A loaded case: its manifest and the directory its relative paths are relative to.

use std::path::{Path, PathBuf};

use vt_volume::{read_gray, read_labels, GrayVolume, LabelVolume};

use crate::{load_manifest, validate_manifest, CaseError, Manifest, Warning};

/// One image of the case: a file, and the frame of it when the file is 4D.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct ImageRef {
    /// The manifest key that names the file (`open_image`, `image`, …).
    pub field: &'static str,
    pub path: PathBuf,
    pub frame: Option<usize>,
}

/// A case: the manifest, and the absolute directory of `case.yaml`.
/// The image references are resolved when the case is built: after changing
/// `manifest`, build a new `Case` (`Case::new`).
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// The manifest file itself (for messages).
    pub manifest_path: PathBuf,
    /// Directory against which the manifest's relative paths are resolved.
    pub dir: PathBuf,
    pub manifest: Manifest,
    open: ImageRef,
    closed: ImageRef,
}

impl Case {
    /// Loads and validates `case.yaml` (see `load_manifest`).
    pub fn load(path: impl AsRef<Path>) -> Result<(Case, Vec<Warning>), CaseError> {
        let path = path.as_ref();
        let (manifest, warnings) = load_manifest(path)?;
        Ok((Case::new(path, manifest)?, warnings))
    }

    /// A case for a manifest that lives (or will live) at `manifest_path`; the manifest
    /// is validated as `load_manifest` does (warnings are dropped here).
    pub fn new(manifest_path: impl AsRef<Path>, manifest: Manifest) -> Result<Case, CaseError> {
        let manifest_path = manifest_path.as_ref().to_path_buf();
        validate_manifest(&manifest, &manifest_path)?;
        let absolute = std::path::absolute(&manifest_path)
            .map_err(|source| CaseError::Io { path: manifest_path.clone(), source })?;
        let dir = absolute.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("/"));
        let resolve = |p: &Path| if p.is_absolute() { p.to_path_buf() } else { dir.join(p) };
        let (open, closed) = match (&manifest.image, &manifest.open_image, &manifest.closed_image) {
            (Some(cine), _, _) => (
                ImageRef { field: "image", path: resolve(cine), frame: manifest.open_frame },
                ImageRef { field: "image", path: resolve(cine), frame: manifest.closed_frame },
            ),
            (None, Some(o), Some(c)) => (
                ImageRef { field: "open_image", path: resolve(o), frame: None },
                ImageRef { field: "closed_image", path: resolve(c), frame: None },
            ),
            _ => {
                return Err(CaseError::Manifest {
                    path: manifest_path,
                    message: "no image given; expected `open_image` + `closed_image`, or `image` + frames".into(),
                })
            }
        };
        Ok(Case { manifest_path, dir, manifest, open, closed })
    }

    /// A manifest path made absolute: relative paths are relative to the manifest's directory.
    pub fn resolve(&self, path: &Path) -> PathBuf {
        if path.is_absolute() {
            path.to_path_buf()
        } else {
            self.dir.join(path)
        }
    }

    /// The open-state image (`open_image`, or frame `open_frame` of `image`).
    pub fn open_image(&self) -> ImageRef {
        self.open.clone()
    }

    /// The closed-state image (`closed_image`, or frame `closed_frame` of `image`).
    pub fn closed_image(&self) -> ImageRef {
        self.closed.clone()
    }

    pub fn open_segmentation(&self) -> PathBuf {
        self.resolve(&self.manifest.open_segmentation)
    }

    pub fn closed_segmentation(&self) -> Option<PathBuf> {
        self.manifest.closed_segmentation.as_deref().map(|p| self.resolve(p))
    }

    pub fn medial_surface(&self) -> Option<PathBuf> {
        self.manifest.medial_surface.as_deref().map(|p| self.resolve(p))
    }

    /// Reads an image of the case; errors name the manifest, the key and the file.
    pub fn read_image(&self, image: &ImageRef) -> Result<GrayVolume, CaseError> {
        read_gray(&image.path, image.frame).map_err(|source| self.volume_error(image.field, &image.path, source))
    }

    pub fn read_open_image(&self) -> Result<GrayVolume, CaseError> {
        self.read_image(&self.open_image())
    }

    pub fn read_closed_image(&self) -> Result<GrayVolume, CaseError> {
        self.read_image(&self.closed_image())
    }

    pub fn read_open_segmentation(&self) -> Result<LabelVolume, CaseError> {
        let path = self.open_segmentation();
        read_labels(&path, None).map_err(|source| self.volume_error("open_segmentation", &path, source))
    }

    /// The manual closed-state segmentation, when the manifest names one.
    pub fn read_closed_segmentation(&self) -> Result<Option<LabelVolume>, CaseError> {
        let Some(path) = self.closed_segmentation() else {
            return Ok(None);
        };
        read_labels(&path, None).map(Some).map_err(|source| self.volume_error("closed_segmentation", &path, source))
    }

    pub(crate) fn volume_error(&self, field: &str, file: &Path, source: vt_volume::VolumeError) -> CaseError {
        CaseError::Volume {
            manifest: self.manifest_path.clone(),
            field: field.into(),
            file: file.to_path_buf(),
            source,
        }
    }
}
