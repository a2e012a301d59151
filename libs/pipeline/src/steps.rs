//! The steps of one case as [`run_inputs`](crate::run_inputs) chains them, each timed in its
//! own observer stage, each returning its value or the [`StepError`] the report records
//! (same step names, same messages). Values in, values out: vt-graph runs the same
//! functions between messages, so the node graph and the library give the same report.
//!
//! Only [`step_direct`] fails the case; every later step's failure is a `StepError` and the
//! steps that need its value are skipped.

use std::collections::BTreeMap;
use std::path::Path;

use vt_medial::MedialSurface;
use vt_mesh::TriMesh;
use vt_observe::Observer;
use vt_report::{CaseReport, FeSummary, SegmentationEvaluation, SegmentationScores, StepError, TruthComparison};
use vt_volume::{Geometry, GrayVolume, LabelVolume};

use crate::evaluation::{compare_with_truth, evaluate_segmentations, read_truth, segmentation_scores};
use crate::medial_step::{annulus_targets, medial_surface, smooth_along_annulus};
use crate::strain_step::attach_strain_arrays;
use crate::tracking::{track, Tracking, TrackingInputs};
use crate::{
    direct_registration, fe_closure, label_names, propagate_labels, strain, DirectResult, FeClosure, PipelineError,
    PipelineParams, Registration, StrainResult, Timings,
};

/// The report's record of a failed step.
pub fn step_error(step: &str, error: PipelineError) -> StepError {
    StepError { step: step.to_string(), message: error.to_string() }
}

/// Step 1 (timed as `direct_registration`): its failure fails the case.
pub fn step_direct(
    open: &GrayVolume,
    closed: &GrayVolume,
    open_segmentation: &LabelVolume,
    params: &PipelineParams,
    timings: &mut Timings,
    observer: &dyn Observer,
) -> Result<DirectResult, PipelineError> {
    timings.step("direct_registration", "direct registration", observer, || {
        direct_registration(open, closed, open_segmentation, &params.direct, params.label_sigma_vox, observer)
    })
}

/// Step 2 (`medial`): the tagged open mid-surface of the leaflets `labels` (name → label),
/// extracted, or imported from `surface`.
pub fn step_medial(
    open_segmentation: &LabelVolume,
    labels: &BTreeMap<String, u16>,
    thickness_mm: f64,
    surface: Option<&Path>,
    params: &PipelineParams,
    timings: &mut Timings,
    observer: &dyn Observer,
) -> Result<MedialSurface, StepError> {
    let values: Vec<u16> = labels.values().copied().collect();
    timings
        .step("medial", "medial surface", observer, || {
            medial_surface(open_segmentation, &values, thickness_mm, surface, &params.medial, observer)
        })
        .map_err(|e| step_error("medial", e))
}

/// What steps 3–4 gave: the closure, and the solver's summary (also when it failed).
#[derive(Debug, Clone)]
pub struct FeStep {
    pub closure: Result<FeClosure, StepError>,
    pub summary: Option<FeSummary>,
}

/// Steps 3–4 (`annulus`, `fe`): the annulus motion through the direct registration, then
/// the FE closure. The error's step is `annulus` or `fe`.
pub fn step_fe(
    medial: &MedialSurface,
    direct: &Registration,
    thickness_mm: f64,
    pressure_mmhg: f64,
    params: &PipelineParams,
    timings: &mut Timings,
    observer: &dyn Observer,
) -> FeStep {
    let targets = timings.step("annulus", "annulus motion", observer, || {
        let raw = annulus_targets(&medial.mesh, direct)?;
        smooth_along_annulus(&medial.mesh, &raw, params.fe.annulus_smoothing_iterations)
    });
    let targets = match targets {
        Ok(t) => t,
        Err(e) => return FeStep { closure: Err(step_error("annulus", e)), summary: None },
    };
    let result = timings.step("fe", "FE closure", observer, || {
        fe_closure(&medial.mesh, &targets, thickness_mm, pressure_mmhg, &params.fe, observer)
    });
    match result {
        Ok(fe) => FeStep { summary: Some(fe.summary), closure: Ok(fe) },
        Err(e) => {
            let summary = match &e {
                PipelineError::Fe { summary, .. } => *summary,
                _ => None,
            };
            FeStep { closure: Err(step_error("fe", e)), summary }
        }
    }
}

/// Steps 5–9 (`fe_prior`, `synthetic_registration`, `propagation`; errors as `tracking`),
/// then the plausibility check of the result.
pub fn step_tracking(
    inputs: &TrackingInputs,
    fe: &FeClosure,
    labels: &BTreeMap<String, u16>,
    params: &PipelineParams,
    timings: &mut Timings,
    observer: &dyn Observer,
) -> Result<Tracking, StepError> {
    track(inputs, fe, params, timings, observer)
        .and_then(|t| check_tracking(&t, inputs.open_mesh, labels).map(|()| t))
        .map_err(|e| step_error("tracking", e))
}

/// Step 11 (`strain`): exact and paper strain of the tracked mesh against the open one.
pub fn step_strain(
    medial: &MedialSurface,
    fe: &FeClosure,
    tracking: &Tracking,
    labels: &BTreeMap<String, u16>,
    timings: &mut Timings,
    observer: &dyn Observer,
) -> Result<StrainResult, StepError> {
    let names = label_names(labels);
    timings
        .step("strain", "strain", observer, || strain(&medial.mesh, fe.last(), &tracking.tracked, &medial.axis, &names))
        .map_err(|e| step_error("strain", e))
}

/// The strain arrays on the open mesh, every kept FE frame and the tracked mesh (an error
/// is recorded as `strain`; the strain itself stays in the report).
pub fn attach_strain(
    strain: &StrainResult,
    medial: Option<&mut MedialSurface>,
    fe: Option<&mut FeClosure>,
    tracking: Option<&mut Tracking>,
) -> Result<(), StepError> {
    let attach = || -> Result<(), PipelineError> {
        if let Some(m) = medial {
            attach_strain_arrays(&mut m.mesh, strain)?;
        }
        if let Some(f) = fe {
            for frame in &mut f.frames {
                attach_strain_arrays(&mut frame.mesh, strain)?;
            }
        }
        if let Some(t) = tracking {
            attach_strain_arrays(&mut t.tracked, strain)?;
        }
        Ok(())
    };
    attach().map_err(|e| step_error("strain", e))
}

/// What the evaluation needs besides the results: the manual closed segmentation, the
/// closed image's grid, the open segmentation (re-propagated when the grids differ).
#[derive(Debug, Clone, Copy)]
pub struct EvaluationInputs<'a> {
    pub manual: &'a LabelVolume,
    pub closed_grid: &'a Geometry,
    pub open_segmentation: &'a LabelVolume,
    pub labels: &'a BTreeMap<String, u16>,
}

/// The segmentation scores of a case: both when the tracking ran, else the direct one only.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Evaluation {
    pub segmentation: Option<SegmentationEvaluation>,
    pub direct_scores: Option<SegmentationScores>,
}

/// Step 10 (`evaluation`): direct (and, when the tracking ran, proposed) against the manual
/// closed segmentation, on the manual segmentation's grid.
pub fn step_evaluation(
    inputs: &EvaluationInputs,
    direct: &DirectResult,
    tracking: Option<&Tracking>,
    params: &PipelineParams,
    timings: &mut Timings,
    observer: &dyn Observer,
) -> Result<Evaluation, StepError> {
    timings
        .step("evaluation", "evaluation", observer, || evaluate(inputs, direct, tracking, params))
        .map_err(|e| step_error("evaluation", e))
}

/// The results the truth comparison needs.
#[derive(Debug, Clone, Copy)]
pub struct Results<'a> {
    pub medial: &'a MedialSurface,
    pub fe: &'a FeClosure,
    pub tracking: &'a Tracking,
    pub strain: &'a StrainResult,
}

/// Step 12 (`truth`): reads `case_dir/truth/` (absent: `None`) and, when every result is
/// there, compares them with it.
pub fn step_truth(
    case_dir: &Path,
    results: Option<Results>,
    labels: &BTreeMap<String, u16>,
    timings: &mut Timings,
    observer: &dyn Observer,
) -> Result<Option<TruthComparison>, StepError> {
    let Some(truth) = read_truth(case_dir).map_err(|e| step_error("truth", e))? else { return Ok(None) };
    let Some(r) = results else { return Ok(None) };
    let names = label_names(labels);
    timings
        .step("truth", "truth comparison", observer, || {
            compare_with_truth(&truth, &r.medial.mesh, r.fe.last(), &r.tracking.tracked, r.strain, &names)
        })
        .map(Some)
        .map_err(|e| step_error("truth", e))
}

/// The report's parts besides the timings.
#[derive(Debug, Clone)]
pub struct ReportParts<'a> {
    pub case_id: &'a str,
    pub group: &'a str,
    pub modality: &'a str,
    pub parameters_hash: String,
    pub evaluation: Evaluation,
    pub strain: Option<&'a StrainResult>,
    pub fe: Option<FeSummary>,
    pub truth: Option<TruthComparison>,
    pub errors: Vec<StepError>,
}

/// The case report (empty `timings_s`): the direct scores stand alone only when the
/// proposed segmentation could not be evaluated.
pub fn assemble_report(parts: ReportParts) -> CaseReport {
    let Evaluation { segmentation, direct_scores } = parts.evaluation;
    CaseReport {
        case_id: parts.case_id.to_string(),
        group: parts.group.to_string(),
        modality: parts.modality.to_string(),
        valvetrack_version: env!("CARGO_PKG_VERSION").to_string(),
        parameters_hash: parts.parameters_hash,
        direct_segmentation: if segmentation.is_none() { direct_scores } else { None },
        segmentation,
        strain: parts.strain.map(|s| s.report.clone()),
        fe: parts.fe,
        timings_s: BTreeMap::new(),
        truth: parts.truth,
        errors: parts.errors,
    }
}

fn evaluate(
    inputs: &EvaluationInputs,
    direct: &DirectResult,
    tracking: Option<&Tracking>,
    params: &PipelineParams,
) -> Result<Evaluation, PipelineError> {
    let grid = inputs.manual.geometry();
    let same = grid.same_grid(inputs.closed_grid, vt_volume::GRID_TOLERANCE_MM);
    let on_manual_grid =
        |seg: &LabelVolume, chain: Vec<vt_transform::Transform>| -> Result<LabelVolume, PipelineError> {
            if same {
                return Ok(seg.clone());
            }
            let chain = vt_transform::Chain::new(chain).map_err(PipelineError::transform("evaluation"))?;
            Ok(propagate_labels(inputs.open_segmentation, &chain, grid, params.label_sigma_vox))
        };
    let direct_seg = on_manual_grid(&direct.segmentation, direct.registration.pull_back())?;
    match tracking {
        Some(t) => {
            let proposed = on_manual_grid(&t.proposed, t.pull_back())?;
            let evaluation = evaluate_segmentations(inputs.manual, &direct_seg, &proposed, inputs.labels)?;
            Ok(Evaluation { segmentation: Some(evaluation), direct_scores: Some(evaluation.direct) })
        }
        None => Ok(Evaluation {
            segmentation: None,
            direct_scores: Some(segmentation_scores(inputs.manual, &direct_seg, inputs.labels, "evaluation (direct)")?),
        }),
    }
}

/// The tracked surface's median area ratio to the open surface must lie in this range:
/// leaflets stretch by tens of percent on closure, never by factors of four.
const PLAUSIBLE_AREA_RATIO: (f64, f64) = (0.25, 4.0);

/// Rejects a tracking that has collapsed or exploded (a registration that diverged): a
/// leaflet missing from the proposed segmentation, or a tracked mesh whose median triangle
/// area ratio to the open mesh is outside [`PLAUSIBLE_AREA_RATIO`] or not finite. Such a
/// result would give strains of thousands of percent, silently.
fn check_tracking(t: &Tracking, open: &TriMesh, labels: &BTreeMap<String, u16>) -> Result<(), PipelineError> {
    let missing = missing_leaflets(&t.proposed, labels);
    if !missing.is_empty() {
        return Err(PipelineError::ImplausibleTracking(format!(
            "leaflet(s) {} missing from the proposed closed segmentation",
            missing.join(", ")
        )));
    }
    let median = median_area_ratio(open, &t.tracked);
    let (lo, hi) = PLAUSIBLE_AREA_RATIO;
    if !(median >= lo && median <= hi) {
        return Err(PipelineError::ImplausibleTracking(format!(
            "the tracked mesh's median triangle area is {median:.3} × the open one (expected {lo}–{hi})"
        )));
    }
    Ok(())
}

/// Names of the leaflets whose label has no voxel in `segmentation`.
fn missing_leaflets<'a>(segmentation: &LabelVolume, labels: &'a BTreeMap<String, u16>) -> Vec<&'a str> {
    let mut present = vec![false; u16::MAX as usize + 1];
    for &v in segmentation.data() {
        present[v as usize] = true;
    }
    labels.iter().filter(|(_, &l)| !present[l as usize]).map(|(n, _)| n.as_str()).collect()
}

/// Median over triangles of area(moved) / area(reference) (same triangles); NaN when empty.
fn median_area_ratio(reference: &TriMesh, moved: &TriMesh) -> f64 {
    let area = |m: &TriMesh, tri: &[u32; 3]| {
        let [a, b, c] = tri.map(|v| m.vertices[v as usize]);
        0.5 * (b - a).cross(&(c - a)).norm()
    };
    let mut ratios: Vec<f64> = reference.triangles.iter().map(|tri| area(moved, tri) / area(reference, tri)).collect();
    ratios.sort_by(f64::total_cmp);
    ratios.get(ratios.len() / 2).copied().unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;
    use vt_volume::{Geometry, Volume};

    #[test]
    fn plausibility_checks_find_missing_leaflets_and_area_blow_ups() {
        let grid = Geometry::new([4, 1, 1], [1.0; 3], [0.0; 3]).unwrap();
        let seg: LabelVolume = Volume::from_vec(grid, vec![0, 1, 3, 3]).unwrap();
        let labels: BTreeMap<String, u16> = [("L", 1), ("R", 2), ("N", 3)].map(|(n, l)| (n.to_string(), l)).into();
        assert_eq!(missing_leaflets(&seg, &labels), ["R"]);
        let open = TriMesh::new(
            vec![Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0)],
            vec![[0, 1, 2]],
            1,
        )
        .unwrap();
        let mut moved = open.clone();
        moved.vertices[1].x = 3.0; // stretched 3× along x: area ratio 3
        assert!((median_area_ratio(&open, &moved) - 3.0).abs() < 1e-12);
    }
}
