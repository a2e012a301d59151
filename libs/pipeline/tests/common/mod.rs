//! Phantom cases for the pipeline tests, written once per test binary into a tempdir.

#![allow(dead_code)]

use std::path::PathBuf;

use vt_case::{Case, Modality};
use vt_phantom::{Age, CaseSpec, ImageSize, ValveType};
use vt_pipeline::{PipelineParams, RegistrationSettings};

/// A small phantom case (about 64³) in its own directory under a kept tempdir.
pub fn make_case(valve: ValveType, age: Age, modality: Modality, seed: u64) -> (tempfile::TempDir, Case) {
    let dir = tempfile::tempdir().unwrap();
    let spec = CaseSpec { valve, age, modality, seed, size: ImageSize::Small };
    let written = vt_phantom::write_case(&spec, dir.path(), &vt_observe::Silent).unwrap();
    let (case, _) = Case::load(&written.manifest).unwrap();
    (dir, case)
}

pub fn case_dir(case: &Case) -> PathBuf {
    case.dir.clone()
}

/// Paper registration settings, a coarse mesh and a short closure: fast enough for tests,
/// faithful enough to judge the method.
pub fn test_params() -> PipelineParams {
    let mut p = PipelineParams::default();
    p.medial.edge_mm = 1.5;
    p.fe.end_s = 0.08;
    p
}

/// Reduced iterations where a test is about plumbing only.
pub fn quick_params() -> PipelineParams {
    let mut p = test_params();
    p.direct = RegistrationSettings::default().with_iterations(&[30, 15]);
    p.binary = RegistrationSettings::for_binary().with_iterations(&[30, 15]);
    p.synthetic = RegistrationSettings::default().with_iterations(&[30, 15]);
    p
}
