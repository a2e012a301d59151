//! The case: its manifest (`case.yaml`, DESIGN §3), validation, and loading its images.
//!
//! `load_manifest` reads and validates the manifest alone (unknown keys are warnings);
//! `check_case` also opens every file it names and checks grids, frames and labels.
//! Relative paths in a manifest are relative to the manifest's directory (`Case`).

mod anonymise;
mod case;
mod check;
mod error;
mod leaflets;
mod load;
mod manifest;

pub use anonymise::{anonymise_case, AnonymiseSummary, AnonymisedFile, ANONYMOUS_CASE_ID};
pub use case::{Case, ImageRef};
pub use check::{check_case, CaseSummary, FileSummary, GridSummary, LeafletSummary};
pub use error::{CaseError, GridSide, Warning};
pub use load::{
    effective_pressure_mmhg, effective_thickness_mm, load_manifest, manifest_path, parse_manifest, save_manifest,
    validate_manifest, MANIFEST_KEYS, PLAUSIBLE_PRESSURE_MMHG, PLAUSIBLE_THICKNESS_MM,
};
pub use manifest::{Group, Manifest, Modality};
