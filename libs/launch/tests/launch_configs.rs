//! Every launch file shipped in launch_configs/ loads and validates, and the documented roles are what
//! their comments say.

use std::path::PathBuf;

use vt_launch::{DomainSpec, LaunchFile, NodeKind};

fn configs_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../launch_configs")
}

const WORKER_KINDS: [NodeKind; 5] =
    [NodeKind::Ingest, NodeKind::Medial, NodeKind::Fesim, NodeKind::Register, NodeKind::Strain];

fn kinds(file: &LaunchFile) -> Vec<NodeKind> {
    file.nodes.iter().map(|n| n.args.kind()).collect()
}

#[test]
fn every_shipped_launch_file_validates() {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(configs_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "yaml") {
            let file = LaunchFile::load(&path).unwrap_or_else(|e| panic!("{e}"));
            // The name matches the file name, so messages can be traced back.
            assert_eq!(Some(file.name.as_str()), path.file_stem().and_then(|s| s.to_str()));
            names.push(file.name);
        }
    }
    names.sort();
    assert_eq!(names, ["cohort", "replay_target", "single_case", "worker"]);
}

#[test]
fn the_three_roles_have_the_documented_nodes_and_domains() {
    let load = |name: &str| LaunchFile::load(&configs_dir().join(format!("{name}.yaml"))).unwrap();
    let single = load("single_case");
    // Every role records (its record node gates the report: ingest listens to its relay).
    let mut recorded = WORKER_KINDS.to_vec();
    recorded.push(NodeKind::Record);
    let mut coordinated = recorded.clone();
    coordinated.push(NodeKind::Coordinator);
    let gated = [("case/report".to_string(), "record/case_report".to_string())];
    assert_eq!(kinds(&single), coordinated);
    assert_eq!(single.node("ingest").unwrap().args.remappings(), gated);
    assert_eq!(single.node("record").unwrap().args.get_str("path"), "", "`valvetrack run` sets it");
    assert_eq!(single.domain_id, DomainSpec::Auto);
    assert!(single.localhost_only);
    let stoppers: Vec<_> = single.nodes.iter().filter(|n| n.stops_graph).map(|n| n.name()).collect();
    assert_eq!(stoppers, ["coordinator"]);

    // A cohort's and a worker's record node: one recording per case, beside its files.
    let cohort = load("cohort");
    assert_eq!(kinds(&cohort), coordinated);
    assert_eq!(cohort.node("ingest").unwrap().args.remappings(), gated);
    assert_eq!(cohort.node("record").unwrap().args.get_str("path"), "{out_dir}/recording");
    assert_eq!(cohort.node("coordinator").unwrap().args.get_int("max_cases_per_worker"), 1);
    assert!(cohort.node("coordinator").unwrap().stops_graph);

    let worker = load("worker");
    assert_eq!(kinds(&worker), recorded);
    assert_eq!(worker.node("ingest").unwrap().args.remappings(), gated);
    assert_eq!(worker.node("record").unwrap().args.get_str("path"), "{out_dir}/recording");
    assert_eq!(worker.domain_id, DomainSpec::Env);
    assert!(!worker.localhost_only);
    assert_eq!(worker.namespace, "/vt/worker");
    assert!(worker.nodes.iter().all(|n| n.args.namespace() == "/vt/worker" && !n.stops_graph));

    // A replayed case's graph: the step nodes and a recorder, no ingest or coordinator; it runs until stopped.
    let target = load("replay_target");
    let mut steps = WORKER_KINDS[1..].to_vec();
    steps.push(NodeKind::Record);
    assert_eq!(kinds(&target), steps);
    assert_eq!(target.namespace, "/vt");
    assert!(target.nodes.iter().all(|n| !n.stops_graph));
}

#[test]
fn the_built_in_launch_files_are_the_shipped_ones() {
    for (name, _) in vt_launch::BUILTIN_LAUNCH_FILES {
        let shipped = LaunchFile::load(&configs_dir().join(format!("{name}.yaml"))).unwrap();
        let built_in = LaunchFile::builtin(name).unwrap();
        assert_eq!(LaunchFile { origin: shipped.origin.clone(), ..built_in }, shipped, "{name}");
    }
    let err = LaunchFile::builtin("cluster").unwrap_err().to_string();
    assert!(err.contains("no launch file `cluster`; built in: single_case, cohort, worker, replay_target"), "{err}");
}
