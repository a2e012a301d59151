//! Benchmark over the small phantoms (TAV / BAV / UAV, adult / pediatric, TEE / CT), both FE
//! priors after one FE closure per case: segmentation MSD direct vs proposed, the tracked
//! mesh against the true closed surface, strain errors (exact and paper), step times.
//! Slow (about a minute per case), so ignored by default:
//! `cargo test -p vt-pipeline --test phantom_sweep -- --ignored --nocapture`.
//! It asserts the criteria for the paper's prior (mean MSD improvement ≥ 40 %, no
//! case worse by more than 5 %, every case run to the end).

mod common;

use common::*;
use vt_case::Modality;
use vt_phantom::{Age, ValveType};
use vt_pipeline::{
    compare_with_truth, label_names, read_inputs, read_truth, run_inputs, segmentation_scores, strain, track, FePrior,
    PipelineParams, Timings, TrackingInputs,
};

/// Improvement (1 − proposed/direct MSD) of each prior, or the step that failed.
fn run_one(valve: ValveType, age: Age, modality: Modality) -> Result<Vec<f64>, String> {
    let (_dir, case) = make_case(valve, age, modality, 1);
    let params = test_params();
    let inputs = read_inputs(&case, &params).unwrap();
    let truth = read_truth(&case.dir).unwrap().unwrap();
    let manual = inputs.closed_segmentation.as_ref().unwrap();
    let names = label_names(&inputs.labels);
    let mut timings = Timings::default();
    let base = run_inputs(&case, &inputs, &params, &mut timings, &vt_observe::Silent).unwrap();
    let times: Vec<String> = timings.0.iter().map(|(k, v)| format!("{k} {v:.1}")).collect();
    println!("{}: times (s) {}", case.manifest.case_id, times.join(", "));
    if !base.report.errors.is_empty() {
        return Err(format!("{:?}", base.report.errors));
    }
    let (medial, fe) = (base.medial.as_ref().unwrap(), base.fe.as_ref().unwrap());
    let direct = segmentation_scores(manual, &base.direct.segmentation, &inputs.labels, "direct").unwrap();
    let direct_mesh = vt_transform::move_mesh(&medial.mesh, &base.direct.registration.push_forward_chain().unwrap());
    println!(
        "  direct: MSD {:.3} mm, Dice {:.3}; direct mesh {:.3} mm, FE last frame {:.3} mm from the true closed surface",
        direct.msd_mm,
        direct.dice,
        vt_pipeline::mesh_msd(&direct_mesh, &truth.closed).unwrap(),
        vt_pipeline::mesh_msd(fe.last(), &truth.closed).unwrap(),
    );
    let inputs_t = TrackingInputs {
        open: &inputs.open,
        closed: &inputs.closed,
        open_segmentation: &inputs.open_segmentation,
        open_mesh: &medial.mesh,
        thickness_mm: inputs.thickness_mm,
    };
    let mut improvements = Vec::new();
    for prior in [FePrior::Registration, FePrior::Extension { sigma_mm: 1.0 }] {
        let p = PipelineParams { prior, ..params.clone() };
        let mut t = Timings::default();
        let tracking = track(&inputs_t, fe, &p, &mut t, &vt_observe::Silent).map_err(|e| e.to_string())?;
        let proposed = segmentation_scores(manual, &tracking.proposed, &inputs.labels, "proposed").unwrap();
        let s = strain(&medial.mesh, fe.last(), &tracking.tracked, &medial.axis, &names).map_err(|e| e.to_string())?;
        let cmp = compare_with_truth(&truth, &medial.mesh, fe.last(), &tracking.tracked, &s, &names).unwrap();
        let improvement = 1.0 - proposed.msd_mm / direct.msd_mm;
        println!(
            "  {prior:?}: MSD {:.3} mm ({:+.1} %), Dice {:.3}; tracked mesh {:.3} mm",
            proposed.msd_mm,
            -100.0 * improvement,
            proposed.dice,
            cmp.tracked_mesh_msd_mm
        );
        for (mode, table) in [("exact", &cmp.exact), ("paper", &cmp.paper)] {
            let rows: Vec<String> = table
                .iter()
                .map(|(leaflet, e)| {
                    format!(
                        "{leaflet} areal {:+.1} (rmse {:.0}) eff {:+.1} (rmse {:.0})",
                        100.0 * e.areal.mean_error,
                        100.0 * e.areal.rmse,
                        100.0 * e.effective.mean_error,
                        100.0 * e.effective.rmse
                    )
                })
                .collect();
            println!("    {mode} strain error (pts): {}", rows.join("; "));
        }
        improvements.push(improvement);
    }
    Ok(improvements)
}

#[test]
#[ignore = "benchmark: several minutes"]
fn small_phantoms_proposed_versus_direct() {
    let cases = [
        (ValveType::Tav, Age::Adult, Modality::Tee),
        (ValveType::Bav, Age::Adult, Modality::Tee),
        (ValveType::Uav, Age::Adult, Modality::Tee),
        (ValveType::Tav, Age::Adult, Modality::Ct),
        (ValveType::Bav, Age::Pediatric, Modality::Ct),
        (ValveType::Tav, Age::Pediatric, Modality::Tee),
    ];
    let mut paper_prior = Vec::new();
    let mut failures = Vec::new();
    for (valve, age, modality) in cases {
        match run_one(valve, age, modality) {
            Ok(improvements) => paper_prior.push(improvements[0]),
            Err(e) => {
                println!("  failed: {e}");
                failures.push(e);
            }
        }
    }
    let mean = paper_prior.iter().sum::<f64>() / paper_prior.len().max(1) as f64;
    println!("mean MSD improvement (paper prior) {:.1} % over {} cases", 100.0 * mean, paper_prior.len());
    assert!(failures.is_empty(), "{failures:?}");
    assert!(mean >= 0.4 && paper_prior.iter().all(|&i| i > -0.05), "{paper_prior:?}");
}
