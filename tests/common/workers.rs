//! A worker graph (launch_configs/worker.yaml) and a coordinator on test hosts, shared by the
//! fault tests that run a cohort across hosts (needs the `faults` and `hosts` modules beside it).

use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};

use super::faults::{bin_dir, Lines};
use super::hosts::Hosts;

/// `valvetrack launch worker.yaml` on `host` as worker `name` (namespace /vt/NAME, heartbeats every
/// 0.3 s) on `domain`, with its output collected under the tag `name`.
pub fn worker(hosts: &Hosts, host: &str, name: &str, domain: &str) -> (Child, Lines) {
    let mut cmd = hosts.command(host, env!("CARGO_BIN_EXE_valvetrack"));
    cmd.args(["launch", "launch_configs/worker.yaml", "--namespace", &format!("/vt/{name}")])
        .args(["--set", &format!("ingest.worker_name={name}"), "--set", "ingest.heartbeat_period_s=0.3"])
        .env("ROS_DOMAIN_ID", domain)
        .env("VALVETRACK_NODE_DIR", bin_dir())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = Hosts::spawn(&mut cmd);
    let lines = Lines::of(&mut child, name);
    (child, lines)
}

/// The coordinator on host `coord` (namespace /vt) for `cases` into `out` with `params` on
/// `domain`, waiting up to 60 s for a first worker, with more `-p name:=value` settings
/// (`worker_timeout_s`, `out_per_case`, `resume`, …); its output is collected under `tag`.
pub fn coordinator(
    hosts: &Hosts,
    cases: &[PathBuf],
    (out, params): (&Path, &Path),
    domain: &str,
    settings: &[&str],
    tag: &str,
) -> (Child, Lines) {
    let list = cases.iter().map(|c| format!("{:?}", c.display().to_string())).collect::<Vec<_>>().join(", ");
    let mut cmd = hosts.command("coord", bin_dir().join("vt-coordinator").to_str().unwrap());
    cmd.args(["--ros-args", "-r", "__ns:=/vt", "-p", &format!("cases:=[{list}]")])
        .args(["-p", &format!("out:={}", out.display()), "-p", &format!("params:={}", params.display())])
        .args(["-p", "wait_for_workers_s:=60.0"])
        .args(settings.iter().flat_map(|s| ["-p", s]))
        .env("ROS_DOMAIN_ID", domain)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    let mut child = Hosts::spawn(&mut cmd);
    let lines = Lines::of(&mut child, tag);
    (child, lines)
}
