//! The last step: evaluation, truth comparison, the case report and every output file,
//! from the messages of the earlier steps, exactly as `run_case` + `write_outputs` do.

use std::collections::BTreeMap;
use std::path::Path;

use vt_msgs::{CaseHeader, DirectRegistration, FeClosure, MedialModel, StepOutcome, StrainResult, TrackingResult};
use vt_pipeline::{
    assemble_report, attach_strain, step_evaluation, step_truth, CaseOutcome, ClosedFrame, DirectResult, Evaluation,
    EvaluationInputs, ReportParts, Results, Timings,
};
use vt_report::StepError;

use crate::context::{is_skipped, step_error, StepContext};
use crate::convert::*;
use crate::steps::{same_topology, CaseInputMessages};
use crate::GraphError;

/// Keeps a decoded value of a step that worked; records the error of one that failed.
fn value<T>(
    errors: &mut Vec<StepError>,
    outcome: &StepOutcome,
    decode: impl FnOnce() -> Result<T, GraphError>,
) -> Result<Option<T>, GraphError> {
    if outcome.ok {
        return decode().map(Some);
    }
    errors.extend(step_error(outcome));
    Ok(None)
}

/// Keeps the value of a step run here; records its error.
fn attempt<T>(errors: &mut Vec<StepError>, result: Result<T, StepError>) -> Option<T> {
    result.map_err(|e| errors.push(e)).ok()
}

/// Errors unless `grid` (of `what`) is the closed image's grid, on which every closed-state
/// volume of a case lies.
fn check_grid(closed: &vt_volume::GrayVolume, grid: &vt_volume::Geometry, what: &str) -> Result<(), GraphError> {
    if grid != closed.geometry() {
        return Err(GraphError::Inconsistent(format!(
            "{what} (grid {:?}) is not on the closed image's grid {:?}",
            grid.dims,
            closed.geometry().dims
        )));
    }
    Ok(())
}

/// `timings_s` from the steps' outcomes (skipped steps took no time), the evaluation and
/// truth measured here, and `total` (their sum); `write_outputs` adds `outputs`.
fn timings(outcomes: &[&StepOutcome], here: Timings) -> BTreeMap<String, f64> {
    let mut out = here.0;
    for o in outcomes.iter().filter(|o| !is_skipped(o)) {
        *out.entry(o.step.clone()).or_insert(0.0) += o.duration_s;
    }
    let total = out.values().sum();
    out.insert("total".into(), total);
    out
}

/// Steps 10 and 12, the report and the outputs (written to `out_dir`, the same files as
/// `write_outputs` after `run_case`).
#[allow(clippy::too_many_arguments)]
pub fn report(
    ctx: &StepContext,
    inputs: &CaseInputMessages,
    direct: &DirectRegistration,
    medial: &MedialModel,
    fe: &FeClosure,
    tracking: &TrackingResult,
    strain: &StrainResult,
    out_dir: &Path,
) -> Result<vt_msgs::CaseReport, GraphError> {
    let meta = ctx.case_meta(&inputs.info)?;
    let open_segmentation = label_from_msg(&inputs.open_segmentation)?;
    let closed = gray_from_msg(&inputs.closed)?;
    let manual = inputs.closed_segmentation.as_ref().map(label_from_msg).transpose()?;
    if manual.is_some() != meta.has_closed_segmentation {
        return Err(GraphError::Inconsistent(format!(
            "CaseInfo says has_closed_segmentation = {}, but {} closed segmentation was given",
            meta.has_closed_segmentation,
            if manual.is_some() { "a" } else { "no" }
        )));
    }
    if !direct.outcome.ok {
        return Err(GraphError::Inconsistent(format!("the direct registration failed: {}", direct.outcome.error)));
    }
    let direct_result = DirectResult {
        registration: registration_from_msg(&direct.registration)
            .map_err(|e| e.within::<DirectRegistration>("registration"))?,
        segmentation: label_from_msg(&direct.segmentation)
            .map_err(|e| e.within::<DirectRegistration>("segmentation"))?,
    };
    let mut errors = Vec::new();
    let mut medial_value = value(&mut errors, &medial.outcome, || medial_from_msg(medial))?;
    let fe_summary = (fe.has_summary && !is_skipped(&fe.outcome)).then(|| fe_summary_from_msg(&fe.summary));
    let mut fe_value = value(&mut errors, &fe.outcome, || fe_from_msg(fe))?;
    let mut tracking_value = value(&mut errors, &tracking.outcome, || tracking_from_msg(tracking))?;
    let strain_value = value(&mut errors, &strain.outcome, || strain_from_msg(strain))?;
    if let Some(open) = &medial_value {
        if let Some(f) = &fe_value {
            same_topology(&open.mesh, &f.frames[0].mesh, "the FE frames")?;
        }
        if let Some(t) = &tracking_value {
            same_topology(&open.mesh, &t.tracked, "the tracked mesh")?;
        }
    }
    check_grid(&closed, direct_result.segmentation.geometry(), "the direct segmentation")?;
    if let Some(t) = &tracking_value {
        check_grid(&closed, t.proposed.geometry(), "the proposed segmentation")?;
        check_grid(&closed, t.synthetic.geometry(), "the synthetic closed image")?;
    }
    if let Some(s) = &strain_value {
        let attached = attach_strain(s, medial_value.as_mut(), fe_value.as_mut(), tracking_value.as_mut());
        attempt(&mut errors, attached);
    }
    let mut here = Timings::default();
    let evaluation = match &manual {
        None => Evaluation::default(),
        Some(manual) => {
            let evaluation_inputs = EvaluationInputs {
                manual,
                closed_grid: closed.geometry(),
                open_segmentation: &open_segmentation,
                labels: &meta.labels,
            };
            let result = step_evaluation(
                &evaluation_inputs,
                &direct_result,
                tracking_value.as_ref(),
                ctx.params,
                &mut here,
                ctx.observer,
            );
            attempt(&mut errors, result).unwrap_or_default()
        }
    };
    let results = match (&medial_value, &fe_value, &tracking_value, &strain_value) {
        (Some(medial), Some(fe), Some(tracking), Some(strain)) => Some(Results { medial, fe, tracking, strain }),
        _ => None,
    };
    let truth = step_truth(&meta.case_dir, results, &meta.labels, &mut here, ctx.observer);
    let truth = attempt(&mut errors, truth).flatten();
    let mut report = assemble_report(ReportParts {
        case_id: &meta.case_id,
        group: &meta.group,
        modality: &meta.modality,
        parameters_hash: ctx.params.hash()?,
        evaluation,
        strain: strain_value.as_ref(),
        fe: fe_summary,
        truth,
        errors,
    });
    report.timings_s =
        timings(&[&direct.outcome, &medial.outcome, &fe.outcome, &tracking.outcome, &strain.outcome], here);
    let mut outcome = CaseOutcome {
        report,
        params: ctx.params.clone(),
        direct: direct_result,
        medial: medial_value,
        fe: fe_value,
        tracking: tracking_value,
        strain: strain_value,
        direct_scores: evaluation.direct_scores,
        closed_frame: Some(ClosedFrame { image: closed, manual }),
    };
    vt_pipeline::write_outputs(&mut outcome, out_dir)?;
    let message = report_to_msg(&outcome.report, &out_dir.to_string_lossy())?;
    let mut headers: Vec<&CaseHeader> =
        vec![&inputs.info.header, &inputs.open_segmentation.header, &inputs.closed.header];
    headers.extend(inputs.closed_segmentation.as_ref().map(|s| &s.header));
    headers.extend([&direct.header, &medial.header, &fe.header, &tracking.header, &strain.header]);
    ctx.finish(message, &headers)
}
