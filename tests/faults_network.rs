//! Fault injection: a worker host's link cut (at the switch) while it processes a case, and
//! restored once the coordinator has given the worker up. The worker's own nodes keep talking
//! (they share the host) and finish the case into the out dir; the coordinator, which requeued
//! the case, hears the worker again, sees it still runs the case (its heartbeat lists it), waits
//! instead of sending the case a second time, and with `resume:=true` takes it from its out dir
//! once complete. The case ends with exactly one result, the files of a clean run.

use std::time::{Duration, Instant};

mod common;
#[path = "common/faults.rs"]
mod faults;
#[path = "common/hosts.rs"]
mod hosts;
#[path = "common/workers.rs"]
mod workers;
use faults::{
    assert_same_outputs, case_id, clean_run, quick_params, recordings_with_the_report, small_case, wait_exit,
};
use hosts::Hosts;
use workers::{coordinator, worker};

#[test]
fn a_case_survives_its_worker_s_link_cut_and_restored_with_one_result() {
    let started = Instant::now();
    let tmp = tempfile::tempdir().unwrap();
    let manifest = small_case(&tmp.path().join("case"), 51);
    let id = case_id(&manifest);
    let params = quick_params(tmp.path());
    let clean = tmp.path().join("clean");
    clean_run(&manifest, &params, &clean);
    let out = tmp.path().join("out");
    let hosts = Hosts::new(&["coord", "w1"]);
    let domain = (170 + std::process::id() % 50).to_string();

    let (mut worker, worker_log) = worker(&hosts, "w1", "w1", &domain);

    let settings = ["out_per_case:=false", "resume:=true", "worker_timeout_s:=2.0"];
    let (mut coord, coord_log) =
        coordinator(&hosts, std::slice::from_ref(&manifest), (&out, &params), &domain, &settings, "coordinator");

    let long = Duration::from_secs(180);
    worker_log
        .wait_for("of the medial step", long, |l| l.contains(&format!("case {id} run ")) && l.ends_with(": medial"));
    hosts.cut("w1");
    let cut_at = Instant::now();
    coord_log.wait_for("saying the worker is lost", Duration::from_secs(30), |l| l.contains("worker w1 lost"));
    hosts.restore("w1");
    let cut_for = cut_at.elapsed();

    let status = wait_exit(&mut coord, Duration::from_secs(240), &coord_log);
    let log = coord_log.all().join("\n");
    assert!(status.success(), "coordinator failed:\n{log}");
    // One result: the first attempt's, taken from the out dir; no second attempt was sent.
    let done = coord_log.matching(|l| l.contains(&format!("case {id} done")));
    assert_eq!(done.len(), 1, "{log}");
    assert!(done[0].contains("complete in"), "{}", done[0]);
    assert!(!log.contains("(attempt 2)"), "the case was sent again:\n{log}");
    let reports = worker_log.matching(|l| l.contains(&format!("case {id} run ")) && l.ends_with(": report"));
    assert_eq!(reports.len(), 1, "the worker made the report once");
    assert_same_outputs(&out, &clean);
    assert_eq!(recordings_with_the_report(&out).len(), 1, "one whole recording of the case in {}", out.display());
    let _ = worker.kill();
    let _ = worker.wait();
    eprintln!(
        "link test: {:.1} s; link down {:.1} s; done {:.1} s after the cut",
        started.elapsed().as_secs_f64(),
        cut_for.as_secs_f64(),
        cut_at.elapsed().as_secs_f64()
    );
}
