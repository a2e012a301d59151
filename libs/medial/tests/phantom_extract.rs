//! The automatic medial surface against the phantoms' true open mid-surfaces (every
//! valve type, both ages, both modalities among the four cases).

mod common;

use std::sync::OnceLock;

use common::*;
use vt_case::Modality;
use vt_medial::{extract_medial_surface, MedialParams};
use vt_phantom::{Age, ValveType};

fn cases() -> &'static [PhantomCase] {
    static CASES: OnceLock<Vec<PhantomCase>> = OnceLock::new();
    CASES.get_or_init(|| {
        vec![
            make_case(ValveType::Tav, Age::Adult, Modality::Tee),
            make_case(ValveType::Bav, Age::Adult, Modality::Ct),
            make_case(ValveType::Uav, Age::Pediatric, Modality::Tee),
            make_case(ValveType::Tav, Age::Pediatric, Modality::Ct),
            make_case(ValveType::Bav, Age::Pediatric, Modality::Tee),
            make_case(ValveType::Uav, Age::Adult, Modality::Ct),
        ]
    })
}

#[test]
fn extracted_surfaces_match_the_truth_with_good_triangles() {
    let params = MedialParams::default();
    let mut failures = Vec::new();
    for case in cases() {
        let medial =
            extract_medial_surface(&case.seg, &case.labels, case.thickness, &params, &vt_observe::Silent).unwrap();
        let report = evaluate(&medial.mesh, &case.truth, &case.seg, case.thickness, params.edge_mm);
        eprintln!("{}: {report:?}", case.name);
        failures.extend(report.failures(case.labels.len()).into_iter().map(|f| format!("{}: {f}", case.name)));
        let thickness = medial.mesh.cell_array("thickness").unwrap();
        assert!(thickness.values.iter().all(|&t| t == case.thickness));
        let commissure = medial.mesh.point_array("commissure").unwrap();
        assert!(commissure.values.iter().filter(|&&c| c == 1.0).count() >= 4 * case.labels.len());
    }
    assert!(failures.is_empty(), "{failures:?}");
}

#[test]
fn extraction_is_deterministic() {
    let case = &cases()[0];
    let params = MedialParams::default();
    let a = extract_medial_surface(&case.seg, &case.labels, case.thickness, &params, &vt_observe::Silent).unwrap();
    let b = extract_medial_surface(&case.seg, &case.labels, case.thickness, &params, &vt_observe::Silent).unwrap();
    assert_eq!(a.mesh, b.mesh);
}

#[test]
fn the_axis_override_is_used() {
    let case = &cases()[0];
    let estimated = vt_medial::estimate_axis(&case.seg, &case.labels).unwrap();
    let params = MedialParams { axis: Some(estimated), ..MedialParams::default() };
    let given = extract_medial_surface(&case.seg, &case.labels, case.thickness, &params, &vt_observe::Silent).unwrap();
    assert_eq!(given.axis, estimated);
    // A reversed axis turns every height around, so hinge and free edge swap: the
    // override really drives the extraction.
    let flipped = vt_medial::ValveAxis::new(estimated.centre, -estimated.direction.into_inner()).unwrap();
    let params = MedialParams { axis: Some(flipped), ..MedialParams::default() };
    let wrong = extract_medial_surface(&case.seg, &case.labels, case.thickness, &params, &vt_observe::Silent).unwrap();
    assert!(boundary_agreement(&wrong.mesh, &case.truth) < 0.5);
}
