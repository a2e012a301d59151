//! A cohort across three machines: a coordinator host and two worker hosts, each a network
//! namespace of its own joined by veth links (no shared loopback; DDS discovery by
//! multicast over the virtual Ethernet). Four small cases; one worker is killed with
//! SIGKILL (every process on its host) in the middle of a case. Every case must still be
//! finished, exactly once, by the surviving worker, and recorded beside its files.

use std::fs;
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

mod common;
#[path = "common/faults.rs"]
#[allow(dead_code)] // shared with the fault tests; this one uses a part
mod faults;
#[path = "common/hosts.rs"]
mod hosts;
use common::valvetrack;
use faults::{bin_dir, case_id, quick_params, recordings_with_the_report, small_case};
use hosts::Hosts;

/// Collects a child's stderr lines (node logs go there) on a thread.
fn lines_of(child: &mut Child, tag: &'static str) -> mpsc::Receiver<String> {
    let (tx, rx) = mpsc::channel();
    let stderr = child.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            eprintln!("[{tag}] {line}");
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

#[test]
fn a_cohort_on_three_hosts_finishes_every_case_once_when_a_worker_is_killed() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: Vec<PathBuf> = (0..4).map(|k| small_case(&tmp.path().join(format!("case{k}")), 21 + k)).collect();
    let params = quick_params(tmp.path());
    let out = tmp.path().join("out");
    let hosts = Hosts::new(&["coord", "w1", "w2"]);
    let domain = (100 + std::process::id() % 100).to_string();

    let mut workers: Vec<Child> = ["w1", "w2"]
        .iter()
        .map(|w| {
            let mut cmd = hosts.command(w, env!("CARGO_BIN_EXE_valvetrack"));
            cmd.args(["launch", "launch_configs/worker.yaml", "--namespace", &format!("/vt/{w}")])
                .args(["--set", &format!("ingest.worker_name={w}"), "--set", "ingest.heartbeat_period_s=0.3"])
                .env("ROS_DOMAIN_ID", &domain)
                .env("VALVETRACK_NODE_DIR", bin_dir())
                .current_dir(env!("CARGO_MANIFEST_DIR"))
                .stdout(Stdio::null())
                .stderr(Stdio::null());
            Hosts::spawn(&mut cmd)
        })
        .collect();

    let case_list =
        format!("[{}]", cases.iter().map(|c| format!("{:?}", c.display().to_string())).collect::<Vec<_>>().join(", "));
    let mut coord_cmd = hosts.command("coord", bin_dir().join("vt-coordinator").to_str().unwrap());
    coord_cmd
        .args(["--ros-args", "-r", "__ns:=/vt", "-p", &format!("cases:={case_list}")])
        .args(["-p", &format!("out:={}", out.display()), "-p", &format!("params:={}", params.display())])
        .args(["-p", "worker_timeout_s:=3.0", "-p", "max_cases_per_worker:=1", "-p", "wait_for_workers_s:=60.0"])
        .env("ROS_DOMAIN_ID", &domain)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    let mut coordinator = Hosts::spawn(&mut coord_cmd);
    let log = lines_of(&mut coordinator, "coordinator");

    // Kill the first worker that starts a case, 2 s into it (before that case can have
    // finished); whichever was discovered first, the other must then finish everything.
    let start = Instant::now();
    let mut seen = Vec::new();
    let (killed_case, killed, survivor) = loop {
        let line = log.recv_timeout(Duration::from_secs(120)).expect("the coordinator hands out a case within 2 min");
        seen.push(line.clone());
        let Some(rest) = line.split("case ").nth(1) else { continue };
        let Some(k) = ["w1", "w2"].iter().position(|w| line.contains(&format!("→ {w} "))) else { continue };
        std::thread::sleep(Duration::from_secs(2));
        hosts.kill_all(["w1", "w2"][k]);
        break (rest.split_whitespace().next().unwrap().to_string(), k, ["w2", "w1"][k]);
    };
    let _ = workers[killed].wait();

    let status = loop {
        if let Some(status) = coordinator.try_wait().unwrap() {
            break status;
        }
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "the cohort did not finish within 5 min:\n{}",
            seen.join("\n")
        );
        while let Ok(line) = log.try_recv() {
            seen.push(line);
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    while let Ok(line) = log.recv_timeout(Duration::from_millis(500)) {
        seen.push(line);
    }
    let _ = workers[1 - killed].kill();
    let _ = workers[1 - killed].wait();
    assert!(status.success(), "coordinator failed:\n{}", seen.join("\n"));

    // The killed worker was lost and its case went back to the queue, then ran on the survivor.
    let lost = format!("worker {} lost", ["w1", "w2"][killed]);
    assert!(seen.iter().any(|l| l.contains(&lost)), "{}", seen.join("\n"));
    for case in &cases {
        let id = case_id(case);
        let done: Vec<&String> = seen.iter().filter(|l| l.contains(&format!("case {id} done on"))).collect();
        assert_eq!(done.len(), 1, "case {id} must be reported exactly once:\n{}", seen.join("\n"));
        let on_survivor = format!("done on {survivor}");
        assert!(done[0].contains(&on_survivor) || id != killed_case, "{id} was killed, so {survivor} finished it");
        let report: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(out.join(&id).join("report.json")).unwrap()).unwrap();
        assert_eq!(report["case_id"], id.as_str());
        assert!(report.get("errors").is_none(), "{id}: {}", report["errors"]);
    }
    // Each case is recorded beside its files by the worker that ran it (worker.yaml's record
    // node): exactly one recording of a case holds its report, made on the worker that finished
    // it. The killed worker's partial recording of its case is left as it was, and the re-run
    // went into recording-2; that one audits clean.
    for case in &cases {
        let id = case_id(case);
        let whole = recordings_with_the_report(&out.join(&id));
        assert_eq!(whole.len(), 1, "{id}: one recording holds the report: {whole:?}");
        let rec = vt_record::Recording::open(&whole[0]).unwrap();
        assert_eq!(rec.info().unwrap().case_ids, [id.clone()]);
        if id == killed_case {
            let worker = format!("/vt/{survivor}/");
            assert!(rec.messages().all(|m| m.unwrap().topic.starts_with(&worker)), "{id}: recorded by {survivor}");
            let audit = valvetrack(&[&"audit", &whole[0]]);
            let said = format!("{}{}", String::from_utf8_lossy(&audit.stdout), String::from_utf8_lossy(&audit.stderr));
            assert!(audit.status.success(), "{said}");
        }
    }
    // And the cohort tables cover the four cases.
    let cohort: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("cohort.json")).unwrap()).unwrap();
    assert_eq!(cohort["cases"].as_array().unwrap().len(), 4);
}
