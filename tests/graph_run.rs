//! The node graph equals the library: `valvetrack run` on the single-case graph (separate
//! node processes talking ROS 2 over DDS on loopback) gives the same report and the same
//! output files, bit for bit, as `valvetrack run --in-process`. And a coordinator alone on a
//! domain says so and stops instead of waiting forever.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use sha2::{Digest, Sha256};

mod common;
use common::{valvetrack, QUICK};

fn ok(args: &[&dyn AsRef<std::ffi::OsStr>]) -> String {
    let out = valvetrack(args);
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "stdout: {stdout}\nstderr: {}", String::from_utf8_lossy(&out.stderr));
    stdout
}

/// Relative path → SHA-256 of every file under `dir` except those that hold run times
/// (report.json and report.md, compared separately) and the recording (its timestamps).
fn file_hashes(dir: &Path) -> BTreeMap<PathBuf, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            let rel = path.strip_prefix(dir).unwrap().to_path_buf();
            if rel.starts_with("recording") || rel.starts_with("case") {
                continue;
            }
            if path.is_dir() {
                stack.push(path);
            } else if !matches!(rel.to_str(), Some("report.json" | "report.md")) {
                out.insert(rel, format!("{:x}", Sha256::digest(fs::read(&path).unwrap())));
            }
        }
    }
    out
}

fn report_without_timings(dir: &Path) -> serde_json::Value {
    let mut report: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    report.as_object_mut().unwrap().remove("timings_s");
    report
}

#[test]
fn the_graph_gives_the_report_and_files_of_the_in_process_run() {
    let tmp = tempfile::tempdir().unwrap();
    let case = tmp.path().join("case");
    ok(&[&"phantom", &"--size", &"small", &"--seed", &"3", &"--out", &case]);
    let params = tmp.path().join("quick.json");
    fs::write(&params, QUICK).unwrap();
    let (graph, library) = (tmp.path().join("graph"), tmp.path().join("library"));
    let manifest = case.join("case.yaml");
    ok(&[&"run", &manifest, &"--out", &graph, &"--params", &params]);
    ok(&[&"run", &manifest, &"--out", &library, &"--params", &params, &"--in-process"]);

    let report = report_without_timings(&library);
    assert!(report.get("errors").is_none(), "{}", report["errors"]);
    assert!(report["segmentation"]["proposed"]["msd_mm"].as_f64().unwrap() > 0.0);
    assert_eq!(report_without_timings(&graph), report);
    let (g, l) = (file_hashes(&graph), file_hashes(&library));
    assert!(l.len() > 20, "{l:?}");
    assert_eq!(g, l, "the graph's files differ from the in-process run's");
}

#[test]
fn a_coordinator_without_workers_stops_with_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let case = tmp.path().join("case");
    ok(&[&"phantom", &"--size", &"small", &"--seed", &"4", &"--out", &case]);
    let coordinator = Path::new(env!("CARGO_BIN_EXE_valvetrack")).with_file_name("vt-coordinator");
    // 200–209: apart from the other test of this binary (211–230), which runs at the same time and whose
    // worker this coordinator would otherwise take and then wait for once it is gone.
    let domain = 200 + std::process::id() % 10;
    let out = Command::new(coordinator)
        .args(["--ros-args", "-p", &format!("cases:=[{:?}]", case.join("case.yaml").display().to_string())])
        .args(["-p", "wait_for_workers_s:=2.0", "-p", &format!("out:={}", tmp.path().join("out").display())])
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains(&format!("no worker answered on domain {domain} within 2 s")), "{stderr}");
}

#[test]
fn a_case_over_its_time_is_cancelled_on_the_worker_and_given_up_after_three_attempts() {
    let tmp = tempfile::tempdir().unwrap();
    let case = tmp.path().join("case");
    ok(&[&"phantom", &"--size", &"small", &"--seed", &"6", &"--out", &case]);
    let params = tmp.path().join("quick.json");
    fs::write(&params, QUICK).unwrap();
    let domain = 230 - std::process::id() % 20;
    let out = Command::new(env!("CARGO_BIN_EXE_valvetrack"))
        .args(["launch", "launch_configs/cohort.yaml"])
        .args(["--set", &format!("coordinator.cases=[{:?}]", case.join("case.yaml").display().to_string())])
        .args(["--set", &format!("coordinator.out={}", tmp.path().join("out").display())])
        .args(["--set", &format!("coordinator.params={}", params.display())])
        .args(["--set", "coordinator.case_timeout_s=2.0"])
        .env("ROS_DOMAIN_ID", domain.to_string())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    let log = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert_eq!(out.status.code(), Some(1), "{log}");
    // The coordinator's timeout cancels the goal; the worker answers the cancel.
    assert!(log.contains("no result for case") && log.contains("within 2 s"), "{log}");
    assert!(log.contains("cancelled by the client"), "{log}");
    assert!(log.contains("gave up after 3 attempts"), "{log}");
    assert!(log.contains("node `coordinator` failed"), "{log}");
}
