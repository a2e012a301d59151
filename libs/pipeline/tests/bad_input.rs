//! Bad input and failing steps: clear errors, or a report that says what failed while the
//! direct result is kept.

mod common;

use common::*;
use vt_case::{Case, Modality};
use vt_phantom::{Age, ValveType};
use vt_pipeline::{run_case, PipelineError};
use vt_volume::{Geometry, Volume};

#[test]
fn a_segmentation_outside_the_image_is_an_error_naming_it() {
    let (_dir, case) = make_case(ValveType::Tav, Age::Adult, Modality::Tee, 3);
    let path = case.open_segmentation();
    let seg = vt_volume::read_labels(&path, None).unwrap();
    let g = seg.geometry();
    let shifted =
        Geometry::new(g.dims, [g.spacing.x, g.spacing.y, g.spacing.z], [g.origin.x + 500.0, g.origin.y, g.origin.z])
            .unwrap();
    let moved = Volume::from_vec(shifted, seg.into_data()).unwrap();
    vt_volume::write_labels(&path, &moved, vt_volume::VoxelType::U16).unwrap();
    let err = run_case(&case, &quick_params(), &vt_observe::Silent).unwrap_err();
    assert!(matches!(err, PipelineError::SegmentationOutsideImage { .. }), "{err:?}");
    let text = err.to_string();
    assert!(text.contains("seg_open.nii.gz") && text.contains("open_segmentation"), "{text}");
    assert!(text.contains("open.nii.gz"), "{text}");
}

#[test]
fn a_segmentation_without_leaflet_labels_is_an_error_naming_the_labels() {
    let (_dir, case) = make_case(ValveType::Tav, Age::Adult, Modality::Tee, 3);
    let path = case.open_segmentation();
    let seg = vt_volume::read_labels(&path, None).unwrap();
    let relabelled = seg.map(|&v| if v == 0 { 0 } else { v + 10 });
    vt_volume::write_labels(&path, &relabelled, vt_volume::VoxelType::U16).unwrap();
    let err = run_case(&case, &quick_params(), &vt_observe::Silent).unwrap_err();
    assert!(matches!(err, PipelineError::EmptySegmentation { .. }), "{err:?}");
    assert!(err.to_string().contains("[1, 2, 3]"), "{err}");
}

#[test]
fn a_failing_fe_is_reported_and_the_direct_result_is_kept() {
    let (_dir, case) = make_case(ValveType::Tav, Age::Adult, Modality::Tee, 3);
    let mut params = quick_params();
    params.fe.max_iterations = 1;
    params.fe.max_retries = 0;
    let mut outcome = run_case(&case, &params, &vt_observe::Silent).unwrap();
    let report = outcome.report.clone();
    assert_eq!(report.errors.len(), 1, "{:?}", report.errors);
    assert_eq!(report.errors[0].step, "fe");
    assert!(report.errors[0].message.contains("FE closure"), "{}", report.errors[0].message);
    assert!(!report.fe.unwrap().converged);
    assert!(report.strain.is_none() && report.segmentation.is_none() && outcome.tracking.is_none());
    // The direct result is there and scored.
    let direct = outcome.direct_scores.unwrap();
    assert!(direct.msd_mm > 0.0 && direct.msd_mm < 10.0 && direct.dice > 0.0);
    assert!(outcome.direct.segmentation.data().iter().any(|&v| v != 0));
    let out = tempfile::tempdir().unwrap();
    let written = vt_pipeline::write_outputs(&mut outcome, out.path()).unwrap();
    assert!(written.iter().any(|p| p.ends_with("segmentation_direct.nii.gz")));
    assert!(!out.path().join("segmentation_proposed.nii.gz").exists());
    let text = std::fs::read_to_string(out.path().join("report.json")).unwrap();
    let back: vt_report::CaseReport = serde_json::from_str(&text).unwrap();
    assert_eq!(back.errors, report.errors);
    assert_eq!(back.direct_segmentation, Some(direct), "report.json keeps the direct scores");
    let md = std::fs::read_to_string(out.path().join("report.md")).unwrap();
    assert!(
        md.contains(&format!(
            "Direct registration only (the FE-augmented tracking failed, see Errors): MSD {:.2} mm",
            direct.msd_mm
        )),
        "{md}"
    );
}

#[test]
fn a_case_without_closed_segmentation_has_no_evaluation_and_no_error() {
    let (_dir, case) = make_case(ValveType::Tav, Age::Adult, Modality::Tee, 1);
    let mut manifest = case.manifest.clone();
    manifest.closed_segmentation = None;
    let case = Case::new(&case.manifest_path, manifest).unwrap();
    // The paper's registration settings: with fewer iterations this small case's tracking is
    // rejected as implausible, which would be an error.
    let outcome = run_case(&case, &test_params(), &vt_observe::Silent).unwrap();
    let report = &outcome.report;
    assert!(report.errors.is_empty(), "{:?}", report.errors);
    assert!(report.segmentation.is_none() && outcome.direct_scores.is_none());
    assert!(report.strain.is_some() && report.fe.unwrap().converged);
    assert!(!report.timings_s.contains_key("evaluation"));
}
