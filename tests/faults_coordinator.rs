//! Fault injection: the coordinator killed (SIGKILL) mid-cohort and started again with the
//! same cases and out dir (`resume:=true`). Three small cases on one worker host: the first is
//! done, the second in flight on the worker when the coordinator dies, the third not begun.
//! The restarted coordinator takes the first from its out dir, waits while the worker finishes
//! the second for its dead predecessor and then takes that one from its out dir too (the
//! worker's result went to the dead coordinator; the files are complete), and runs the third.
//! Every case ends with exactly one report, and the worker ran each case exactly once.

use std::path::PathBuf;
use std::time::{Duration, Instant};

mod common;
#[path = "common/faults.rs"]
mod faults;
#[path = "common/hosts.rs"]
mod hosts;
#[path = "common/workers.rs"]
mod workers;
use faults::{case_id, quick_params, small_case, wait_exit};
use hosts::Hosts;
use workers::{coordinator, worker};

/// Both coordinators take finished cases from the out dir.
const SETTINGS: [&str; 2] = ["resume:=true", "worker_timeout_s:=3.0"];

#[test]
fn a_restarted_coordinator_finishes_the_cohort_without_running_any_case_twice() {
    let started = Instant::now();
    let tmp = tempfile::tempdir().unwrap();
    let cases: Vec<PathBuf> = (0..3).map(|k| small_case(&tmp.path().join(format!("case{k}")), 41 + k)).collect();
    let ids: Vec<String> = cases.iter().map(|c| case_id(c)).collect();
    let params = quick_params(tmp.path());
    let out = tmp.path().join("out");
    let hosts = Hosts::new(&["coord", "w1"]);
    let domain = (120 + std::process::id() % 50).to_string();

    let (mut worker, worker_log) = worker(&hosts, "w1", "w1", &domain);

    let (mut first, first_log) = coordinator(&hosts, &cases, (&out, &params), &domain, &SETTINGS, "coordinator 1");
    let long = Duration::from_secs(180);
    let (a, b, c) = (&ids[0], &ids[1], &ids[2]);
    first_log.wait_for("of the first case done", long, |l| l.contains(&format!("case {a} done on w1")));
    // The second case is in flight on the worker: its registration has begun.
    worker_log.wait_for("of the second case's registration", long, |l| {
        l.contains(&format!("case {b} run ")) && l.ends_with(": direct_registration")
    });
    hosts.kill_all("coord");
    let _ = first.wait();
    let killed_at = Instant::now();

    let (mut second, second_log) = coordinator(&hosts, &cases, (&out, &params), &domain, &SETTINGS, "coordinator 2");
    let status = wait_exit(&mut second, Duration::from_secs(240), &second_log);
    let log = second_log.all().join("\n");
    assert!(status.success(), "the restarted coordinator failed:\n{log}");
    let lines = |pred: &dyn Fn(&str) -> bool| second_log.matching(pred).len();
    // The first two from their out dirs (not handed to a worker), the third run.
    for id in [a, b] {
        assert_eq!(lines(&|l: &str| l.contains(&format!("case {id} done: complete in"))), 1, "{id}:\n{log}");
        assert_eq!(lines(&|l: &str| l.contains(&format!("case {id} → "))), 0, "{id} was sent again:\n{log}");
    }
    assert_eq!(lines(&|l: &str| l.contains(&format!("case {c} → w1 (attempt 1)"))), 1, "{log}");
    assert_eq!(lines(&|l: &str| l.contains(&format!("case {c} done on w1"))), 1, "{log}");
    assert!(!log.contains("rejected"), "no goal was sent to a busy worker:\n{log}");

    // The worker read and reported each case exactly once over both coordinators.
    for id in &ids {
        for what in [": inputs read, publishing".to_string(), ": report".to_string()] {
            let n = worker_log.matching(|l| l.contains(&format!("case {id} run ")) && l.ends_with(&what)).len();
            assert_eq!(n, 1, "case {id} {what}: {n} times:\n{}", worker_log.all().join("\n"));
        }
        let report = vt_report::read_report(&out.join(id).join("report.json")).unwrap();
        assert_eq!(&report.case_id, id);
        assert!(report.errors.is_empty(), "{id}: {:?}", report.errors);
    }
    let cohort: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("cohort.json")).unwrap()).unwrap();
    assert_eq!(cohort["cases"].as_array().unwrap().len(), 3, "{cohort}");
    let _ = worker.kill();
    let _ = worker.wait();
    eprintln!(
        "restart test: {:.1} s, the restarted coordinator finished {:.1} s after the kill",
        started.elapsed().as_secs_f64(),
        killed_at.elapsed().as_secs_f64()
    );
}
