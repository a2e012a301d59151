//! The supervisor with fake node binaries: small shell scripts named like the node binaries in a temporary
//! directory (GraphOptions::node_dir), each with one behaviour.

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use vt_launch::{CaptureSink, Graph, GraphOptions, LaunchError, LaunchFile, NodeExit, StopReason, Stream};

/// Prints its arguments and environment, one line to stderr, and exits 0.
const PRINTER: &str = r#"echo "args: $*"
echo "domain=$ROS_DOMAIN_ID localhost=$ROS_LOCALHOST_ONLY extra=$VT_EXTRA"
echo "to stderr" >&2
printf 'no newline at the end'
"#;
/// Exits 3.
const EXIT3: &str = "echo failing\nexit 3\n";
/// Runs until SIGTERM, then says so and exits 0.
const TERM_WAITER: &str = "trap 'echo got TERM; exit 0' TERM\necho ready\nwhile :; do sleep 0.05; done\n";
/// Ignores SIGTERM: only SIGKILL ends it.
const TERM_IGNORER: &str = "trap '' TERM\necho ready\nwhile :; do sleep 0.05; done\n";
/// Fails on its first two runs (a counter file beside it), succeeds on the third.
const CRASH_TWICE: &str = r#"d=$(dirname "$0"); n=$(cat "$d/runs" 2>/dev/null || echo 0); n=$((n+1)); echo $n > "$d/runs"
if [ $n -le 2 ]; then echo "crash $n"; exit 1; fi
echo "ok on run $n"
"#;
/// Waits a little and exits with $COORD_EXIT.
const COORDINATOR: &str = "sleep 0.3\necho done\nexit $COORD_EXIT\n";

fn fake_nodes(scripts: &[(&str, &str)]) -> tempfile::TempDir {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    for (binary, body) in scripts {
        let path = dir.path().join(binary);
        std::fs::write(&path, format!("#!/bin/sh\n{body}")).unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    dir
}

fn options(dir: &Path, sink: &Arc<CaptureSink>) -> GraphOptions {
    GraphOptions { sink: sink.clone(), node_dir: Some(dir.to_path_buf()), ..GraphOptions::default() }
}

fn launch_file(nodes: &str) -> LaunchFile {
    let text = format!(
        "name: test\ndomain_id: 17\nlocalhost_only: true\nnamespace: /vt\nstop_timeout_s: 0.5\nnodes:\n{nodes}"
    );
    LaunchFile::from_str(&text, "test.yaml").unwrap()
}

/// Waits (at most 10 s) until `sink` holds every line of `wanted`.
fn wait_for_lines(sink: &CaptureSink, wanted: &[&str]) {
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline {
        let have = sink.stream(Stream::Stdout);
        if wanted.iter().all(|w| have.iter().any(|l| l == w)) {
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    panic!("lines {wanted:?} not seen; got {:?}", sink.lines());
}

/// No process with this pid and none in its group, now.
fn dead_now(pid: u32) -> bool {
    let dead = |target: i32| {
        let result = unsafe { libc::kill(target, 0) };
        result == -1 && std::io::Error::last_os_error().raw_os_error() == Some(libc::ESRCH)
    };
    dead(pid as i32) && dead(-(pid as i32))
}

/// No process with this pid and none left in its group, not even a zombie: the supervisor reaps the node and,
/// as the subreaper, the children it left behind.
fn gone(pid: u32) -> bool {
    let dead = dead_now(pid);
    if !dead {
        eprintln!("pid {pid}: group members left: {:?}", group_members(pid));
    }
    dead
}

/// Pids of the processes whose command line mentions `dir` (a zombie has an empty one, but none is left).
fn running_from(dir: &Path) -> Vec<String> {
    let needle = dir.display().to_string();
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        if let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) {
            if String::from_utf8_lossy(&cmdline).contains(&needle) {
                out.push(entry.file_name().to_string_lossy().into_owned());
            }
        }
    }
    out
}

/// `pid state` of the processes in group `pgid`, from /proc.
fn group_members(pgid: u32) -> Vec<String> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        if let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) {
            let after = stat.rsplit_once(") ").map(|(_, a)| a).unwrap_or("");
            let fields: Vec<&str> = after.split_whitespace().collect();
            if fields.get(2) == Some(&pgid.to_string().as_str()) {
                out.push(format!("{} {}", entry.file_name().to_string_lossy(), fields[0]));
            }
        }
    }
    out
}

#[test]
fn output_is_prefixed_by_stream_and_every_exit_status_is_recorded() {
    let dir = fake_nodes(&[("vt-ingest", PRINTER), ("vt-medial-node", EXIT3)]);
    let sink = CaptureSink::new();
    let file = launch_file(
        "  - {name: ingest, node: ingest, parameters: {worker_name: w1}}\n  - {name: medial, node: medial}\n",
    );
    let mut opts = options(dir.path(), &sink);
    opts.extra_env.push(("VT_EXTRA".into(), "yes".into()));
    let graph = Graph::start(&file, opts).unwrap();
    assert_eq!(graph.domain_id(), 17);
    let outcome = graph.wait();

    let stdout = sink.stream(Stream::Stdout);
    let expected_args = "[ingest] args: --ros-args -r __node:=ingest -r __ns:=/vt -p worker_name:=w1";
    let ingest: Vec<_> = stdout.iter().filter(|l| l.starts_with("[ingest]")).collect();
    assert_eq!(ingest, [expected_args, "[ingest] domain=17 localhost=1 extra=yes", "[ingest] no newline at the end"]);
    assert!(stdout.contains(&"[medial] failing".to_string()), "{stdout:?}");
    assert!(sink.stream(Stream::Stderr).contains(&"[ingest] to stderr".to_string()));
    assert!(sink.stream(Stream::Stderr).contains(&"[launch] node `medial` ended (exit code 3)".to_string()));

    assert_eq!(outcome.reason, StopReason::AllEnded);
    let ingest = outcome.node("ingest").unwrap();
    assert_eq!(
        (ingest.exit, ingest.restarts, ingest.failed, ingest.stopped_by_us),
        (NodeExit::Code(0), 0, false, false)
    );
    let medial = outcome.node("medial").unwrap();
    assert_eq!((medial.exit, medial.failed), (NodeExit::Code(3), true));
    assert_eq!(medial.binary, "vt-medial-node");
    assert!(!outcome.success());
    assert_eq!(outcome.failures().map(|n| n.name.as_str()).collect::<Vec<_>>(), ["medial"]);
}

#[test]
fn on_failure_restarts_after_the_delay_until_the_node_succeeds() {
    let dir = fake_nodes(&[("vt-strain-node", CRASH_TWICE)]);
    let sink = CaptureSink::new();
    let file =
        launch_file("  - {name: strain, node: strain, restart: {policy: on-failure, max_restarts: 3, delay_s: 0.2}}\n");
    let t0 = Instant::now();
    let outcome = Graph::start(&file, options(dir.path(), &sink)).unwrap().wait();
    let elapsed = t0.elapsed();
    let strain = outcome.node("strain").unwrap();
    assert_eq!((strain.exit, strain.restarts, strain.failed), (NodeExit::Code(0), 2, false));
    assert!(outcome.success());
    assert_eq!(sink.stream(Stream::Stdout), ["[strain] crash 1", "[strain] crash 2", "[strain] ok on run 3"]);
    let stderr = sink.stream(Stream::Stderr);
    assert!(
        stderr.contains(&"[launch] node `strain` ended (exit code 1); restart 1 of 3 in 0.2 s".to_string()),
        "{stderr:?}"
    );
    assert!(
        stderr.contains(&"[launch] node `strain` ended (exit code 1); restart 2 of 3 in 0.2 s".to_string()),
        "{stderr:?}"
    );
    assert!(stderr.contains(&"[launch] node `strain` restarted (restart 2)".to_string()), "{stderr:?}");
    assert!(elapsed >= Duration::from_millis(400), "two restart delays of 0.2 s: {elapsed:?}");
    assert!(elapsed < Duration::from_secs(5), "{elapsed:?}");
}

#[test]
fn restarts_stop_at_max_restarts_and_always_restarts_clean_exits_too() {
    let dir = fake_nodes(&[("vt-medial-node", EXIT3), ("vt-ingest", "echo run\n")]);
    let sink = CaptureSink::new();
    let file = launch_file(concat!(
        "  - {name: medial, node: medial, restart: {policy: on-failure, max_restarts: 2, delay_s: 0}}\n",
        "  - {name: ingest, node: ingest, restart: {policy: always, max_restarts: 1, delay_s: 0}}\n",
        "  - {name: ingest_once, node: ingest, restart: {policy: on-failure, max_restarts: 5, delay_s: 0}}\n",
    ));
    let graph = Graph::start(&file, options(dir.path(), &sink)).unwrap();
    let outcome = graph.wait();
    let medial = outcome.node("medial").unwrap();
    assert_eq!((medial.exit, medial.restarts, medial.failed), (NodeExit::Code(3), 2, true));
    let ingest = outcome.node("ingest").unwrap();
    assert_eq!((ingest.exit, ingest.restarts, ingest.failed), (NodeExit::Code(0), 1, false));
    assert_eq!(outcome.node("ingest_once").unwrap().restarts, 0, "on-failure does not restart a clean exit");
    let stdout = sink.stream(Stream::Stdout);
    assert_eq!(stdout.iter().filter(|l| *l == "[medial] failing").count(), 3);
    assert_eq!(stdout.iter().filter(|l| *l == "[ingest] run").count(), 2);
    assert_eq!(stdout.iter().filter(|l| *l == "[ingest_once] run").count(), 1);
}

#[test]
fn a_stops_graph_node_ends_the_graph_and_its_exit_status_decides_success() {
    for (code, success) in [("0", true), ("5", false)] {
        let dir = fake_nodes(&[("vt-fesim", TERM_WAITER), ("vt-coordinator", COORDINATOR)]);
        let sink = CaptureSink::new();
        let file = launch_file(
            "  - {name: fesim, node: fesim}\n  - {name: coordinator, node: coordinator, stops_graph: true}\n",
        );
        let mut opts = options(dir.path(), &sink);
        opts.extra_env.push(("COORD_EXIT".into(), code.into()));
        let graph = Graph::start(&file, opts).unwrap();
        let pids = graph.started_pids();
        let outcome = graph.wait();
        assert_eq!(outcome.reason, StopReason::NodeEnded("coordinator".into()));
        let coordinator = outcome.node("coordinator").unwrap();
        assert_eq!(coordinator.exit, NodeExit::Code(code.parse().unwrap()));
        assert_eq!((coordinator.failed, coordinator.stopped_by_us), (!success, false));
        // The other node was stopped by SIGTERM and exited 0 from its trap: not a failure.
        let fesim = outcome.node("fesim").unwrap();
        assert_eq!((fesim.exit, fesim.stopped_by_us, fesim.failed), (NodeExit::Code(0), true, false));
        assert!(sink.stream(Stream::Stdout).contains(&"[fesim] got TERM".to_string()));
        assert_eq!(outcome.success(), success);
        assert_eq!(pids.len(), 2);
        assert!(pids.iter().all(|(_, pid)| gone(*pid)), "{pids:?}");
    }
}

#[test]
fn stop_kills_a_child_that_ignores_sigterm_after_the_stop_timeout_and_leaves_nothing_behind() {
    let dir = fake_nodes(&[("vt-register", TERM_IGNORER), ("vt-fesim", TERM_WAITER)]);
    let sink = CaptureSink::new();
    let file = launch_file("  - {name: register, node: register}\n  - {name: fesim, node: fesim}\n");
    let graph = Graph::start(&file, options(dir.path(), &sink)).unwrap();
    wait_for_lines(&sink, &["[register] ready", "[fesim] ready"]);
    let pids = graph.started_pids();
    assert!(pids.iter().all(|(_, pid)| !dead_now(*pid)), "both run before the stop");
    let t0 = Instant::now();
    graph.stop();
    let outcome = graph.wait();
    let elapsed = t0.elapsed();
    // stop_timeout_s is 0.5: SIGKILL comes after it, and promptly.
    assert!(elapsed >= Duration::from_millis(500) && elapsed < Duration::from_millis(2500), "{elapsed:?}");
    assert_eq!(outcome.reason, StopReason::Requested);
    let register = outcome.node("register").unwrap();
    assert_eq!(
        (register.exit, register.stopped_by_us, register.failed),
        (NodeExit::Signal(libc::SIGKILL), true, false)
    );
    assert_eq!(outcome.node("fesim").unwrap().exit, NodeExit::Code(0));
    assert!(outcome.success(), "a node ended by our own stop has not failed");
    assert!(sink.stream(Stream::Stderr).iter().any(|l| l.starts_with("[launch] node `register` still running after")));
    assert!(pids.iter().all(|(_, pid)| gone(*pid)), "no node and none of its children survive: {pids:?}");
}

#[test]
fn dropping_a_graph_stops_it() {
    let dir = fake_nodes(&[("vt-fesim", TERM_WAITER)]);
    let sink = CaptureSink::new();
    let graph = Graph::start(&launch_file("  - {name: fesim, node: fesim}\n"), options(dir.path(), &sink)).unwrap();
    wait_for_lines(&sink, &["[fesim] ready"]);
    let pids = graph.started_pids();
    drop(graph);
    assert!(pids.iter().all(|(_, pid)| gone(*pid)), "{pids:?}");
    assert!(sink.stream(Stream::Stdout).contains(&"[fesim] got TERM".to_string()));
}

#[test]
fn a_missing_binary_names_it_and_where_it_looked_before_anything_starts() {
    let dir = fake_nodes(&[("vt-fesim", TERM_WAITER)]);
    let sink = CaptureSink::new();
    let file = launch_file("  - {name: fesim, node: fesim}\n  - {name: rec, node: record}\n");
    let err = Graph::start(&file, options(dir.path(), &sink)).err().unwrap();
    assert!(matches!(err, LaunchError::MissingBinary { .. }), "{err:?}");
    let text = err.to_string();
    assert!(
        text.contains("node `rec`: binary `vt-record-node` not found")
            && text.contains(&dir.path().display().to_string()),
        "{text}"
    );
    assert!(sink.lines().is_empty(), "nothing was started: {:?}", sink.lines());
}

#[test]
fn a_binary_that_cannot_be_executed_is_a_start_error_and_what_started_is_stopped() {
    let dir = fake_nodes(&[("vt-fesim", TERM_WAITER)]);
    std::fs::write(dir.path().join("vt-ingest"), "not executable").unwrap();
    let sink = CaptureSink::new();
    let file = launch_file("  - {name: fesim, node: fesim}\n  - {name: ingest, node: ingest}\n");
    let err = Graph::start(&file, options(dir.path(), &sink)).err().unwrap();
    assert!(matches!(err, LaunchError::Spawn { .. }), "{err:?}");
    assert!(err.to_string().contains("node `ingest`: cannot start"), "{err}");
    // fesim had started; it was stopped and reaped before `start` returned.
    let running = running_from(dir.path());
    assert!(running.is_empty(), "processes of the failed graph still running: {running:?}");
}
