//! The two FE priors on one phantom, after one FE closure: the paper's binary-frame
//! registrations and the smooth extension of the FE displacement. Both must beat the
//! direct registration against the closed truth; the numbers are printed for the report.

mod common;

use common::*;
use vt_case::Modality;
use vt_phantom::{Age, ValveType};
use vt_pipeline::{
    compare_with_truth, label_names, read_inputs, read_truth, run_inputs, segmentation_scores, strain, track, FePrior,
    Timings, TrackingInputs,
};

#[test]
fn both_priors_beat_direct_registration_on_a_tav_tee_phantom() {
    let (_dir, case) = make_case(ValveType::Tav, Age::Adult, Modality::Tee, 2);
    let params = test_params();
    let inputs = read_inputs(&case, &params).unwrap();
    let truth = read_truth(&case.dir).unwrap().unwrap();
    let manual = inputs.closed_segmentation.as_ref().unwrap();
    let names = label_names(&inputs.labels);
    let mut timings = Timings::default();
    let base = run_inputs(&case, &inputs, &params, &mut timings, &vt_observe::Silent).unwrap();
    assert!(base.report.errors.is_empty(), "{:?}", base.report.errors);
    let (medial, fe) = (base.medial.as_ref().unwrap(), base.fe.as_ref().unwrap());
    let direct = segmentation_scores(manual, &base.direct.segmentation, &inputs.labels, "direct").unwrap();
    let tracking_inputs = TrackingInputs {
        open: &inputs.open,
        closed: &inputs.closed,
        open_segmentation: &inputs.open_segmentation,
        open_mesh: &medial.mesh,
        thickness_mm: inputs.thickness_mm,
    };
    let mut results = Vec::new();
    for prior in [FePrior::Registration, FePrior::Extension { sigma_mm: 1.0 }] {
        let p = vt_pipeline::PipelineParams { prior, ..params.clone() };
        let mut t = Timings::default();
        let tracking = track(&tracking_inputs, fe, &p, &mut t, &vt_observe::Silent).unwrap();
        let proposed = segmentation_scores(manual, &tracking.proposed, &inputs.labels, "proposed").unwrap();
        let s = strain(&medial.mesh, fe.last(), &tracking.tracked, &medial.axis, &names).unwrap();
        let cmp = compare_with_truth(&truth, &medial.mesh, fe.last(), &tracking.tracked, &s, &names).unwrap();
        let all = cmp.exact["all"];
        println!(
            "{prior:?}: seg MSD direct {:.3} → proposed {:.3} mm ({:+.1} %), Dice {:.3} → {:.3}; tracked mesh {:.3} mm; \
             exact areal err {:+.2} pts (rmse {:.2}); prior {:.1} s, φ3 {:.1} s",
            direct.msd_mm,
            proposed.msd_mm,
            100.0 * (proposed.msd_mm / direct.msd_mm - 1.0),
            direct.dice,
            proposed.dice,
            cmp.tracked_mesh_msd_mm,
            100.0 * all.areal.mean_error,
            100.0 * all.areal.rmse,
            t.0["fe_prior"],
            t.0["synthetic_registration"],
        );
        results.push((proposed.msd_mm, cmp.tracked_mesh_msd_mm));
    }
    for (msd, _) in &results {
        assert!(*msd < direct.msd_mm, "{results:?} vs direct {}", direct.msd_mm);
    }
}
