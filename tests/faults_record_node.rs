//! Fault injection: the record node of a worker graph (launch_configs/worker.yaml) killed with
//! SIGKILL during a case. The launcher restarts it; the restarted node receives the topics'
//! transient-local history (the case under way) and must not record that run again, yet relay
//! its report, so the case finishes on the same worker; the next case is recorded whole. Nothing
//! the killed node wrote is touched: its recording of the first case stays readable up to its
//! last completed chunk.

use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

mod common;
#[path = "common/faults.rs"]
mod faults;
#[path = "common/hosts.rs"]
mod hosts;
#[path = "common/workers.rs"]
mod workers;
use faults::{case_id, quick_params, recordings_with_the_report, small_case, wait_exit};
use hosts::Hosts;
use workers::{coordinator, worker};

/// The process of host `host` whose command name is `name` (the launcher's child).
fn process_named(hosts: &Hosts, host: &str, name: &str) -> Option<u32> {
    hosts
        .pids(host)
        .into_iter()
        .find(|pid| std::fs::read_to_string(format!("/proc/{pid}/comm")).is_ok_and(|comm| comm.trim_end() == name))
}

#[test]
fn a_record_node_killed_during_a_case_is_restarted_and_records_the_next_case_whole() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: Vec<PathBuf> = (0..2).map(|k| small_case(&tmp.path().join(format!("case{k}")), 41 + k)).collect();
    let ids: Vec<String> = cases.iter().map(|c| case_id(c)).collect();
    let params = quick_params(tmp.path());
    let out = tmp.path().join("out");
    let hosts = Hosts::new(&["coord", "w1"]);
    let domain = (60 + std::process::id() % 40).to_string();
    let (mut worker, worker_log) = worker(&hosts, "w1", "w1", &domain);
    let (mut coord, coord_log) = coordinator(&hosts, &cases, (&out, &params), &domain, &[], "coordinator");

    // Kill the record node once the first case is under way (its recording exists).
    let long = Duration::from_secs(180);
    let began = worker_log
        .wait_for("of the first case's medial step", long, |l| l.starts_with("[medial] ") && l.ends_with(": medial"));
    let first = ids.iter().find(|id| began.contains(&format!("case {id} run "))).expect("one of the cases").clone();
    let second = ids.iter().find(|id| **id != first).unwrap().clone();
    let record_node = process_named(&hosts, "w1", "vt-record-node").expect("the worker has a record node");
    assert!(Command::new("kill").args(["-9", &record_node.to_string()]).status().unwrap().success());
    worker_log.wait_for("of the restart", Duration::from_secs(30), |l| l.contains("restart") && l.contains("record"));

    let status = wait_exit(&mut coord, Duration::from_secs(300), &coord_log);
    let log = coord_log.all().join("\n");
    assert!(status.success(), "coordinator failed:\n{log}");
    for id in &ids {
        assert_eq!(coord_log.matching(|l| l.contains(&format!("case {id} done on w1"))).len(), 1, "{log}");
        assert!(out.join(id).join("report.json").exists());
    }
    let said = worker_log.all().join("\n");
    assert!(said.contains("started before this record node"), "the restarted node named the run it left:\n{said}");

    // The first case: the killed node's partial recording, no report in it, and no second one.
    let partial = vt_record::Recording::open(&out.join(&first).join("recording")).expect("the killed recording opens");
    assert!(partial.truncated().is_some(), "the killed node's recording is incomplete");
    assert!(recordings_with_the_report(&out.join(&first)).is_empty());
    assert!(!out.join(&first).join("recording-2").exists(), "the restarted node recorded the run again");
    // The second case: recorded whole by the restarted node, which closes it close_after_s
    // (5 s) after its report.
    let closed = format!("into {}", out.join(&second).join("recording").display());
    worker_log.wait_for("closing the second recording", Duration::from_secs(30), |l| l.ends_with(&closed));
    let whole = recordings_with_the_report(&out.join(&second));
    assert_eq!(whole, [out.join(&second).join("recording")]);
    let rec = vt_record::Recording::open(&whole[0]).unwrap();
    assert!(rec.truncated().is_none(), "closed after its report");
    assert_eq!(rec.info().unwrap().case_ids, [second.clone()]);
    let topics: Vec<String> = rec.messages().map(|m| m.unwrap().topic.to_string()).collect();
    for role in ["case/info", "case/open_frame", "fe/closure", "strain/result", "strain/marker", "case/report"] {
        assert!(topics.contains(&format!("/vt/w1/{role}")), "{role} missing in {topics:?}");
    }
    hosts.kill_all("w1");
    let _ = worker.wait();
}
