//! The case: its manifest (`case.yaml`), validation, and loading its images.

mod manifest;

pub use manifest::{Group, Manifest, Modality};
