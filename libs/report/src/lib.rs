//! The case report `report.json` (schema: DESIGN §7) as Rust types, and what is made from
//! reports: `report.md`, cohort tables and figures.
//!
//! The types here are the one definition of the schema: the pipeline fills a
//! [`CaseReport`], the CLI writes it, the cohort command reads many of them back. Keys are
//! stable; new keys may be added (readers ignore unknown keys).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
pub use vt_strain::{Statistic, StrainSummary};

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
