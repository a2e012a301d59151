//! Launch files: schema, validation errors (each names the file, the node and what is known), `--set`, domain ids.

use vt_launch::{DomainSpec, LaunchError, LaunchFile, NodeKind, RestartPolicy};

const GOOD: &str = "
name: two
domain_id: 7
localhost_only: true
namespace: /vt
stop_timeout_s: 2.5
nodes:
  - name: ingest
    node: ingest
    namespace: /vt/w1
    parameters: {worker_name: w1, heartbeat_period_s: 1}
    remappings: {status: /vt/status}
    restart: {policy: on-failure, max_restarts: 2, delay_s: 0.25}
  - name: coord
    node: coordinator
    parameters:
      cases: [a/case.yaml, b/case.yaml]
      exit_when_done: false
    stops_graph: true
";

fn err(text: &str) -> String {
    LaunchFile::from_str(text, "bad.yaml").unwrap_err().to_string()
}

#[test]
fn a_good_file_is_read_with_overrides_and_defaults() {
    let file = LaunchFile::from_str(GOOD, "good.yaml").unwrap();
    assert_eq!(file.name, "two");
    assert_eq!(file.domain_id, DomainSpec::Id(7));
    assert_eq!(file.resolve_domain_id().unwrap(), 7);
    assert!(file.localhost_only);
    assert_eq!(file.stop_timeout_s, 2.5);
    assert_eq!(file.nodes.len(), 2);
    let ingest = file.node("ingest").unwrap();
    assert_eq!(ingest.args.kind(), NodeKind::Ingest);
    assert_eq!(ingest.args.namespace(), "/vt/w1");
    assert_eq!(ingest.args.get_str("worker_name"), "w1");
    assert_eq!(ingest.args.get_f64("heartbeat_period_s"), 1.0);
    assert_eq!(ingest.args.get_int("max_cases"), 1);
    assert_eq!(ingest.args.remappings(), &[("status".to_string(), "/vt/status".to_string())]);
    assert_eq!(
        (ingest.restart.policy, ingest.restart.max_restarts, ingest.restart.delay_s),
        (RestartPolicy::OnFailure, 2, 0.25)
    );
    assert!(!ingest.stops_graph);
    let coord = file.node("coord").unwrap();
    assert_eq!(coord.args.namespace(), "/vt", "the file's namespace is the default");
    assert_eq!(coord.args.get_list("cases"), &["a/case.yaml".to_string(), "b/case.yaml".to_string()]);
    assert!(!coord.args.get_bool("exit_when_done"));
    assert_eq!(coord.restart.policy, RestartPolicy::Never);
    assert!(coord.stops_graph);
}

#[test]
fn a_minimal_file_gets_the_documented_defaults() {
    let file = LaunchFile::from_str("name: m\nnodes:\n  - {name: s, node: strain}\n", "m.yaml").unwrap();
    assert_eq!(file.domain_id, DomainSpec::Env);
    assert!(!file.localhost_only);
    assert_eq!(file.namespace, "/");
    assert_eq!(file.stop_timeout_s, 5.0);
    let s = &file.nodes[0];
    assert_eq!((s.restart.policy, s.restart.max_restarts, s.restart.delay_s), (RestartPolicy::Never, 3, 1.0));
}

#[test]
fn an_unknown_node_kind_names_the_file_the_node_and_the_known_kinds() {
    let text = err("name: x\nnodes:\n  - {name: seg, node: segment}\n");
    assert!(text.starts_with("bad.yaml: node `seg`: unknown node kind `segment`"), "{text}");
    assert!(text.contains("known kinds: ingest, medial, fesim, register, strain, coordinator, record"), "{text}");
}

#[test]
fn an_unknown_parameter_names_the_file_the_node_and_the_known_parameters() {
    let text = err("name: x\nnodes:\n  - {name: rec, node: record, parameters: {images: false}}\n");
    assert!(text.starts_with("bad.yaml: node `rec` (record): unknown parameter `images`"), "{text}");
    assert!(text.contains("path, topics, no_images"), "{text}");
}

#[test]
fn a_parameter_of_the_wrong_type_names_the_node_the_parameter_and_both_types() {
    let text = err("name: x\nnodes:\n  - {name: c, node: coordinator, parameters: {max_cases_per_worker: \"2\"}}\n");
    assert!(text.contains("bad.yaml: node `c`: parameter `max_cases_per_worker` must be an integer"), "{text}");
    assert!(text.contains("the string \"2\""), "{text}");
    let text = err("name: x\nnodes:\n  - {name: c, node: coordinator, parameters: {cases: a.yaml}}\n");
    assert!(text.contains("`cases` must be a list of strings"), "{text}");
    let text = err("name: x\nnodes:\n  - {name: c, node: coordinator, parameters: {cases: [1]}}\n");
    assert!(text.contains("`cases` must be a list of strings"), "{text}");
}

#[test]
fn a_duplicate_node_name_is_an_error() {
    let text = err("name: x\nnodes:\n  - {name: w, node: medial}\n  - {name: w, node: fesim}\n");
    assert!(text.starts_with("bad.yaml: node name `w` is used more than once"), "{text}");
}

#[test]
fn bad_domain_ids_are_errors_naming_the_field() {
    for (value, message) in [
        ("233", "above 232"),
        ("-1", "negative"),
        ("random", "expected an integer 0–232, \"auto\" or \"env\""),
        ("1.5", "expected an integer 0–232"),
    ] {
        let text = err(&format!("name: x\ndomain_id: {value}\nnodes: []\n"));
        assert!(text.starts_with("bad.yaml: at `domain_id`:") && text.contains(message), "{value}: {text}");
    }
    let file = LaunchFile::from_str("name: x\ndomain_id: 232\nnodes: []\n", "ok").unwrap();
    assert_eq!(file.resolve_domain_id().unwrap(), 232);
}

#[test]
fn unknown_fields_and_bad_values_name_the_field_path() {
    let text = err("name: x\nnodes:\n  - {name: a, node: medial, restart: {policy: sometimes}}\n");
    assert!(text.starts_with("bad.yaml: at `nodes[0].restart.policy`:") && text.contains("sometimes"), "{text}");
    let text = err("name: x\nnodes:\n  - {name: a, node: medial, stops: true}\n");
    assert!(text.starts_with("bad.yaml: at `nodes[0].stops`:") && text.contains("unknown field `stops`"), "{text}");
    let text = err("name: x\ndomain: 3\nnodes: []\n");
    assert!(text.contains("unknown field `domain`"), "{text}");
    let text = err("nodes: []\n");
    assert!(text.contains("missing field `name`"), "{text}");
    let text = err("name: x\nstop_timeout_s: -1\nnodes: []\n");
    assert!(text.contains("invalid stop_timeout_s -1"), "{text}");
    let text = err("name: x\nnodes:\n  - {name: a, node: medial, restart: {policy: always, delay_s: .nan}}\n");
    assert!(text.contains("restart.delay_s of node `a`"), "{text}");
    let text = err("name: x\nnodes:\n  - {name: a-b, node: medial}\n");
    assert!(text.contains("invalid node name `a-b`"), "{text}");
    let text = err("name: x\nnodes:\n  - {name: a, node: medial, namespace: /vt/}\n");
    assert!(text.starts_with("bad.yaml: node `a`: invalid namespace `/vt/`"), "{text}");
    let text = err("name: x\nnodes:\n  - {name: a, node: medial, remappings: {\"in put\": x}}\n");
    assert!(text.starts_with("bad.yaml: node `a`: invalid remapping source `in put`"), "{text}");
    let text = err("name: x\nnamespace: vt\nnodes: []\n");
    assert!(text.contains("invalid namespace `vt`"), "{text}");
}

#[test]
fn load_names_a_missing_file() {
    let err = LaunchFile::load(std::path::Path::new("/nonexistent/launch.yaml")).unwrap_err();
    assert!(matches!(err, LaunchError::Read { .. }));
    assert!(err.to_string().starts_with("/nonexistent/launch.yaml: cannot read the launch file"), "{err}");
}

#[test]
fn set_overrides_a_parameter_by_its_type() {
    let mut file = LaunchFile::from_str(GOOD, "good.yaml").unwrap();
    file.apply_set("coord.cases=[x/case.yaml]").unwrap();
    file.apply_set("coord.max_cases_per_worker=4").unwrap();
    file.apply_set("ingest.worker_name=w=9").unwrap();
    file.apply_set("ingest.heartbeat_period_s=0.125").unwrap();
    let coord = &file.node("coord").unwrap().args;
    assert_eq!(coord.get_list("cases"), &["x/case.yaml".to_string()]);
    assert_eq!(coord.get_int("max_cases_per_worker"), 4);
    let ingest = &file.node("ingest").unwrap().args;
    assert_eq!(ingest.get_str("worker_name"), "w=9", "only the first `=` separates the value");
    assert_eq!(ingest.get_f64("heartbeat_period_s"), 0.125);
}

#[test]
fn set_errors_name_the_unknown_node_or_parameter_and_the_known_ones() {
    let mut file = LaunchFile::from_str(GOOD, "good.yaml").unwrap();
    let text = file.apply_set("fesim.chunk_bytes=1").unwrap_err().to_string();
    assert!(text.contains("unknown node `fesim`; nodes of this launch file: ingest, coord"), "{text}");
    let text = file.apply_set("coord.worker=1").unwrap_err().to_string();
    assert!(text.contains("node `coord` (coordinator): unknown parameter `worker`; known parameters:"), "{text}");
    assert!(text.contains("max_cases_per_worker"), "{text}");
    let text = file.apply_set("coord.max_cases_per_worker=many").unwrap_err().to_string();
    assert!(text.contains("`max_cases_per_worker` must be an integer, got `many`"), "{text}");
    let text = file.apply_set("coord-cases").unwrap_err().to_string();
    assert!(text.contains("expected node.param=value"), "{text}");
    // A failed --set leaves the value as it was.
    assert_eq!(file.node("coord").unwrap().args.get_int("max_cases_per_worker"), 1);
}

#[test]
fn env_domain_reads_ros_domain_id_else_zero_and_auto_stays_in_100_to_199() {
    assert_eq!(DomainSpec::Env.resolve(None).unwrap(), 0);
    assert_eq!(DomainSpec::Env.resolve(Some("")).unwrap(), 0);
    assert_eq!(DomainSpec::Env.resolve(Some("42")).unwrap(), 42);
    let e = DomainSpec::Env.resolve(Some("300")).unwrap_err().to_string();
    assert!(e.contains("ROS_DOMAIN_ID") && e.contains("300"), "{e}");
    assert!(DomainSpec::Env.resolve(Some("x")).is_err());
    let ids: Vec<u32> = (0..200).map(|_| DomainSpec::Auto.resolve(None).unwrap()).collect();
    assert!(ids.iter().all(|id| (100..=199).contains(id)), "{ids:?}");
    let distinct: std::collections::BTreeSet<_> = ids.iter().collect();
    assert!(distinct.len() > 20, "auto ids spread over the range: {} distinct of 200", distinct.len());
}
