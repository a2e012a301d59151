//! A recording made without images (`images_included: false`): the volumes are not recorded,
//! the steps that take them are not re-computed and say which inputs are missing, everything
//! else is still checked, and the audit does not fail for the missing volumes alone.

use std::path::Path;

use vt_audit::{AuditOptions, Step, Verdict};
use vt_graph::{roles, StepContext};
use vt_msgs::{CaseHeader, CaseInfo, DirectRegistration, Volume};
use vt_pipeline::PipelineParams;

fn context<'a>(params: &'a PipelineParams, node: &'a str) -> StepContext<'a> {
    StepContext { case_id: "case-1", run_id: "run-1", node, params, observer: &vt_observe::Silent }
}

fn volume(role: &str, values: &[u16]) -> Volume {
    Volume {
        role: role.into(),
        encoding: Volume::ENCODING_LABEL_U16,
        data: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        ..Default::default()
    }
}

/// Ingest's messages and a direct registration whose inputs are `direct_inputs(info, open,
/// closed, seg)`, as vt-graph's log.
fn messages(params: &PipelineParams, forge_info_input: bool) -> Vec<(String, Vec<u8>)> {
    let ingest = context(params, "ingest");
    let info = CaseInfo {
        leaflet_names: vec!["L".into()],
        leaflet_labels: vec![1],
        parameters_json: params.canonical_json().unwrap(),
        ..Default::default()
    };
    let info = ingest.finish(info, &[]).unwrap();
    let open = ingest.finish(volume("open_frame", &[1, 2, 3]), &[]).unwrap();
    let closed = ingest.finish(volume("closed_frame", &[4, 5]), &[]).unwrap();
    let seg = ingest.finish(volume("open_segmentation", &[0, 1]), &[]).unwrap();
    let mut other_info = info.header.clone();
    other_info.provenance.content_hash = "0".repeat(64);
    let first: &CaseHeader = if forge_info_input { &other_info } else { &info.header };
    let inputs: [&CaseHeader; 4] = [first, &open.header, &closed.header, &seg.header];
    let direct = context(params, "register").finish(DirectRegistration::default(), &inputs).unwrap();
    vec![
        (roles::INFO.into(), vt_msgs::encode(&info).unwrap()),
        (roles::OPEN_FRAME.into(), vt_msgs::encode(&open).unwrap()),
        (roles::CLOSED_FRAME.into(), vt_msgs::encode(&closed).unwrap()),
        (roles::OPEN_SEGMENTATION.into(), vt_msgs::encode(&seg).unwrap()),
        (roles::DIRECT_REGISTRATION.into(), vt_msgs::encode(&direct).unwrap()),
    ]
}

/// Records the log without its volumes; the metadata says `images_included`.
fn record_without_volumes(dir: &Path, log: &[(String, Vec<u8>)], images_included: bool) {
    let params = PipelineParams::default().canonical_json().unwrap();
    let mut info = vt_audit::run_info(&params, &["case-1".to_string()], 1_700_000_000_000_000_000);
    info.images_included = images_included;
    let items = vt_audit::in_process_messages(log, vt_audit::DEFAULT_NAMESPACE).unwrap();
    assert_eq!(items.len(), 5);
    let items = vt_audit::without_images(items);
    let names: Vec<&str> = items.iter().map(|(topic, ..)| topic.as_str()).collect();
    assert_eq!(names, ["/vt/case/info", "/vt/direct/registration"]);
    vt_audit::record_messages(dir, &info, items).unwrap();
}

fn verdicts(report: &vt_audit::AuditReport) -> Vec<(Step, &'static str, Verdict)> {
    report.runs[0].steps.iter().map(|s| (s.step, s.role, s.verdict())).collect()
}

#[test]
fn volumes_left_out_are_not_recorded_and_their_steps_are_not_recomputed_without_failing() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = tmp.path().join("rec");
    record_without_volumes(&rec, &messages(&PipelineParams::default(), false), false);
    let recording = vt_record::Recording::open(&rec).unwrap();
    assert!(!recording.info().unwrap().images_included);

    let report = vt_audit::audit(&rec, &AuditOptions::default()).unwrap();
    assert!(!report.images_included);
    // The hand-made run ends after the direct registration: the later steps are missing.
    let all = verdicts(&report);
    assert!(all[5..].iter().all(|(step, _, v)| *step > Step::Direct && *v == Verdict::Missing), "{all:?}");
    let failing: Vec<String> = report.failures();
    assert!(failing.iter().all(|f| !f.contains("step ingest") && !f.contains("step direct")), "{failing:?}");
    assert_eq!(
        all[..5],
        [
            (Step::Ingest, roles::INFO, Verdict::Input),
            (Step::Ingest, roles::OPEN_FRAME, Verdict::NotRecorded),
            (Step::Ingest, roles::CLOSED_FRAME, Verdict::NotRecorded),
            (Step::Ingest, roles::OPEN_SEGMENTATION, Verdict::NotRecorded),
            (Step::Direct, roles::DIRECT_REGISTRATION, Verdict::InputsNotRecorded),
        ]
    );
    let direct = &report.runs[0].steps[4];
    assert!(direct.chain_ok && direct.recomputed_hash.is_none());
    assert_eq!(
        direct.problems,
        ["not re-computed: its inputs case/open_frame, case/closed_frame, case/open_segmentation are not in the recording \
          (recorded without images)"]
    );
    assert_eq!(failing.len(), 5, "only the five missing later steps fail: {failing:?}");
}

#[test]
fn without_images_the_other_checks_still_fail_what_is_wrong() {
    let tmp = tempfile::tempdir().unwrap();
    // The metadata claims images, but they are not there: missing, a failure.
    let claims = tmp.path().join("claims");
    record_without_volumes(&claims, &messages(&PipelineParams::default(), false), true);
    let report = vt_audit::audit(&claims, &AuditOptions::default()).unwrap();
    let missing: Vec<&str> = verdicts(&report)
        .into_iter()
        .filter(|(step, _, v)| *step == Step::Ingest && *v == Verdict::Missing)
        .map(|(_, r, _)| r)
        .collect();
    assert_eq!(missing, [roles::OPEN_FRAME, roles::CLOSED_FRAME, roles::OPEN_SEGMENTATION]);
    assert!(report
        .failures()
        .iter()
        .any(|f| f.contains("step ingest (case case-1 run run-1, case/open_frame): MISSING")));

    // An input hash in a position that is recorded (case/info) must still be a recorded message.
    let forged = tmp.path().join("forged");
    record_without_volumes(&forged, &messages(&PipelineParams::default(), true), false);
    let report = vt_audit::audit(&forged, &AuditOptions::default()).unwrap();
    let direct = &report.runs[0].steps[4];
    assert_eq!(direct.verdict(), Verdict::Chain, "{}", report.table());
    assert!(direct.problems.iter().any(|p| p.contains("input hash 000000000000 is not a recorded message")));
    assert!(!report.passed());
}
