//! A worker graph (launch_configs/worker.yaml) on a test host, shared by the fault tests that
//! run a cohort across hosts (needs the `faults` and `hosts` modules beside it).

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
