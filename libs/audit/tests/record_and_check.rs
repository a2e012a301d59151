//! Recording and the audit's checks on small hand-made messages (no pipeline run: the CLI
//! tests in tests/audit_cli.rs re-compute a real run): topic names are the graph's, the
//! recording holds the bytes, schemas and QoS, and the byte, parameter and provenance checks
//! name what is wrong.

use std::path::Path;

use vt_audit::{AuditOptions, Delivery, Step, Verdict, RECORDED_TOPICS};
use vt_graph::{roles, StepContext};
use vt_msgs::{CaseHeader, CaseInfo, DirectRegistration, RosMessage, Volume};
use vt_pipeline::PipelineParams;
use vt_ros::topics::QosClass;

#[test]
fn recorded_topics_are_the_graph_topics_with_their_qos() {
    for t in RECORDED_TOPICS {
        let spec = vt_ros::topics::find_topic(t.relative_name).unwrap_or_else(|| panic!("{}", t.relative_name));
        assert_eq!(spec.type_name, t.type_name, "{}", t.relative_name);
        let class = match t.delivery {
            Delivery::CaseData => QosClass::CaseData,
            Delivery::Progress => QosClass::Progress,
            Delivery::Workers => QosClass::Workers,
            Delivery::Queue => QosClass::Queue,
            Delivery::Large => QosClass::Large,
        };
        assert_eq!(spec.qos, class, "{}", t.relative_name);
        if class != QosClass::Large {
            assert_same_qos(t.delivery, class);
        }
    }
    for role in [
        roles::INFO,
        roles::OPEN_FRAME,
        roles::CLOSED_FRAME,
        roles::OPEN_SEGMENTATION,
        roles::CLOSED_SEGMENTATION,
        roles::IMPORTED_SURFACE,
        roles::DIRECT_REGISTRATION,
        roles::MEDIAL_MODEL,
        roles::FE_CLOSURE,
        roles::TRACKING_RESULT,
        roles::STRAIN_RESULT,
        roles::CASE_REPORT,
    ] {
        let t = vt_audit::topic_for_role(role).unwrap_or_else(|| panic!("{role}"));
        assert_eq!(vt_audit::topic_for_name(&t.name_in("/vt/w3")), Some(t));
    }
}

/// The DDS profile of the graph and the recorded profile agree in every policy recorded.
fn assert_same_qos(delivery: Delivery, class: QosClass) {
    let dds = class.profile();
    let recorded = delivery.qos();
    let durability = match recorded.durability {
        vt_record::QosDurability::Volatile => "Volatile",
        vt_record::QosDurability::TransientLocal => "TransientLocal",
    };
    assert_eq!(format!("{:?}", dds.durability), durability, "{class:?}");
    assert_eq!(format!("{:?}", dds.history), format!("KeepLast {{ depth: {} }}", recorded.depth), "{class:?}");
    assert!(format!("{:?}", dds.reliability).starts_with("Reliable"), "{class:?}");
}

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

/// Ingest's messages and a direct registration made from them, as vt-graph's log.
fn messages(params: &PipelineParams) -> Vec<(String, Vec<u8>)> {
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
    let inputs: [&CaseHeader; 4] = [&info.header, &open.header, &closed.header, &seg.header];
    let direct = context(params, "register").finish(DirectRegistration::default(), &inputs).unwrap();
    vec![
        (roles::INFO.into(), vt_msgs::encode(&info).unwrap()),
        (roles::OPEN_FRAME.into(), vt_msgs::encode(&open).unwrap()),
        (roles::CLOSED_FRAME.into(), vt_msgs::encode(&closed).unwrap()),
        (roles::OPEN_SEGMENTATION.into(), vt_msgs::encode(&seg).unwrap()),
        (roles::DIRECT_REGISTRATION.into(), vt_msgs::encode(&direct).unwrap()),
    ]
}

fn record(dir: &Path, log: &[(String, Vec<u8>)]) -> vt_record::RecordingSummary {
    let info = vt_audit::run_info("{}", &["case-1".to_string()], 1_700_000_000_000_000_000);
    let items = vt_audit::in_process_messages(log, vt_audit::DEFAULT_NAMESPACE).unwrap();
    vt_audit::record_messages(dir, &info, items).unwrap()
}

#[test]
fn a_recording_holds_every_message_under_its_topic_with_schema_and_qos() {
    let tmp = tempfile::tempdir().unwrap();
    let log = messages(&PipelineParams::default());
    let summary = record(&tmp.path().join("rec"), &log);
    assert_eq!(summary.message_count, 5);
    let recording = vt_record::Recording::open(&tmp.path().join("rec")).unwrap();
    let info = recording.info().unwrap();
    assert_eq!((info.commit.as_str(), info.case_ids.as_slice()), (vt_audit::COMMIT, ["case-1".to_string()].as_slice()));
    assert_eq!(info.host, vt_audit::host_name());
    let names: Vec<&str> = recording.topics().iter().map(|t| t.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "/vt/case/info",
            "/vt/case/open_frame",
            "/vt/case/closed_frame",
            "/vt/case/open_segmentation",
            "/vt/direct/registration"
        ]
    );
    for t in recording.topics() {
        assert_eq!(t.schema_text, vt_msgs::schema::ros2msg_schema(&t.type_name).unwrap());
        let delivery = vt_audit::topic_for_name(&t.name).unwrap().delivery;
        assert_eq!(t.qos_yaml.trim(), delivery.qos_yaml().trim(), "{}", t.name);
    }
    let recorded: Vec<_> = recording.messages().map(|m| m.unwrap()).collect();
    for (m, (_, bytes)) in recorded.iter().zip(&log) {
        assert_eq!(&m.data, bytes);
    }
    assert!(recorded.windows(2).all(|w| w[0].log_time_ns < w[1].log_time_ns), "made order, strictly increasing");
    let bad = vec![("no/such/role".to_string(), log[0].1.clone())];
    let error = vt_audit::in_process_messages(&bad, "/vt").unwrap_err();
    assert!(error.to_string().contains("no/such/role"), "{error}");
}

fn verdicts(report: &vt_audit::AuditReport) -> Vec<(Step, &'static str, Verdict)> {
    report.runs[0].steps.iter().map(|s| (s.step, s.role, s.verdict())).collect()
}

#[test]
fn checks_name_a_flipped_byte_a_foreign_input_and_the_missing_steps() {
    let tmp = tempfile::tempdir().unwrap();
    let params = PipelineParams::default();
    let mut log = messages(&params);
    record(&tmp.path().join("clean"), &log);
    let only_ingest = AuditOptions { steps: vec![Step::Ingest] };
    let report = vt_audit::audit(&tmp.path().join("clean"), &only_ingest).unwrap();
    assert_eq!(report.runs.len(), 1);
    assert_eq!(report.runs[0].parameters_hash, params.hash().unwrap());
    let v = verdicts(&report);
    assert!(v[..4].iter().all(|(step, _, verdict)| *step == Step::Ingest && *verdict == Verdict::Input), "{v:?}");
    assert_eq!(v[4], (Step::Direct, roles::DIRECT_REGISTRATION, Verdict::NotRerun));
    // The later steps were never recorded.
    let missing: Vec<&str> = v.iter().filter(|(_, _, x)| *x == Verdict::Missing).map(|(_, r, _)| *r).collect();
    assert_eq!(
        missing,
        [roles::MEDIAL_MODEL, roles::FE_CLOSURE, roles::TRACKING_RESULT, roles::STRAIN_RESULT, roles::CASE_REPORT]
    );
    assert!(report
        .failures()
        .iter()
        .any(|f| f.starts_with("step medial (case case-1 run run-1, medial_model): MISSING")));

    // A flipped voxel of the closed frame: its bytes no longer hash to its header.
    let at = log[2].1.windows(4).position(|w| w == [4, 0, 5, 0]).unwrap();
    log[2].1[at + 2] ^= 0x80;
    record(&tmp.path().join("flipped"), &log);
    let report = vt_audit::audit(&tmp.path().join("flipped"), &only_ingest).unwrap();
    let closed = &report.runs[0].steps[2];
    assert_eq!((closed.role, closed.verdict()), (roles::CLOSED_FRAME, Verdict::Corrupt));
    assert!(closed.problems[0].contains("the recorded bytes hash to"), "{:?}", closed.problems);

    // A direct registration whose inputs name a message of another run.
    let mut direct: DirectRegistration = vt_msgs::decode(&log[4].1).unwrap();
    direct.header.provenance.input_hashes[1] = "f".repeat(64);
    vt_msgs::seal(&mut direct).unwrap();
    let mut forged = messages(&params);
    forged[4].1 = vt_msgs::encode(&direct).unwrap();
    record(&tmp.path().join("foreign"), &forged);
    let report = vt_audit::audit(&tmp.path().join("foreign"), &only_ingest).unwrap();
    let row = &report.runs[0].steps[4];
    assert_eq!(row.verdict(), Verdict::Chain);
    assert!(
        row.problems[0].contains("input hash ffffffffffff is not a recorded message of this run"),
        "{:?}",
        row.problems
    );
    assert!(row.problems[1].contains("the direct step takes [case/info, case/open_frame"), "{:?}", row.problems);
    assert_eq!(DirectRegistration::TYPE_NAME, vt_audit::topic_for_role(roles::DIRECT_REGISTRATION).unwrap().type_name);
}
