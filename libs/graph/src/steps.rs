//! One function per node step: messages in, message out. Each runs the vt-pipeline step
//! function `run_case` runs, so the graph's values are the library's bit for bit; each
//! message gets its header (case, run, stamp, frame "ras", provenance with the input
//! messages' content hashes) and is sealed. A step that fails gives its message with
//! `outcome.ok = false` and the error; one whose inputs failed gives a skipped outcome.
//! Only what `run_case` treats as fatal (an unreadable case, a failed direct registration)
//! and malformed or mismatched messages are a [`GraphError`].

use std::path::Path;

use vt_case::Case;
use vt_mesh::TriMesh;
use vt_msgs::{CaseInfo, DirectRegistration, FeClosure, MedialModel, StrainResult, TrackingResult};
use vt_msgs::{TriangleMesh, Volume};
use vt_observe::Silent;
use vt_pipeline::{PipelineParams, Timings, TrackingInputs};

use crate::context::{outcome, skipped, StepContext};
use crate::convergence::ConvergenceWatch;
use crate::convert::*;
use crate::GraphError;

/// The step name in the direct registration's outcome (the report's timing key).
pub const DIRECT_STEP: &str = "direct_registration";

/// What ingest publishes for a case.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseInputMessages {
    pub info: CaseInfo,
    pub open: Volume,
    pub closed: Volume,
    pub open_segmentation: Volume,
    pub closed_segmentation: Option<Volume>,
    pub imported_surface: Option<TriangleMesh>,
}

fn total(t: &Timings) -> f64 {
    t.0.values().sum()
}

/// Reads a case (as `run_case` does: parameters validated, inputs read and checked) into
/// messages. `params` are the run's; their canonical JSON travels in the CaseInfo.
pub fn ingest(
    case: &Case,
    params: &PipelineParams,
    out_dir: &Path,
    run_id: &str,
    node: &str,
) -> Result<CaseInputMessages, GraphError> {
    params.validate()?;
    let inputs = vt_pipeline::read_inputs(case, params)?;
    let imported = case
        .medial_surface()
        .map(|path| vt_mesh::read_mesh(&path).map_err(|e| GraphError::ImportedSurface { path, message: e.to_string() }))
        .transpose()?;
    let m = &case.manifest;
    let ctx = StepContext { case_id: &m.case_id, run_id, node, params, observer: &Silent };
    let info = CaseInfo {
        header: Default::default(),
        case_dir: case.dir.to_string_lossy().into_owned(),
        out_dir: out_dir.to_string_lossy().into_owned(),
        group: m.group.as_str().to_string(),
        modality: m.modality.as_str().to_string(),
        leaflet_names: inputs.labels.keys().cloned().collect(),
        leaflet_labels: inputs.labels.values().copied().collect(),
        thickness_mm: inputs.thickness_mm,
        pressure_mmhg: inputs.pressure_mmhg,
        parameters_json: params.canonical_json()?,
        has_closed_segmentation: inputs.closed_segmentation.is_some(),
        has_imported_surface: imported.is_some(),
    };
    Ok(CaseInputMessages {
        info: ctx.finish(info, &[])?,
        open: ctx.finish(gray_to_msg(&inputs.open, "open_frame")?, &[])?,
        closed: ctx.finish(gray_to_msg(&inputs.closed, "closed_frame")?, &[])?,
        open_segmentation: ctx.finish(label_to_msg(&inputs.open_segmentation, "open_segmentation")?, &[])?,
        closed_segmentation: inputs
            .closed_segmentation
            .map(|s| ctx.finish(label_to_msg(&s, "closed_segmentation")?, &[]))
            .transpose()?,
        imported_surface: imported.map(|s| ctx.finish(mesh_to_msg(&s, "imported_surface")?, &[])).transpose()?,
    })
}

/// Step 1: the direct registration open → closed and the direct segmentation (its failure
/// fails the case, as in `run_case`).
pub fn direct(
    ctx: &StepContext,
    info: &CaseInfo,
    open: &Volume,
    closed: &Volume,
    open_segmentation: &Volume,
) -> Result<DirectRegistration, GraphError> {
    ctx.case_meta(info)?;
    let (open_image, closed_image) = (gray_from_msg(open)?, gray_from_msg(closed)?);
    let seg = label_from_msg(open_segmentation)?;
    let mut t = Timings::default();
    let watch = ConvergenceWatch::new(ctx.observer);
    let d = vt_pipeline::step_direct(&open_image, &closed_image, &seg, ctx.params, &mut t, &watch)?;
    let message = DirectRegistration {
        header: Default::default(),
        outcome: outcome::<()>(DIRECT_STEP, &Ok(()), total(&t), watch.into_series()),
        registration: registration_to_msg(&d.registration, "direct")?,
        segmentation: label_to_msg(&d.segmentation, "direct_segmentation")?,
    };
    ctx.finish(message, &[&info.header, &open.header, &closed.header, &open_segmentation.header])
}

/// Step 2: the tagged open mid-surface, extracted, or imported from `imported` (the case's
/// surface, read by ingest).
pub fn medial(
    ctx: &StepContext,
    info: &CaseInfo,
    open_segmentation: &Volume,
    imported: Option<&TriangleMesh>,
) -> Result<MedialModel, GraphError> {
    let meta = ctx.case_meta(info)?;
    if meta.has_imported_surface != imported.is_some() {
        return Err(GraphError::Inconsistent(format!(
            "CaseInfo says has_imported_surface = {}, but {} surface was given",
            meta.has_imported_surface,
            if imported.is_some() { "a" } else { "no" }
        )));
    }
    let seg = label_from_msg(open_segmentation)?;
    // The importer reads a file: the surface goes through a temporary VTK file, whose
    // write → read is bit-exact.
    let dir = match imported {
        Some(_) => {
            Some(tempfile::tempdir().map_err(|e| GraphError::Inconsistent(format!("temporary directory: {e}")))?)
        }
        None => None,
    };
    let surface = match (imported, &dir) {
        (Some(m), Some(dir)) => {
            let path = dir.path().join("imported_surface.vtk");
            vt_mesh::write_mesh_auto(&path, &mesh_from_msg(m)?)
                .map_err(|e| GraphError::ImportedSurface { path: path.clone(), message: e.to_string() })?;
            Some(path)
        }
        _ => None,
    };
    let mut t = Timings::default();
    let watch = ConvergenceWatch::new(ctx.observer);
    let result =
        vt_pipeline::step_medial(&seg, &meta.labels, meta.thickness_mm, surface.as_deref(), ctx.params, &mut t, &watch);
    let mut message = match &result {
        Ok(m) => medial_to_msg(m)?,
        Err(_) => MedialModel::default(),
    };
    message.outcome = outcome("medial", &result, total(&t), watch.into_series());
    let mut inputs = vec![&info.header, &open_segmentation.header];
    inputs.extend(imported.map(|m| &m.header));
    ctx.finish(message, &inputs)
}

/// Steps 3–4: the annulus motion through the direct registration and the FE closure (the
/// summary also when the solver failed).
pub fn fe(
    ctx: &StepContext,
    info: &CaseInfo,
    medial: &MedialModel,
    direct: &DirectRegistration,
) -> Result<FeClosure, GraphError> {
    let meta = ctx.case_meta(info)?;
    let inputs = [&info.header, &medial.header, &direct.header];
    if let Some(o) = skipped("fe", &[&medial.outcome, &direct.outcome]) {
        return ctx.finish(FeClosure { outcome: o, ..Default::default() }, &inputs);
    }
    let surface = medial_from_msg(medial)?;
    let registration =
        registration_from_msg(&direct.registration).map_err(|e| e.within::<DirectRegistration>("registration"))?;
    let mut t = Timings::default();
    let watch = ConvergenceWatch::new(ctx.observer);
    let step = vt_pipeline::step_fe(
        &surface,
        &registration,
        meta.thickness_mm,
        meta.pressure_mmhg,
        ctx.params,
        &mut t,
        &watch,
    );
    let mut message = match &step.closure {
        Ok(closure) => fe_to_msg(closure)?,
        Err(_) => FeClosure::default(),
    };
    if let Some(summary) = &step.summary {
        message.summary = fe_summary_to_msg(summary)?;
        message.has_summary = true;
    }
    message.outcome = outcome("fe", &step.closure, total(&t), watch.into_series());
    ctx.finish(message, &inputs)
}

/// Errors unless `mesh` (named `what`) has the open mesh's vertex count and triangles.
pub(crate) fn same_topology(open: &TriMesh, mesh: &TriMesh, what: &str) -> Result<(), GraphError> {
    if mesh.vertices.len() != open.vertices.len() || mesh.triangles != open.triangles {
        return Err(GraphError::Inconsistent(format!(
            "{what} ({} vertices, {} triangles) is not a configuration of the open medial mesh ({} vertices, {} \
             triangles)",
            mesh.vertices.len(),
            mesh.triangles.len(),
            open.vertices.len(),
            open.triangles.len()
        )));
    }
    Ok(())
}

/// Steps 5–9: the FE prior, the synthetic image, φ3, the proposed segmentation and the
/// tracked closed mesh, checked for plausibility.
#[allow(clippy::too_many_arguments)]
pub fn tracking(
    ctx: &StepContext,
    info: &CaseInfo,
    open: &Volume,
    closed: &Volume,
    open_segmentation: &Volume,
    medial: &MedialModel,
    fe: &FeClosure,
) -> Result<TrackingResult, GraphError> {
    let meta = ctx.case_meta(info)?;
    let inputs = [&info.header, &open.header, &closed.header, &open_segmentation.header, &medial.header, &fe.header];
    if let Some(o) = skipped("tracking", &[&medial.outcome, &fe.outcome]) {
        return ctx.finish(TrackingResult { outcome: o, ..Default::default() }, &inputs);
    }
    let (open_image, closed_image) = (gray_from_msg(open)?, gray_from_msg(closed)?);
    let seg = label_from_msg(open_segmentation)?;
    let surface = medial_from_msg(medial)?;
    let closure = fe_from_msg(fe)?;
    same_topology(&surface.mesh, &closure.frames[0].mesh, "the FE frames")?;
    let tracking_inputs = TrackingInputs {
        open: &open_image,
        closed: &closed_image,
        open_segmentation: &seg,
        open_mesh: &surface.mesh,
        thickness_mm: meta.thickness_mm,
    };
    let mut t = Timings::default();
    let watch = ConvergenceWatch::new(ctx.observer);
    let result = vt_pipeline::step_tracking(&tracking_inputs, &closure, &meta.labels, ctx.params, &mut t, &watch);
    let mut message = match &result {
        Ok(tracking) => tracking_to_msg(tracking)?,
        Err(_) => TrackingResult::default(),
    };
    message.outcome = outcome("tracking", &result, total(&t), watch.into_series());
    ctx.finish(message, &inputs)
}

/// Step 11: exact and paper strain of the tracked mesh, per triangle and per leaflet.
pub fn strain(
    ctx: &StepContext,
    info: &CaseInfo,
    medial: &MedialModel,
    fe: &FeClosure,
    tracking: &TrackingResult,
) -> Result<StrainResult, GraphError> {
    let meta = ctx.case_meta(info)?;
    let inputs = [&info.header, &medial.header, &fe.header, &tracking.header];
    if let Some(o) = skipped("strain", &[&medial.outcome, &fe.outcome, &tracking.outcome]) {
        return ctx.finish(StrainResult { outcome: o, ..Default::default() }, &inputs);
    }
    let surface = medial_from_msg(medial)?;
    let closure = fe_from_msg(fe)?;
    let tracked = tracking_from_msg(tracking)?;
    same_topology(&surface.mesh, &closure.frames[0].mesh, "the FE frames")?;
    same_topology(&surface.mesh, &tracked.tracked, "the tracked mesh")?;
    let mut t = Timings::default();
    let watch = ConvergenceWatch::new(ctx.observer);
    let result = vt_pipeline::step_strain(&surface, &closure, &tracked, &meta.labels, &mut t, &watch);
    let mut message = match &result {
        Ok(s) => strain_to_msg(s),
        Err(_) => StrainResult::default(),
    };
    message.outcome = outcome("strain", &result, total(&t), watch.into_series());
    ctx.finish(message, &inputs)
}
