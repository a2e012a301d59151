//! The case report `report.json` (schema: DESIGN §7) as Rust types, and what is made from
//! reports: `report.md`, cohort tables and figures.
//!
//! The types here are the one definition of the schema: the pipeline fills a
//! [`CaseReport`], the CLI writes it, the cohort command reads many of them back. Keys are
//! stable; new keys may be added (readers ignore unknown keys).
//!
//! Made from reports:
//! - [`case_markdown`] / [`write_case_markdown`]: report.md, the case's rows of the paper's
//!   Tables 3 and 4, strain per leaflet in both modes, FE, truth comparison, errors, timings;
//! - [`strain_map_png`], [`strain_maps_png`] ([`standard_strain_maps`]): strain maps of the
//!   closed valve seen from the aorta with colour bars; [`contour_slices_png`]: mid-slices
//!   with the direct, proposed and manual contours;
//! - [`Cohort::from_reports`] and [`write_cohort`]: cohort.json, cohort.md (with the paper's
//!   numbers from [`paper`]), cohort.csv, cohort_groups.csv and the Fig. 7-like PNGs.
//!
//! Pictures are drawn by `vt-figure`.

mod cohort;
mod cohort_tables;
mod figures;
pub mod format;
mod json_io;
mod markdown;
pub mod paper;
#[cfg(test)]
mod test_support;

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};
pub use vt_strain::{Statistic, StrainSummary};

pub use cohort::{
    CaseFailure, CaseOutcome, CaseValue, Cohort, GroupRow, LeafletGroupStrain, MeanSd, ScoreSummary, MEASURES,
};
pub use cohort_tables::{cohort_cases_csv, cohort_groups_csv, cohort_markdown, write_cohort, CohortFiles};
pub use figures::{
    contour_slices_png, standard_strain_maps, strain_figure_png, strain_map_image, strain_map_image_from,
    strain_map_png, strain_maps_png, strain_scale, StrainMap,
};
pub use json_io::{read_report, write_report};
pub use markdown::{case_markdown, leaflet_order, write_case_markdown, STEP_ORDER};

/// Errors of writing reports, tables and figures; each names the file or input at fault.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Figure(#[from] vt_figure::FigureError),
    #[error("{path}: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}: {message}")]
    Json { path: PathBuf, message: String },
    #[error("{what}: {message}")]
    Input { what: String, message: String },
}

/// Strain statistics of one mode: `"all"` and one entry per leaflet name (L, R, N, fused "LR"…).
pub type StrainByLeaflet = BTreeMap<String, StrainSummary>;

/// One case's report (DESIGN §7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseReport {
    pub case_id: String,
    /// "adult-trileaflet", "adult-bicuspid", "pediatric".
    pub group: String,
    /// "tee", "ct".
    pub modality: String,
    pub valvetrack_version: String,
    /// SHA-256 (hex) of the canonical JSON of every parameter of the run.
    pub parameters_hash: String,
    /// Present when a closed manual segmentation was given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub segmentation: Option<SegmentationEvaluation>,
    /// The direct segmentation's scores when a manual segmentation was given but the
    /// proposed one could not be evaluated (its tracking failed); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direct_segmentation: Option<SegmentationScores>,
    /// Present when the FE-augmented tracking ran to the end (absent when it failed:
    /// then `errors` says why and the direct result is still reported).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub strain: Option<StrainReport>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fe: Option<FeSummary>,
    /// Step name → wall time in seconds, and "total". Step names: direct_registration, medial,
    /// fe, fe_prior, synthetic_registration, strain, evaluation, outputs.
    pub timings_s: BTreeMap<String, f64>,
    /// Comparison with a phantom's exact ground truth (truth/ next to the case), when present.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truth: Option<TruthComparison>,
    /// Errors of steps that failed without stopping the case (e.g. the FE did not converge).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<StepError>,
}

/// Surface distance and overlap of one closed segmentation against the manual one.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SegmentationScores {
    pub msd_mm: f64,
    pub hd95_mm: f64,
    pub dice: f64,
}

/// Direct and proposed closed segmentations against the manual closed segmentation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SegmentationEvaluation {
    pub direct: SegmentationScores,
    pub proposed: SegmentationScores,
    /// 1 − proposed.msd / direct.msd.
    pub improvement: f64,
}

impl SegmentationEvaluation {
    pub fn new(direct: SegmentationScores, proposed: SegmentationScores) -> Self {
        SegmentationEvaluation { direct, proposed, improvement: 1.0 - proposed.msd_mm / direct.msd_mm }
    }
}

/// Strain of the tracked closed valve relative to the open valve, in both modes (DESIGN §1 step 11).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StrainReport {
    /// F = F2·F1 from open to tracked closed; thickness from incompressibility.
    pub exact: StrainByLeaflet,
    /// The paper's sum E_FE + E_2D, ε_A = ε_A1 + ε_A2.
    pub paper: StrainByLeaflet,
}

/// How the FE closure went.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FeSummary {
    pub converged: bool,
    pub steps: usize,
    pub newton_iterations: usize,
    /// Smallest mid-surface distance between non-neighbouring parts over the kept frames.
    pub min_gap_mm: f64,
    pub triangles: usize,
    pub simulated_time_s: f64,
}

/// A step that failed; the case continued without its results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepError {
    pub step: String,
    pub message: String,
}

/// Per-leaflet strain error against a phantom's exact strain (truth mapped through the open surface).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StrainError {
    /// Area-weighted mean strain minus the truth's mean (fraction; 0.01 = 1 point).
    pub mean_error: f64,
    /// Per-location root-mean-square error (fraction).
    pub rmse: f64,
}

/// Errors of one leaflet (or "all") for the reported measures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LeafletStrainError {
    pub areal: StrainError,
    pub effective: StrainError,
    pub gl_magnitude: StrainError,
}

/// Comparison with a phantom's ground truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthComparison {
    /// Mean surface distance of the tracked closed mid-surface to the true closed mid-surface (mm).
    pub tracked_mesh_msd_mm: f64,
    /// The same for the FE's synthetic closed mid-surface (mm).
    pub synthetic_mesh_msd_mm: f64,
    /// Strain errors of the exact mode, per leaflet name and "all".
    pub exact: BTreeMap<String, LeafletStrainError>,
    /// Strain errors of the paper mode.
    pub paper: BTreeMap<String, LeafletStrainError>,
}
