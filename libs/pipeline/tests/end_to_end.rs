//! The method against a phantom's ground truth: the proposed segmentation is closer to the
//! closed truth than the direct one, the tracked mesh is close to the true closed
//! mid-surface, and the exact-mode strain is near the truth. Also the files of a run.

mod common;

use common::*;
use vt_case::Modality;
use vt_phantom::{Age, ValveType};

fn print_report(r: &vt_report::CaseReport) {
    let s = r.segmentation.as_ref().unwrap();
    let t = r.truth.as_ref().unwrap();
    println!(
        "{}: MSD direct {:.3} proposed {:.3} ({:+.1} %); HD95 {:.2} → {:.2}; Dice {:.3} → {:.3}; mesh to truth: tracked {:.3}, synthetic {:.3} mm",
        r.case_id,
        s.direct.msd_mm,
        s.proposed.msd_mm,
        -100.0 * s.improvement,
        s.direct.hd95_mm,
        s.proposed.hd95_mm,
        s.direct.dice,
        s.proposed.dice,
        t.tracked_mesh_msd_mm,
        t.synthetic_mesh_msd_mm
    );
    for (mode, table) in [("exact", &t.exact), ("paper", &t.paper)] {
        for (leaflet, e) in table {
            println!(
                "  {mode} {leaflet}: areal mean err {:+.2} pts rmse {:.2}; effective {:+.2} rmse {:.2}; magnitude {:+.2} rmse {:.2}",
                100.0 * e.areal.mean_error,
                100.0 * e.areal.rmse,
                100.0 * e.effective.mean_error,
                100.0 * e.effective.rmse,
                100.0 * e.gl_magnitude.mean_error,
                100.0 * e.gl_magnitude.rmse
            );
        }
    }
    println!("  fe {:?}", r.fe);
    println!("  timings {:?}", r.timings_s);
}

#[test]
fn tav_tee_proposed_beats_direct_against_the_truth() {
    let (_dir, case) = make_case(ValveType::Tav, Age::Adult, Modality::Tee, 1);
    let mut outcome = vt_pipeline::run_case(&case, &test_params(), &vt_observe::Silent).unwrap();
    let r = &outcome.report;
    assert!(r.errors.is_empty(), "{:?}", r.errors);
    print_report(r);
    let s = r.segmentation.unwrap();
    // The goal is −40 % on average; this phantom measured −86 %.
    assert!(s.improvement > 0.4, "{s:?}");
    assert!(s.proposed.dice > s.direct.dice, "{s:?}");
    // φ3 brings the FE's synthetic closed surface closer to the true one.
    let t = r.truth.as_ref().unwrap();
    assert!(t.tracked_mesh_msd_mm < t.synthetic_mesh_msd_mm && t.tracked_mesh_msd_mm < 1.0, "{t:?}");
    assert_eq!(t.exact.keys().collect::<Vec<_>>(), ["L", "N", "R", "all"]);
    // Paper mode = exact mode when the image step is the identity (tracked = FE last frame).
    let (medial, fe) = (outcome.medial.as_ref().unwrap(), outcome.fe.as_ref().unwrap());
    let names = vt_pipeline::label_names(&case.manifest.leaflet_labels);
    let same = vt_pipeline::strain(&medial.mesh, fe.last(), fe.last(), &medial.axis, &names).unwrap();
    for ((name, exact), (_, paper)) in same.exact.measures().into_iter().zip(same.paper.measures()) {
        let worst = exact.iter().zip(paper).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-9, "{name}: paper and exact differ by {worst}");
    }
    let out = tempfile::tempdir().unwrap();
    vt_pipeline::write_outputs(&mut outcome, out.path()).unwrap();
    for name in ["report.json", "open_medial.vtk", "fe_frame_0.vtk", "fe_frame_2.vtk", "tracked_closed.vtk"] {
        assert!(out.path().join(name).is_file(), "{name}");
    }
    let tracked = vt_mesh::read_mesh(out.path().join("tracked_closed.vtk")).unwrap();
    let open = vt_mesh::read_mesh(out.path().join("open_medial.vtk")).unwrap();
    assert_eq!(tracked.triangles, open.triangles);
    assert_eq!(tracked.vertices, outcome.tracking.as_ref().unwrap().tracked.vertices);
    let areal = tracked.cell_array("exact_areal").unwrap();
    assert_eq!(areal.values, outcome.strain.as_ref().unwrap().exact.areal);
    for name in ["direct", "phi1", "phi2", "phi3"] {
        let mat = vt_transform::read_affine(out.path().join(format!("transforms/{name}_affine.mat"))).unwrap();
        assert!(mat.matrix.iter().all(|v| v.is_finite()));
    }
    let warp = vt_transform::read_warp(out.path().join("transforms/phi3_warp.nii.gz")).unwrap();
    let ours = &outcome.tracking.as_ref().unwrap().phi3.warp;
    let max_diff = warp.data().iter().zip(ours.data()).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
    assert!(max_diff < 1e-4, "warp file differs by {max_diff} mm");
}

/// The adult TAV CT phantom: with an affine first stage for the binary FE frames the prior
/// shrank the whole volume (φ1 scaled by ≈ 2) and the tracking was rejected; with the rigid
/// stage it is tracked (measured −70 %).
#[test]
fn tav_ct_binary_prior_keeps_the_root_and_tracks() {
    let (_dir, case) = make_case(ValveType::Tav, Age::Adult, Modality::Ct, 1);
    let outcome = vt_pipeline::run_case(&case, &test_params(), &vt_observe::Silent).unwrap();
    let r = &outcome.report;
    assert!(r.errors.is_empty(), "{:?}", r.errors);
    print_report(r);
    let s = r.segmentation.unwrap();
    assert!(s.improvement > 0.4, "{s:?}");
    let t = r.truth.as_ref().unwrap();
    assert!(t.tracked_mesh_msd_mm < 1.0, "{t:?}");
}
