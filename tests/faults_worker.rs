//! Fault injection: a worker killed at each pipeline step. For each step a coordinator host
//! hands one small case to a victim worker host; when the victim's node logs that it began the
//! step (for the report step: when the first output file appears, so the kill lands while the
//! outputs are being written), every process on the victim host gets SIGKILL. The case must
//! then finish exactly once on a survivor worker host, with the report and every output file
//! of a clean run (no temporary file left, none missing, the same bytes).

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

/// (step as the nodes log it, the node that runs it), in pipeline order.
const STEPS: [(&str, &str); 5] = [
    ("direct_registration", "register"),
    ("medial", "medial"),
    ("fe", "fesim"),
    ("tracking", "register"),
    ("report", "strain"),
];

#[test]
fn a_worker_killed_at_each_step_leaves_the_case_to_another_which_finishes_it_once_as_a_clean_run() {
    let tmp = tempfile::tempdir().unwrap();
    let manifest = small_case(&tmp.path().join("case"), 31);
    let id = case_id(&manifest);
    let params = quick_params(tmp.path());
    let clean = tmp.path().join("clean");
    let started = Instant::now();
    clean_run(&manifest, &params, &clean);
    eprintln!("clean run: {:.1} s", started.elapsed().as_secs_f64());
    let hosts = Hosts::new(&["coord", "victim", "survivor"]);

    for (k, (step, node)) in STEPS.iter().enumerate() {
        let round = Instant::now();
        // A domain of its own per round: nothing of an earlier round is heard.
        let domain = (20 + 5 * (std::process::id() % 20) + k as u32).to_string();
        let out = tmp.path().join(format!("out_{step}"));
        let (victim_name, survivor_name) = (format!("victim{k}"), format!("survivor{k}"));
        let settings = ["out_per_case:=false", "worker_timeout_s:=2.0"];
        let (mut coord, coord_log) =
            coordinator(&hosts, std::slice::from_ref(&manifest), (&out, &params), &domain, &settings, "coordinator");
        let (mut victim, victim_log) = worker(&hosts, "victim", &victim_name, &domain);
        let long = Duration::from_secs(120);
        coord_log
            .wait_for("handing the case to the victim", long, |l| l.contains(&format!("case {id} → {victim_name} ")));
        // The survivor joins now, so it is discovered while the victim works.
        let (mut survivor, survivor_log) = worker(&hosts, "survivor", &survivor_name, &domain);
        let began = format!("[{node}] ");
        victim_log.wait_for(&format!("of the victim beginning {step}"), long, |l| {
            l.starts_with(&began) && l.contains(&format!("case {id} run ")) && l.ends_with(&format!(": {step}"))
        });
        if *step == "report" {
            faults::wait_for_a_file(&out, long);
        }
        hosts.kill_all("victim");
        let killed_at = Instant::now();
        let _ = victim.wait();

        let status = wait_exit(&mut coord, Duration::from_secs(240), &coord_log);
        let log = coord_log.all().join("\n");
        assert!(status.success(), "round {step}: coordinator failed:\n{log}");
        assert!(log.contains(&format!("worker {victim_name} lost")), "{log}");
        let done = coord_log.matching(|l| l.contains(&format!("case {id} done on")));
        assert_eq!(done.len(), 1, "round {step}: one result:\n{log}");
        assert!(done[0].contains(&format!("done on {survivor_name}")), "{}", done[0]);
        // The survivor ran the case once, from its first step to its report.
        for (s, n) in STEPS {
            let ran = survivor_log.matching(|l| l.starts_with(&format!("[{n}] ")) && l.ends_with(&format!(": {s}")));
            assert_eq!(ran.len(), 1, "round {step}: the survivor ran {s} {} times", ran.len());
        }
        assert_same_outputs(&out, &clean);
        assert_eq!(recordings_with_the_report(&out).len(), 1, "one whole recording of the case in {}", out.display());
        hosts.kill_all("survivor");
        let _ = survivor.wait();
        eprintln!(
            "round {step}: killed {:.1} s into the round, case done {:.1} s after the kill",
            (killed_at - round).as_secs_f64(),
            killed_at.elapsed().as_secs_f64()
        );
    }
    eprintln!("total: {:.1} s", started.elapsed().as_secs_f64());
}
