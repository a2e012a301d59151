//! One case end to end (DESIGN §1 steps 1–12): the steps in order, timed, each in its own
//! observer stage. Bad input (unreadable files, a segmentation outside its image) fails
//! the case; a later step that fails (medial surface, FE, tracking, strain, truth) is
//! recorded in `report.errors` and the direct result is still produced.

use std::collections::BTreeMap;
use std::time::Instant;

use nalgebra::Point3;
use vt_case::Case;
use vt_medial::MedialSurface;
use vt_mesh::TriMesh;
use vt_observe::Observer;
use vt_report::{CaseReport, SegmentationScores, StepError};
use vt_volume::{GrayVolume, LabelVolume};

use crate::evaluation::{compare_with_truth, evaluate_segmentations, read_truth, segmentation_scores};
use crate::medial_step::{annulus_targets, medial_surface, smooth_along_annulus};
use crate::strain_step::attach_strain_arrays;
use crate::tracking::{track, Tracking, TrackingInputs};
use crate::{
    direct_registration, fe_closure, propagate_labels, strain, DirectResult, FeClosure, PipelineError, PipelineParams,
    StrainResult, Timings,
};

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

/// Keeps the value of a step that worked; records the error of one that did not.
fn attempt<T>(errors: &mut Vec<StepError>, step: &str, result: Result<T, PipelineError>) -> Option<T> {
    match result {
        Ok(v) => Some(v),
        Err(e) => {
            errors.push(StepError { step: step.to_string(), message: e.to_string() });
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
    let mut errors = std::mem::take(&mut outcome.report.errors);
    let truth = attempt(&mut errors, "truth", read_truth(&case.dir)).flatten();
    if let (Some(truth), Some(medial), Some(fe), Some(tracking), Some(strain)) =
        (&truth, &outcome.medial, &outcome.fe, &outcome.tracking, &outcome.strain)
    {
        let names = label_names(&inputs.labels);
        let result = timings.step("truth", "truth comparison", observer, || {
            compare_with_truth(truth, &medial.mesh, fe.last(), &tracking.tracked, strain, &names)
        });
        outcome.report.truth = attempt(&mut errors, "truth", result);
    }
    outcome.report.errors = errors;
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
    let label_values: Vec<u16> = inputs.labels.values().copied().collect();
    let direct = timings.step("direct_registration", "direct registration", observer, || {
        direct_registration(
            &inputs.open,
            &inputs.closed,
            &inputs.open_segmentation,
            &params.direct,
            params.label_sigma_vox,
            observer,
        )
    })?;
    let surface = case.medial_surface();
    let medial = timings.step("medial", "medial surface", observer, || {
        medial_surface(
            &inputs.open_segmentation,
            &label_values,
            inputs.thickness_mm,
            surface.as_deref(),
            &params.medial,
            observer,
        )
    });
    let mut medial = attempt(&mut errors, "medial", medial);
    let mut fe_summary = None;
    let mut fe = medial.as_ref().and_then(|m| {
        let targets = timings.step("annulus", "annulus motion", observer, || {
            let raw = annulus_targets(&m.mesh, &direct.registration)?;
            smooth_along_annulus(&m.mesh, &raw, params.fe.annulus_smoothing_iterations)
        });
        let targets = attempt(&mut errors, "annulus", targets)?;
        let result = timings.step("fe", "FE closure", observer, || {
            fe_closure(&m.mesh, &targets, inputs.thickness_mm, inputs.pressure_mmhg, &params.fe, observer)
        });
        match result {
            Ok(fe) => {
                fe_summary = Some(fe.summary);
                Some(fe)
            }
            Err(e) => {
                if let PipelineError::Fe { summary, .. } = &e {
                    fe_summary = *summary;
                }
                attempt::<FeClosure>(&mut errors, "fe", Err(e))
            }
        }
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
            let result = track(&tracking_inputs, f, params, timings, observer)
                .and_then(|t| check_tracking(&t, &m.mesh, &inputs.labels).map(|()| t));
            attempt(&mut errors, "tracking", result)
        }
        _ => None,
    };
    let names = label_names(&inputs.labels);
    let strain = match (&medial, &fe, &tracking) {
        (Some(m), Some(f), Some(t)) => {
            let result =
                timings.step("strain", "strain", observer, || strain(&m.mesh, f.last(), &t.tracked, &m.axis, &names));
            attempt(&mut errors, "strain", result)
        }
        _ => None,
    };
    if let Some(s) = &strain {
        let attached = attach_all(s, medial.as_mut(), fe.as_mut(), tracking.as_mut());
        attempt(&mut errors, "strain", attached);
    }
    let (segmentation, direct_scores) = match &inputs.closed_segmentation {
        None => (None, None),
        Some(manual) => {
            let result = timings.step("evaluation", "evaluation", observer, || {
                evaluate(inputs, manual, &direct, tracking.as_ref(), params)
            });
            attempt(&mut errors, "evaluation", result).unwrap_or((None, None))
        }
    };
    let report = CaseReport {
        case_id: case.manifest.case_id.clone(),
        group: case.manifest.group.as_str().to_string(),
        modality: case.manifest.modality.as_str().to_string(),
        valvetrack_version: env!("CARGO_PKG_VERSION").to_string(),
        parameters_hash: params.hash()?,
        direct_segmentation: if segmentation.is_none() { direct_scores } else { None },
        segmentation,
        strain: strain.as_ref().map(|s| s.report.clone()),
        fe: fe_summary,
        timings_s: BTreeMap::new(),
        truth: None,
        errors,
    };
    Ok(CaseOutcome {
        report,
        params: params.clone(),
        direct,
        medial,
        fe,
        tracking,
        strain,
        direct_scores,
        closed_frame: None,
    })
}

/// The strain arrays on the open mesh, every kept FE frame and the tracked mesh.
fn attach_all(
    strain: &StrainResult,
    medial: Option<&mut MedialSurface>,
    fe: Option<&mut FeClosure>,
    tracking: Option<&mut Tracking>,
) -> Result<(), PipelineError> {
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
}

/// Direct (and, when the tracking ran, proposed) against the manual closed segmentation,
/// on the manual segmentation's grid (re-propagated there when it differs from the closed image's).
fn evaluate(
    inputs: &CaseInputs,
    manual: &LabelVolume,
    direct: &DirectResult,
    tracking: Option<&Tracking>,
    params: &PipelineParams,
) -> Result<(Option<vt_report::SegmentationEvaluation>, Option<SegmentationScores>), PipelineError> {
    let grid = manual.geometry();
    let same = grid.same_grid(inputs.closed.geometry(), vt_volume::GRID_TOLERANCE_MM);
    let on_manual_grid =
        |seg: &LabelVolume, chain: Vec<vt_transform::Transform>| -> Result<LabelVolume, PipelineError> {
            if same {
                return Ok(seg.clone());
            }
            let chain = vt_transform::Chain::new(chain).map_err(PipelineError::transform("evaluation"))?;
            Ok(propagate_labels(&inputs.open_segmentation, &chain, grid, params.label_sigma_vox))
        };
    let direct_seg = on_manual_grid(&direct.segmentation, direct.registration.pull_back())?;
    match tracking {
        Some(t) => {
            let proposed = on_manual_grid(&t.proposed, t.pull_back())?;
            let evaluation = evaluate_segmentations(manual, &direct_seg, &proposed, &inputs.labels)?;
            Ok((Some(evaluation), Some(evaluation.direct)))
        }
        None => Ok((None, Some(segmentation_scores(manual, &direct_seg, &inputs.labels, "evaluation (direct)")?))),
    }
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
