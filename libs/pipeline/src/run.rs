//! One case end to end (DESIGN §1 steps 1–12): the step functions of `steps.rs` in order,
//! timed, each in its own observer stage. Bad input (unreadable files, a segmentation outside its image) fails
//! the case; a later step that fails (medial surface, FE, tracking, strain, truth) is
//! recorded in `report.errors` and the direct result is still produced.

use std::collections::BTreeMap;
use std::time::Instant;

use nalgebra::Point3;
use vt_case::Case;
use vt_medial::MedialSurface;
use vt_observe::Observer;
use vt_report::{CaseReport, SegmentationScores, StepError};
use vt_volume::{GrayVolume, LabelVolume};

use crate::steps::{
    assemble_report, attach_strain, step_direct, step_evaluation, step_fe, step_medial, step_strain, step_tracking,
    step_truth, Evaluation, EvaluationInputs, ReportParts, Results,
};
use crate::tracking::{Tracking, TrackingInputs};
use crate::{DirectResult, FeClosure, PipelineError, PipelineParams, StrainResult, Timings};

/// The inputs of a case, read from its files.
#[derive(Debug, Clone)]
pub struct CaseInputs {
    pub open: GrayVolume,
    pub closed: GrayVolume,
    pub open_segmentation: LabelVolume,
    pub closed_segmentation: Option<LabelVolume>,
    /// Leaflet name → label (the manifest's `leaflet_labels`).
    pub labels: BTreeMap<String, u16>,
    pub thickness_mm: f64,
    pub pressure_mmhg: f64,
}

/// Everything a run made: the report and every artefact.
#[derive(Debug, Clone)]
pub struct CaseOutcome {
    pub report: CaseReport,
    pub params: PipelineParams,
    pub direct: DirectResult,
    /// The open mid-surface (with the strain arrays once strain is computed) and valve axis.
    pub medial: Option<MedialSurface>,
    /// The kept FE frames (with the strain arrays).
    pub fe: Option<FeClosure>,
    pub tracking: Option<Tracking>,
    pub strain: Option<StrainResult>,
    /// The direct segmentation's scores, also when the tracking failed (then the report has
    /// no `segmentation` section, which needs both).
    pub direct_scores: Option<SegmentationScores>,
    /// The real closed frame and its manual segmentation, kept for the figures (set by
    /// [`run_case`], which owns the inputs; `None` from [`run_inputs`]).
    pub closed_frame: Option<ClosedFrame>,
}

/// The closed image and, when given, its manual segmentation.
#[derive(Debug, Clone)]
pub struct ClosedFrame {
    pub image: GrayVolume,
    pub manual: Option<LabelVolume>,
}

/// Reads the case's images and segmentations and checks that the open segmentation
/// lies in the open image.
pub fn read_inputs(case: &Case, params: &PipelineParams) -> Result<CaseInputs, PipelineError> {
    let labels = case.manifest.leaflet_labels.clone();
    if labels.is_empty() {
        return Err(PipelineError::NoLeafletLabels { manifest: case.manifest_path.clone() });
    }
    let open = case.read_open_image()?;
    let closed = case.read_closed_image()?;
    let open_segmentation = case.read_open_segmentation()?;
    let closed_segmentation = case.read_closed_segmentation()?;
    check_overlap(case, &open, &open_segmentation, &labels)?;
    Ok(CaseInputs {
        open,
        closed,
        open_segmentation,
        closed_segmentation,
        labels,
        thickness_mm: params.fe.thickness_mm.unwrap_or_else(|| vt_case::effective_thickness_mm(&case.manifest)),
        pressure_mmhg: params.fe.pressure_mmhg.unwrap_or_else(|| vt_case::effective_pressure_mmhg(&case.manifest)),
    })
}

/// Errors unless some leaflet voxel of the segmentation lies inside the open image.
fn check_overlap(
    case: &Case,
    image: &GrayVolume,
    seg: &LabelVolume,
    labels: &BTreeMap<String, u16>,
) -> Result<(), PipelineError> {
    let mut values: Vec<u16> = labels.values().copied().collect();
    values.sort_unstable();
    let (sg, ig) = (seg.geometry(), image.geometry());
    let inside = |p: &Point3<f64>| (0..3).all(|a| p[a] > -0.5 && p[a] < ig.dims[a] as f64 - 0.5);
    let (mut lo, mut hi) = ([usize::MAX; 3], [0usize; 3]);
    let mut any = false;
    for (n, v) in seg.data().iter().enumerate() {
        if !values.contains(v) {
            continue;
        }
        any = true;
        let ijk = sg.ijk(n);
        let world = sg.voxel_to_world(&Point3::new(ijk[0] as f64, ijk[1] as f64, ijk[2] as f64));
        if inside(&ig.world_to_voxel(&world)) {
            return Ok(());
        }
        for a in 0..3 {
            lo[a] = lo[a].min(ijk[a]);
            hi[a] = hi[a].max(ijk[a]);
        }
    }
    if !any {
        return Err(PipelineError::EmptySegmentation {
            manifest: case.manifest_path.clone(),
            segmentation: case.open_segmentation(),
            labels: values,
        });
    }
    let world_box = |g: &vt_volume::Geometry, lo: [usize; 3], hi: [usize; 3]| {
        let a = g.voxel_to_world(&Point3::new(lo[0] as f64, lo[1] as f64, lo[2] as f64));
        let b = g.voxel_to_world(&Point3::new(hi[0] as f64, hi[1] as f64, hi[2] as f64));
        let (l, h) = (a.inf(&b), a.sup(&b));
        format!("({:.1}, {:.1}, {:.1})–({:.1}, {:.1}, {:.1}) mm", l.x, l.y, l.z, h.x, h.y, h.z)
    };
    let last = ig.dims.map(|d| d.saturating_sub(1));
    Err(PipelineError::SegmentationOutsideImage {
        manifest: case.manifest_path.clone(),
        segmentation: case.open_segmentation(),
        image: case.open_image().path,
        segmentation_box: world_box(sg, lo, hi),
        image_box: world_box(ig, [0; 3], last),
    })
}

/// Keeps the value of a step that worked; records the error of one that did not.
fn attempt<T>(errors: &mut Vec<StepError>, result: Result<T, StepError>) -> Option<T> {
    match result {
        Ok(v) => Some(v),
        Err(e) => {
            errors.push(e);
            None
        }
    }
}

/// Runs the whole pipeline on a case.
pub fn run_case(case: &Case, params: &PipelineParams, observer: &dyn Observer) -> Result<CaseOutcome, PipelineError> {
    params.validate()?;
    let start = Instant::now();
    let mut timings = Timings::default();
    let inputs = timings.step("inputs", "reading the case", observer, || read_inputs(case, params))?;
    let mut outcome = run_inputs(case, &inputs, params, &mut timings, observer)?;
    let results = match (&outcome.medial, &outcome.fe, &outcome.tracking, &outcome.strain) {
        (Some(medial), Some(fe), Some(tracking), Some(strain)) => Some(Results { medial, fe, tracking, strain }),
        _ => None,
    };
    let truth = step_truth(&case.dir, results, &inputs.labels, &mut timings, observer);
    outcome.report.truth = attempt(&mut outcome.report.errors, truth).flatten();
    timings.0.insert("total".into(), start.elapsed().as_secs_f64());
    outcome.report.timings_s = timings.0;
    outcome.closed_frame = Some(ClosedFrame { image: inputs.closed, manual: inputs.closed_segmentation });
    Ok(outcome)
}

/// Label → leaflet name.
pub fn label_names(labels: &BTreeMap<String, u16>) -> BTreeMap<u16, String> {
    labels.iter().map(|(name, &label)| (label, name.clone())).collect()
}

/// Steps 1–11 on inputs already read (timings added to `timings`).
pub fn run_inputs(
    case: &Case,
    inputs: &CaseInputs,
    params: &PipelineParams,
    timings: &mut Timings,
    observer: &dyn Observer,
) -> Result<CaseOutcome, PipelineError> {
    let mut errors = Vec::new();
    let direct = step_direct(&inputs.open, &inputs.closed, &inputs.open_segmentation, params, timings, observer)?;
    let surface = case.medial_surface();
    let medial = step_medial(
        &inputs.open_segmentation,
        &inputs.labels,
        inputs.thickness_mm,
        surface.as_deref(),
        params,
        timings,
        observer,
    );
    let mut medial = attempt(&mut errors, medial);
    let mut fe_summary = None;
    let mut fe = medial.as_ref().and_then(|m| {
        let step =
            step_fe(m, &direct.registration, inputs.thickness_mm, inputs.pressure_mmhg, params, timings, observer);
        fe_summary = step.summary;
        attempt(&mut errors, step.closure)
    });
    let mut tracking = match (&medial, &fe) {
        (Some(m), Some(f)) => {
            let tracking_inputs = TrackingInputs {
                open: &inputs.open,
                closed: &inputs.closed,
                open_segmentation: &inputs.open_segmentation,
                open_mesh: &m.mesh,
                thickness_mm: inputs.thickness_mm,
            };
            attempt(&mut errors, step_tracking(&tracking_inputs, f, &inputs.labels, params, timings, observer))
        }
        _ => None,
    };
    let strain = match (&medial, &fe, &tracking) {
        (Some(m), Some(f), Some(t)) => attempt(&mut errors, step_strain(m, f, t, &inputs.labels, timings, observer)),
        _ => None,
    };
    if let Some(s) = &strain {
        attempt(&mut errors, attach_strain(s, medial.as_mut(), fe.as_mut(), tracking.as_mut()));
    }
    let evaluation = match &inputs.closed_segmentation {
        None => Evaluation::default(),
        Some(manual) => {
            let evaluation_inputs = EvaluationInputs {
                manual,
                closed_grid: inputs.closed.geometry(),
                open_segmentation: &inputs.open_segmentation,
                labels: &inputs.labels,
            };
            let result = step_evaluation(&evaluation_inputs, &direct, tracking.as_ref(), params, timings, observer);
            attempt(&mut errors, result).unwrap_or_default()
        }
    };
    let report = assemble_report(ReportParts {
        case_id: &case.manifest.case_id,
        group: case.manifest.group.as_str(),
        modality: case.manifest.modality.as_str(),
        parameters_hash: params.hash()?,
        evaluation,
        strain: strain.as_ref(),
        fe: fe_summary,
        truth: None,
        errors,
    });
    Ok(CaseOutcome {
        report,
        params: params.clone(),
        direct,
        medial,
        fe,
        tracking,
        strain,
        direct_scores: evaluation.direct_scores,
        closed_frame: None,
    })
}
