//! A cohort across three machines: a coordinator host and two worker hosts, each a network
//! namespace of its own joined by veth links (no shared loopback; DDS discovery by
//! multicast over the virtual Ethernet). Four small cases; one worker is killed with
//! SIGKILL (every process on its host) in the middle of a case. Every case must still be
//! finished, exactly once, by the surviving worker.

use std::fs;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

mod common;
#[path = "common/hosts.rs"]
mod hosts;
use common::{valvetrack, QUICK};
use hosts::Hosts;

fn bin_dir() -> PathBuf {
    Path::new(env!("CARGO_BIN_EXE_valvetrack")).parent().unwrap().to_path_buf()
}

fn small_case(dir: &Path, seed: u32) -> PathBuf {
    let out = valvetrack(&[&"phantom", &"--size", &"small", &"--seed", &seed.to_string(), &"--out", &dir]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    dir.join("case.yaml")
}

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
    let params = tmp.path().join("quick.json");
    fs::write(&params, QUICK).unwrap();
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
    // And the cohort tables cover the four cases.
    let cohort: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("cohort.json")).unwrap()).unwrap();
    assert_eq!(cohort["cases"].as_array().unwrap().len(), 4);
}

fn case_id(manifest: &Path) -> String {
    let text = fs::read_to_string(manifest).unwrap();
    let line = text.lines().find(|l| l.starts_with("case_id:")).unwrap();
    line.trim_start_matches("case_id:").trim().trim_matches('"').to_string()
}
