//! `valvetrack launch`: exit codes (0 success, 1 a node failed, 2 a bad launch file), prefixed output, and
//! SIGTERM sent to the launcher stopping the graph. The nodes are shell scripts named like the node binaries.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

mod common;
use common::valvetrack;

/// Writes executable scripts named like node binaries into `dir`.
fn fake_nodes(dir: &Path, scripts: &[(&str, &str)]) {
    use std::os::unix::fs::PermissionsExt;
    for (binary, body) in scripts {
        let path = dir.join(binary);
        std::fs::write(&path, format!("#!/bin/sh\n{body}")).unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
}

fn write_launch_file(dir: &Path, nodes: &str) -> std::path::PathBuf {
    write_launch_file_with_timeout(dir, nodes, 0.5)
}

fn write_launch_file_with_timeout(dir: &Path, nodes: &str, stop_timeout_s: f64) -> std::path::PathBuf {
    let path = dir.join("graph.yaml");
    let text = format!("name: cli\ndomain_id: 3\nstop_timeout_s: {stop_timeout_s}\nnodes:\n{nodes}");
    std::fs::write(&path, text).unwrap();
    path
}

/// Shell lines that write the script's pid to NAME.pid beside it.
fn pid_file(name: &str) -> String {
    format!("echo $$ > \"$(dirname \"$0\")/{name}.pid\"\n")
}

const WAITER: &str = "trap 'echo got TERM; exit 0' TERM\necho ready\nwhile :; do sleep 0.05; done\n";
const IGNORER: &str = "trap '' TERM\necho ready\nwhile :; do sleep 0.05; done\n";

/// A running launcher, its stdout lines as they come, and the pids the nodes wrote.
struct Running {
    child: std::process::Child,
    lines: mpsc::Receiver<String>,
    seen: Vec<String>,
}

impl Running {
    fn start(mut cmd: Command) -> Running {
        let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        let (tx, lines) = mpsc::channel();
        let stdout = child.stdout.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                let _ = tx.send(line);
            }
        });
        Running { child, lines, seen: Vec::new() }
    }

    /// Waits (at most 10 s) for each of `wanted` on stdout.
    fn wait_for(&mut self, wanted: &[&str]) {
        while !wanted.iter().all(|w| self.seen.iter().any(|l| l == w)) {
            let line = self.lines.recv_timeout(Duration::from_secs(10));
            self.seen.push(line.unwrap_or_else(|_| panic!("{wanted:?} not seen; got {:?}", self.seen)));
        }
    }

    fn signal(&self, signal: &str) {
        assert!(Command::new("kill").arg(signal).arg(self.child.id().to_string()).status().unwrap().success());
    }

    /// Waits (at most `limit`) for the launcher to exit; its status, all stdout lines and stderr.
    fn finish(mut self, limit: Duration) -> (std::process::ExitStatus, Vec<String>, String) {
        let t0 = Instant::now();
        let status = loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                break status;
            }
            assert!(t0.elapsed() < limit, "the launcher did not exit within {limit:?}");
            std::thread::sleep(Duration::from_millis(10));
        };
        self.seen.extend(self.lines.iter());
        let stderr = std::io::read_to_string(self.child.stderr.take().unwrap()).unwrap();
        (status, self.seen, stderr)
    }
}

fn read_pid(dir: &Path, name: &str) -> u32 {
    std::fs::read_to_string(dir.join(format!("{name}.pid"))).unwrap().trim().parse().unwrap()
}

/// The process has ended: gone, or a zombie waiting for its new parent (init) to reap it.
fn ended(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Err(_) => true,
        Ok(stat) => stat.rsplit_once(") ").is_some_and(|(_, rest)| rest.starts_with('Z')),
    }
}

fn launch(dir: &Path, file: &Path, extra: &[&str]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_valvetrack"));
    cmd.arg("--quiet").arg("launch").arg(file).args(extra).env("VALVETRACK_NODE_DIR", dir);
    cmd
}

#[test]
fn a_bad_launch_file_exits_2_naming_the_node_and_the_known_kinds() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_launch_file(tmp.path(), "  - {name: seg, node: segmenter}\n");
    let run = valvetrack(&[&"launch", &file]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("graph.yaml: node `seg`: unknown node kind `segmenter`; known kinds: ingest,"), "{stderr}");
}

#[test]
fn a_bad_set_exits_2_listing_the_known_parameters() {
    let tmp = tempfile::tempdir().unwrap();
    let file = write_launch_file(tmp.path(), "  - {name: w, node: ingest}\n");
    let run = valvetrack(&[&"launch", &file, &"--set", &"w.max_case=2"]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("unknown parameter `max_case`") && stderr.contains("max_cases, heartbeat_period_s"),
        "{stderr}"
    );
}

#[test]
fn shipped_launch_files_need_the_node_binaries_and_say_where_they_looked() {
    let tmp = tempfile::tempdir().unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("launch_configs/worker.yaml");
    let run = launch(tmp.path(), &file, &[]).output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("binary `vt-ingest` not found") && stderr.contains(&tmp.path().display().to_string()),
        "{stderr}"
    );
}

#[test]
fn a_graph_that_succeeds_exits_0_with_prefixed_output_and_set_values_on_the_command_line() {
    let tmp = tempfile::tempdir().unwrap();
    fake_nodes(tmp.path(), &[("vt-ingest", "echo \"$* domain=$ROS_DOMAIN_ID\"\n")]);
    let file = write_launch_file(tmp.path(), "  - {name: w, node: ingest}\n");
    let run = launch(tmp.path(), &file, &["--set", "w.max_cases=2"]).output().unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert_eq!(run.status.code(), Some(0), "{}", String::from_utf8_lossy(&run.stderr));
    assert_eq!(stdout, "[w] --ros-args -r __node:=w -r __ns:=/ -p max_cases:=2 domain=3\n");
}

#[test]
fn a_failed_node_exits_1_naming_the_node_and_its_status() {
    let tmp = tempfile::tempdir().unwrap();
    fake_nodes(tmp.path(), &[("vt-ingest", "exit 0\n"), ("vt-fesim", "exit 3\n")]);
    let file = write_launch_file(
        tmp.path(),
        "  - {name: w, node: ingest}\n  - {name: sim, node: fesim, restart: {policy: on-failure, max_restarts: 1, delay_s: 0}}\n",
    );
    let run = launch(tmp.path(), &file, &[]).output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("error: node `sim` failed (vt-fesim, exit code 3 after 1 restart)"), "{stderr}");
    assert!(!stderr.contains("node `w` failed"), "{stderr}");
}

#[test]
fn sigterm_to_the_launcher_is_forwarded_and_the_graph_stops_leaving_no_process() {
    let tmp = tempfile::tempdir().unwrap();
    let (waiter, ignorer) = (format!("{}{WAITER}", pid_file("sim")), format!("{}{IGNORER}", pid_file("reg")));
    fake_nodes(tmp.path(), &[("vt-fesim", &waiter), ("vt-register", &ignorer)]);
    let file = write_launch_file(tmp.path(), "  - {name: sim, node: fesim}\n  - {name: reg, node: register}\n");
    let mut running = Running::start(launch(tmp.path(), &file, &[]));
    running.wait_for(&["[sim] ready", "[reg] ready"]);
    let pids = [read_pid(tmp.path(), "sim"), read_pid(tmp.path(), "reg")];

    let t0 = Instant::now();
    running.signal("-TERM");
    let (status, lines, stderr) = running.finish(Duration::from_secs(5));
    let elapsed = t0.elapsed();
    // 128 + 15: stopped by SIGTERM, no node failed.
    assert_eq!(status.code(), Some(143), "{stderr}");
    assert!(lines.contains(&"[sim] got TERM".to_string()), "SIGTERM forwarded: {lines:?}");
    assert!(
        stderr.contains("[launch] node `reg` still running after") && stderr.contains("stopped by SIGTERM"),
        "{stderr}"
    );
    // The SIGTERM-ignoring node needed the SIGKILL after stop_timeout_s = 0.5 s.
    assert!(elapsed >= Duration::from_millis(500) && elapsed < Duration::from_secs(3), "{elapsed:?}");
    for pid in pids {
        assert!(!Path::new(&format!("/proc/{pid}")).exists(), "node process {pid} survived the launcher");
    }
}

#[test]
fn a_second_signal_skips_the_stop_timeout() {
    let tmp = tempfile::tempdir().unwrap();
    // Ignores the forwarded SIGINT as well: only the SIGKILL ends it.
    fake_nodes(tmp.path(), &[("vt-register", &IGNORER.replace("trap '' TERM", "trap '' TERM INT"))]);
    let file = write_launch_file_with_timeout(tmp.path(), "  - {name: reg, node: register}\n", 20.0);
    let mut running = Running::start(launch(tmp.path(), &file, &[]));
    running.wait_for(&["[reg] ready"]);
    let t0 = Instant::now();
    running.signal("-INT");
    std::thread::sleep(Duration::from_millis(300));
    running.signal("-INT");
    let (status, _, stderr) = running.finish(Duration::from_secs(10));
    // 128 + 2; well before the 20 s stop timeout.
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(t0.elapsed() < Duration::from_secs(3), "{:?}", t0.elapsed());
    assert!(stderr.contains("second signal: killing the remaining nodes"), "{stderr}");
}

#[test]
fn a_launcher_killed_with_sigkill_takes_its_nodes_along() {
    let tmp = tempfile::tempdir().unwrap();
    fake_nodes(tmp.path(), &[("vt-fesim", &format!("{}{WAITER}", pid_file("sim")))]);
    let file = write_launch_file(tmp.path(), "  - {name: sim, node: fesim}\n");
    let mut running = Running::start(launch(tmp.path(), &file, &[]));
    running.wait_for(&["[sim] ready"]);
    let pid = read_pid(tmp.path(), "sim");
    running.signal("-KILL");
    let (status, _, _) = running.finish(Duration::from_secs(5));
    assert_eq!(std::os::unix::process::ExitStatusExt::signal(&status), Some(9));
    // The node got SIGTERM (PR_SET_PDEATHSIG) when the launcher died, and ended.
    let t0 = Instant::now();
    while !ended(pid) {
        assert!(t0.elapsed() < Duration::from_secs(3), "node {pid} outlived its launcher");
        std::thread::sleep(Duration::from_millis(10));
    }
}
