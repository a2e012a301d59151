//! The case manifest, `case.yaml` (DESIGN §3). Keys are exactly these; unknown keys
//! give a warning so manifests written by other tools still load.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// Patient group; selects the default thickness and pressure (paper Table 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Group {
    AdultTrileaflet,
    AdultBicuspid,
    Pediatric,
}

impl Group {
    /// Leaflet thickness used in the model (paper Table 1): 1.2 mm adult, 1.0 mm pediatric.
    pub fn default_thickness_mm(self) -> f64 {
        match self {
            Group::Pediatric => 1.0,
            _ => 1.2,
        }
    }

    /// Transvalvular pressure (paper Table 1): 75 mmHg adult, 45 mmHg pediatric.
    pub fn default_pressure_mmhg(self) -> f64 {
        match self {
            Group::Pediatric => 45.0,
            _ => 75.0,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Group::AdultTrileaflet => "adult-trileaflet",
            Group::AdultBicuspid => "adult-bicuspid",
            Group::Pediatric => "pediatric",
        }
    }
}

/// Imaging modality.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Modality {
    Tee,
    Ct,
}

impl Modality {
    pub fn as_str(self) -> &'static str {
        match self {
            Modality::Tee => "tee",
            Modality::Ct => "ct",
        }
    }
}

/// `case.yaml` as written on disk. Paths are as written (relative to the manifest).
/// Either `open_image` + `closed_image`, or `image` (4D) + `open_frame` + `closed_frame`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub case_id: String,
    pub group: Group,
    pub modality: Modality,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub open_image: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closed_image: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image: Option<PathBuf>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub open_frame: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closed_frame: Option<usize>,
    pub open_segmentation: PathBuf,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub closed_segmentation: Option<PathBuf>,
    /// Leaflet name → label value, e.g. {L: 1, R: 2, N: 3}; fused cusps {LR: 1, N: 3}.
    pub leaflet_labels: BTreeMap<String, u16>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness_mm: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure_mmhg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub medial_surface: Option<PathBuf>,
}
