//! Single node steps on a small phantom: an imported surface through the medial step gives
//! the library's mesh; malformed or mismatched messages are named errors, never panics.

use vt_case::{Case, Modality};
use vt_graph::{GraphError, StepContext};
use vt_phantom::{Age, CaseSpec, ImageSize, ValveType};
use vt_pipeline::{PipelineParams, Timings};

fn make_case(seed: u64) -> (tempfile::TempDir, Case) {
    let dir = tempfile::tempdir().unwrap();
    let spec =
        CaseSpec { valve: ValveType::Tav, age: Age::Adult, modality: Modality::Tee, seed, size: ImageSize::Small };
    let written = vt_phantom::write_case(&spec, dir.path(), &vt_observe::Silent).unwrap();
    (dir, Case::load(&written.manifest).unwrap().0)
}

fn params() -> PipelineParams {
    let mut p = PipelineParams::default();
    p.medial.edge_mm = 1.5;
    p
}

#[test]
fn an_imported_surface_through_the_medial_step_is_the_librarys() {
    let (_dir, case) = make_case(1);
    let mut manifest = case.manifest.clone();
    manifest.medial_surface = Some("truth/open_midsurface.vtk".into());
    let case = Case::new(&case.manifest_path, manifest).unwrap();
    let params = params();
    let out = tempfile::tempdir().unwrap();
    let inputs = vt_graph::ingest(&case, &params, out.path(), "run", "ingest").unwrap();
    assert!(inputs.info.has_imported_surface && inputs.imported_surface.is_some());
    let ctx = StepContext {
        case_id: &case.manifest.case_id,
        run_id: "run",
        node: "medial",
        params: &params,
        observer: &vt_observe::Silent,
    };
    let model =
        vt_graph::medial(&ctx, &inputs.info, &inputs.open_segmentation, inputs.imported_surface.as_ref()).unwrap();
    assert!(model.outcome.ok, "{:?}", model.outcome);
    let imported = inputs.imported_surface.as_ref().unwrap();
    let hashes = |hs: &[&vt_msgs::CaseHeader]| hs.iter().map(|h| h.provenance.content_hash.clone()).collect::<Vec<_>>();
    let expected = hashes(&[&inputs.info.header, &inputs.open_segmentation.header, &imported.header]);
    assert_eq!(model.header.provenance.input_hashes, expected);
    let graph = vt_graph::convert::medial_from_msg(&model).unwrap();
    let read = vt_pipeline::read_inputs(&case, &params).unwrap();
    let surface = case.medial_surface().unwrap();
    let library = vt_pipeline::step_medial(
        &read.open_segmentation,
        &read.labels,
        read.thickness_mm,
        Some(&surface),
        &params,
        &mut Timings::default(),
        &vt_observe::Silent,
    )
    .unwrap();
    assert_eq!(graph.mesh, library.mesh);
    assert_eq!(graph.axis, library.axis);
    assert!(graph.mesh.triangles.len() > 100);
    // Without the surface the CaseInfo announced, the step refuses.
    let err = vt_graph::medial(&ctx, &inputs.info, &inputs.open_segmentation, None).unwrap_err();
    assert!(matches!(err, GraphError::Inconsistent(_)) && err.to_string().contains("has_imported_surface"), "{err}");
}

#[test]
fn malformed_and_mismatched_messages_are_named_errors() {
    let (_dir, case) = make_case(2);
    let params = params();
    let out = tempfile::tempdir().unwrap();
    let inputs = vt_graph::ingest(&case, &params, out.path(), "run", "ingest").unwrap();
    let case_id = case.manifest.case_id.as_str();
    let ctx = StepContext { case_id, run_id: "run", node: "register", params: &params, observer: &vt_observe::Silent };
    let mut short = inputs.closed.clone();
    short.data.truncate(short.data.len() - 3);
    let err = vt_graph::direct(&ctx, &inputs.info, &inputs.open, &short, &inputs.open_segmentation).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("valvetrack_msgs/msg/Volume") && text.contains("field `data`"), "{text}");
    let err = vt_graph::direct(&ctx, &inputs.info, &inputs.open, &inputs.closed, &inputs.open).unwrap_err();
    assert!(err.to_string().contains("field `encoding`"), "a gray volume as the segmentation: {err}");
    let other = StepContext { case_id: "another-case", ..ctx };
    let err =
        vt_graph::direct(&other, &inputs.info, &inputs.open, &inputs.closed, &inputs.open_segmentation).unwrap_err();
    assert!(matches!(err, GraphError::Inconsistent(_)) && err.to_string().contains("another-case"), "{err}");
    let mut changed = params.clone();
    changed.label_sigma_vox = 0.3;
    let mismatched = StepContext { params: &changed, ..ctx };
    let err = vt_graph::direct(&mismatched, &inputs.info, &inputs.open, &inputs.closed, &inputs.open_segmentation)
        .unwrap_err();
    assert!(err.to_string().contains("not this run's"), "{err}");
    let mut forged = inputs.info.clone();
    forged.parameters_json = changed.canonical_json().unwrap();
    let err = vt_graph::medial(&ctx, &forged, &inputs.open_segmentation, None).unwrap_err();
    assert!(err.to_string().contains("parameters_hash"), "{err}");
    // The ingest messages carry the case and are sealed.
    assert_eq!(inputs.info.header.case_id, case_id);
    assert_eq!(inputs.info.thickness_mm, vt_case::effective_thickness_mm(&case.manifest));
    assert_eq!(vt_msgs::content_hash(&inputs.open).unwrap(), inputs.open.header.provenance.content_hash);
    assert_eq!(vt_graph::case_parameters(&inputs.info).unwrap(), params);
}
