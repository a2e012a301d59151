//! `check_case`: every file of a case exists and parses, grids and labels agree.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use vt_volume::{read_header, Geometry, LabelVolume, GRID_TOLERANCE_MM};

use crate::{
    effective_pressure_mmhg, effective_thickness_mm, Case, CaseError, GridSide, Group, ImageRef, Modality, Warning,
};

/// A grid in a summary: size and physical sampling.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GridSummary {
    pub dims: [usize; 3],
    pub spacing_mm: [f64; 3],
    pub origin_mm: [f64; 3],
}

impl GridSummary {
    fn of(g: &Geometry) -> Self {
        GridSummary {
            dims: g.dims,
            spacing_mm: [g.spacing.x, g.spacing.y, g.spacing.z],
            origin_mm: [g.origin.x, g.origin.y, g.origin.z],
        }
    }
}

impl fmt::Display for GridSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [x, y, z] = self.dims;
        let [sx, sy, sz] = self.spacing_mm;
        let [ox, oy, oz] = self.origin_mm;
        write!(f, "{x}×{y}×{z} voxels, spacing {sx:.3}×{sy:.3}×{sz:.3} mm, origin ({ox:.2}, {oy:.2}, {oz:.2}) mm")
    }
}

/// One checked file of the case.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FileSummary {
    /// The manifest key (`open_image`, `image`, `open_segmentation`, …).
    pub field: String,
    pub path: PathBuf,
    /// The frame used, for a 4D image.
    pub frame: Option<usize>,
    /// Frames in the file (1 for 3D).
    pub frames: usize,
    pub grid: GridSummary,
}

/// One leaflet with its voxel counts in the segmentations.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct LeafletSummary {
    pub name: String,
    pub label: u16,
    pub open_voxels: u64,
    pub closed_voxels: Option<u64>,
}

/// What `check_case` found: identity, files and grids, leaflets, model parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CaseSummary {
    pub manifest: PathBuf,
    pub case_id: String,
    pub group: Group,
    pub modality: Modality,
    pub files: Vec<FileSummary>,
    pub leaflets: Vec<LeafletSummary>,
    pub thickness_mm: f64,
    /// True when `thickness_mm` is the group default (the manifest gives none).
    pub thickness_is_default: bool,
    pub pressure_mmhg: f64,
    pub pressure_is_default: bool,
    pub has_closed_segmentation: bool,
    pub warnings: Vec<Warning>,
}

impl fmt::Display for CaseSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "case {} ({}, {})", self.case_id, self.group.as_str(), self.modality.as_str())?;
        writeln!(f, "  manifest: {}", self.manifest.display())?;
        for file in &self.files {
            let frame = match file.frame {
                Some(k) => format!(", frame {k} of {}", file.frames),
                None => String::new(),
            };
            writeln!(f, "  {}: {}{frame}", file.field, file.path.display())?;
            writeln!(f, "    {}", file.grid)?;
        }
        writeln!(f, "  leaflets:")?;
        for l in &self.leaflets {
            let closed = l.closed_voxels.map(|n| format!(", closed {n} voxels")).unwrap_or_default();
            writeln!(f, "    {} = label {}: open {} voxels{closed}", l.name, l.label, l.open_voxels)?;
        }
        let default = |d: bool| if d { " (group default)" } else { "" };
        writeln!(f, "  thickness: {} mm{}", self.thickness_mm, default(self.thickness_is_default))?;
        writeln!(f, "  pressure: {} mmHg{}", self.pressure_mmhg, default(self.pressure_is_default))?;
        if !self.has_closed_segmentation {
            writeln!(f, "  no closed_segmentation: evaluation against a manual closed segmentation is off")?;
        }
        if self.warnings.is_empty() {
            write!(f, "  no warnings")
        } else {
            write!(f, "  warnings ({}):", self.warnings.len())?;
            for w in &self.warnings {
                write!(f, "\n    {w}")?;
            }
            Ok(())
        }
    }
}

/// Loads `case.yaml` and checks the whole case: the files exist and parse, 4D frame
/// indices are in range, the images and segmentations share one grid, every leaflet
/// label is present in each segmentation and every label in them is a leaflet.
pub fn check_case(path: impl AsRef<Path>) -> Result<CaseSummary, CaseError> {
    let (case, mut warnings) = Case::load(path)?;
    let mut files = Vec::new();

    let images = [case.open_image(), case.closed_image()];
    for (image, frame_field) in images.iter().zip(["open_frame", "closed_frame"]) {
        let (summary, image_warnings) = check_image(&case, image, frame_field)?;
        warnings.extend(image_warnings);
        files.push(summary);
    }
    let open_grid = case.read_open_image()?.geometry().clone();
    let closed_grid = case.read_closed_image()?.geometry().clone();
    same_grid(&case, (&images[0], &open_grid), (&images[1], &closed_grid))?;

    let open_seg_path = case.open_segmentation();
    let open_seg = case.read_open_segmentation()?;
    let open_seg_ref = ImageRef { field: "open_segmentation", path: open_seg_path.clone(), frame: None };
    same_grid(&case, (&images[0], &open_grid), (&open_seg_ref, open_seg.geometry()))?;
    check_labels(&case, "open_segmentation", &open_seg_path, &open_seg)?;
    files.push(file_summary(&open_seg_ref, 1, open_seg.geometry()));
    let open_counts = label_counts(&open_seg);

    let mut closed_counts = None;
    if let (Some(seg_path), Some(seg)) = (case.closed_segmentation(), case.read_closed_segmentation()?) {
        let seg_ref = ImageRef { field: "closed_segmentation", path: seg_path.clone(), frame: None };
        same_grid(&case, (&images[1], &closed_grid), (&seg_ref, seg.geometry()))?;
        check_labels(&case, "closed_segmentation", &seg_path, &seg)?;
        files.push(file_summary(&seg_ref, 1, seg.geometry()));
        closed_counts = Some(label_counts(&seg));
    }
    if let Some(medial) = case.medial_surface() {
        if !medial.is_file() {
            return Err(CaseError::MissingFile {
                manifest: case.manifest_path.clone(),
                field: "medial_surface".into(),
                file: medial,
            });
        }
    }

    let m = &case.manifest;
    let leaflets = m
        .leaflet_labels
        .iter()
        .map(|(name, &label)| LeafletSummary {
            name: name.clone(),
            label,
            open_voxels: open_counts.get(&label).copied().unwrap_or(0),
            closed_voxels: closed_counts.as_ref().map(|c| c.get(&label).copied().unwrap_or(0)),
        })
        .collect();
    Ok(CaseSummary {
        manifest: case.manifest_path.clone(),
        case_id: m.case_id.clone(),
        group: m.group,
        modality: m.modality,
        files,
        leaflets,
        thickness_mm: effective_thickness_mm(m),
        thickness_is_default: m.thickness_mm.is_none(),
        pressure_mmhg: effective_pressure_mmhg(m),
        pressure_is_default: m.pressure_mmhg.is_none(),
        has_closed_segmentation: m.closed_segmentation.is_some(),
        warnings,
    })
}

fn file_summary(image: &ImageRef, frames: usize, grid: &Geometry) -> FileSummary {
    FileSummary {
        field: image.field.into(),
        path: image.path.clone(),
        frame: image.frame,
        frames,
        grid: GridSummary::of(grid),
    }
}

/// Header checks of one image: exists, 3D vs 4D as the manifest's form says, frame in range.
/// `frame_field` is the manifest key of the frame index (for a 4D image).
fn check_image(case: &Case, image: &ImageRef, frame_field: &str) -> Result<(FileSummary, Vec<Warning>), CaseError> {
    if !image.path.is_file() {
        return Err(CaseError::MissingFile {
            manifest: case.manifest_path.clone(),
            field: image.field.into(),
            file: image.path.clone(),
        });
    }
    let info = read_header(&image.path).map_err(|e| case.volume_error(image.field, &image.path, e))?;
    match image.frame {
        Some(frame) if frame >= info.frames => {
            return Err(CaseError::FrameOutOfRange {
                manifest: case.manifest_path.clone(),
                field: frame_field.into(),
                image: image.path.clone(),
                frame,
                frames: info.frames,
            })
        }
        None if info.frames > 1 => {
            return Err(CaseError::Field {
                path: case.manifest_path.clone(),
                field: image.field.into(),
                message: format!(
                    "{} is 4D ({} frames); name it as `image` with `open_frame` and `closed_frame`",
                    image.path.display(),
                    info.frames
                ),
            })
        }
        _ => {}
    }
    let mut warnings = Vec::new();
    if info.has_text_fields {
        warnings.push(Warning {
            file: image.path.clone(),
            field: None,
            message: "header text fields (descrip, aux_file, …) are not empty; they may carry patient data".into(),
        });
    }
    Ok((file_summary(image, info.frames, &info.geometry), warnings))
}

fn same_grid(case: &Case, a: (&ImageRef, &Geometry), b: (&ImageRef, &Geometry)) -> Result<(), CaseError> {
    if a.1.same_grid(b.1, GRID_TOLERANCE_MM) {
        return Ok(());
    }
    let describe = |g: &Geometry| {
        let mut s = GridSummary::of(g).to_string();
        if !g.direction.is_identity(1e-6) {
            s.push_str(&format!(", direction {:?}", g.direction.as_slice()));
        }
        s
    };
    let side = |(image, grid): (&ImageRef, &Geometry)| {
        Box::new(GridSide { field: image.field.into(), file: image.path.clone(), grid: describe(grid) })
    };
    Err(CaseError::GridMismatch { manifest: case.manifest_path.clone(), a: side(a), b: side(b) })
}

/// Voxel count per non-zero label.
fn label_counts(labels: &LabelVolume) -> BTreeMap<u16, u64> {
    let mut counts = vec![0u64; 1 << 16];
    for &v in labels.data() {
        counts[v as usize] += 1;
    }
    (1..counts.len()).filter(|&l| counts[l] > 0).map(|l| (l as u16, counts[l])).collect()
}

/// Every leaflet label present, every present label a leaflet.
fn check_labels(case: &Case, field: &str, path: &Path, labels: &LabelVolume) -> Result<(), CaseError> {
    let present = labels.labels();
    let leaflets = &case.manifest.leaflet_labels;
    let missing: Vec<String> =
        leaflets.iter().filter(|(_, v)| present.binary_search(v).is_err()).map(|(n, v)| format!("{n} = {v}")).collect();
    if !missing.is_empty() {
        return Err(CaseError::MissingLeafletLabels {
            manifest: case.manifest_path.clone(),
            field: field.into(),
            segmentation: path.to_path_buf(),
            missing: missing.join(", "),
        });
    }
    let unmapped: Vec<String> =
        present.iter().filter(|v| !leaflets.values().any(|l| l == *v)).map(|v| v.to_string()).collect();
    if !unmapped.is_empty() {
        return Err(CaseError::UnmappedLabels {
            manifest: case.manifest_path.clone(),
            field: field.into(),
            segmentation: path.to_path_buf(),
            values: unmapped.join(", "),
        });
    }
    Ok(())
}
