//! `valvetrack replay`: a recording back onto DDS.
//!
//! - The recorded inputs of an in-process run, replayed into a fresh graph of step nodes
//!   (launch_configs/replay_target.yaml), make the same files bit for bit (report.json without
//!   its wall times), and the fresh graph's own recording audits clean.
//! - Every message comes out with the recorded bytes at the recorded time since the first,
//!   divided by the rate, never early and late by at most its transfer (a record node as the
//!   listener: its log times are receive times).
//!
//! Each test runs its graph and replay on a network namespace of its own (tests/common/hosts.rs),
//! so no other test's graph hears them whatever its domain.

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

mod common;
#[path = "common/faults.rs"]
mod faults;
#[path = "common/hosts.rs"]
mod hosts;
use common::valvetrack;
use faults::{assert_same_outputs, bin_dir, quick_params, small_case, wait_exit, Lines};
use hosts::Hosts;

/// `valvetrack ARGS` on the test's host.
fn on_host(hosts: &Hosts, args: &[&dyn AsRef<std::ffi::OsStr>]) -> Command {
    let mut cmd = hosts.command("lab", &bin_dir().join("valvetrack").display().to_string());
    for a in args {
        cmd.arg(a);
    }
    cmd
}

fn spawn(hosts: &Hosts, args: &[&dyn AsRef<std::ffi::OsStr>], tag: &str) -> (Child, Lines) {
    let mut child = on_host(hosts, args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let lines = Lines::of(&mut child, tag);
    (child, lines)
}

fn output(hosts: &Hosts, args: &[&dyn AsRef<std::ffi::OsStr>]) -> Output {
    on_host(hosts, args).output().unwrap()
}

/// Stops a `valvetrack launch` child with SIGTERM (a clean stop: exit 128 + 15).
fn stop(mut graph: Child, log: &Lines) {
    faults::sh(&format!("kill -TERM {}", graph.id()));
    let status = wait_exit(&mut graph, Duration::from_secs(30), log);
    assert_eq!(status.code(), Some(143), "{}", log.all().join("\n"));
}

/// A recording of `case` run in-process (outputs in `out`, recording in `rec`).
fn recorded_run(manifest: &Path, params: &Path, out: &Path, rec: &Path) {
    let run =
        valvetrack(&[&"run", &manifest, &"--out", &out, &"--params", &params, &"--in-process", &"--record", &rec]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
}

fn wait_for_file(path: &Path, timeout: Duration, log: &Lines) {
    let start = std::time::Instant::now();
    while !path.exists() {
        assert!(start.elapsed() < timeout, "no {} within {timeout:?}:\n{}", path.display(), log.all().join("\n"));
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn a_replayed_recording_runs_the_case_again_on_a_fresh_graph() {
    let tmp = tempfile::tempdir().unwrap();
    let manifest = small_case(&tmp.path().join("case"), 5);
    let params = quick_params(tmp.path());
    let (first, rec) = (tmp.path().join("first"), tmp.path().join("first.rec"));
    recorded_run(&manifest, &params, &first, &rec);

    let (again, again_rec) = (tmp.path().join("again"), tmp.path().join("again.rec"));
    let target = Path::new(env!("CARGO_MANIFEST_DIR")).join("launch_configs/replay_target.yaml");
    let record_path = format!("record.path={}", again_rec.display());
    let hosts = Hosts::new(&["lab"]);
    // The file's domain 42; the replay is told it.
    let (graph, graph_log) = spawn(&hosts, &[&"launch", &target, &"--set", &record_path], "graph");
    let replay = output(
        &hosts,
        &[&"replay", &rec, &"--topics", &"inputs", &"--out", &again, &"--domain-id", &"42", &"--localhost-only"],
    );
    let replay_err = String::from_utf8_lossy(&replay.stderr).to_string();
    assert!(replay.status.success(), "replay: {replay_err}");
    // The inputs only: case/info, the two frames and the two segmentations.
    assert!(replay_err.contains("replaying 5 messages"), "{replay_err}");
    wait_for_file(&again.join("report.json"), Duration::from_secs(300), &graph_log);
    // report.json is written last; the record node writes the report once it arrives.
    graph_log.wait_for("the recorded report", Duration::from_secs(60), |l| {
        l.contains("[record]") && l.contains("case/report")
    });
    stop(graph, &graph_log);

    assert_same_outputs(&again, &first);
    let audit = valvetrack(&[&"audit", &again_rec]);
    let table = String::from_utf8_lossy(&audit.stdout);
    assert!(audit.status.success(), "{table}\n{}", String::from_utf8_lossy(&audit.stderr));
    assert!(table.contains("passed: every step re-computes bit for bit"), "{table}");
}

#[test]
fn replay_keeps_the_recorded_bytes_and_timing_at_the_rate() {
    let tmp = tempfile::tempdir().unwrap();
    let manifest = small_case(&tmp.path().join("case"), 6);
    let params = quick_params(tmp.path());
    let rec = tmp.path().join("run.rec");
    recorded_run(&manifest, &params, &tmp.path().join("out"), &rec);

    // The same messages 0.8 s apart (an in-process recording's times are close together).
    let spaced = tmp.path().join("spaced");
    let original = vt_record::Recording::open(&rec).unwrap();
    let mut writer = vt_record::RecordingWriter::create(&spaced, original.info().unwrap()).unwrap();
    let ids: Vec<_> = original
        .topics()
        .iter()
        .map(|t| writer.add_topic(&t.name, &t.type_name, &t.schema_text, &t.qos_yaml).unwrap())
        .collect();
    let mut sent: Vec<(String, Vec<u8>)> = Vec::new();
    for (i, m) in original.messages().enumerate() {
        let m = m.unwrap();
        let t = 1_000_000_000 + i as u64 * 800_000_000;
        writer.write(ids[m.topic_index], t, t, &m.data).unwrap();
        sent.push((m.topic.to_string(), m.data));
    }
    writer.finish().unwrap();
    assert!(sent.len() >= 12, "{}", sent.len());

    // A graph of one record node listens; every topic waits for it, then 2× speed.
    let listener = tmp.path().join("listener.yaml");
    let heard = tmp.path().join("heard");
    std::fs::write(
        &listener,
        format!(
            "name: listener\ndomain_id: 7\nlocalhost_only: true\nnamespace: /vt\nnodes:\n  - name: record\n    node: record\n    parameters: {{path: {:?}}}\n",
            heard.display().to_string()
        ),
    )
    .unwrap();
    let hosts = Hosts::new(&["lab"]);
    let (graph, graph_log) = spawn(&hosts, &[&"launch", &listener], "listener");
    let (mut replay, replay_log) = spawn(
        &hosts,
        &[&"replay", &spaced, &"--rate", &"2", &"--readers", &"1", &"--domain-id", &"7", &"--localhost-only"],
        "replay",
    );
    let status = wait_exit(&mut replay, Duration::from_secs(120), &replay_log);
    assert!(status.success(), "{}", replay_log.all().join("\n"));
    stop(graph, &graph_log);

    let heard = vt_record::Recording::open(&heard).unwrap();
    let got: Vec<(String, Vec<u8>, u64)> =
        heard.messages().map(|m| m.unwrap()).map(|m| (m.topic.to_string(), m.data, m.log_time_ns)).collect();
    let mut want_sorted: Vec<(String, Vec<u8>)> = sent.clone();
    let mut got_sorted: Vec<(String, Vec<u8>)> = got.iter().map(|(t, d, _)| (t.clone(), d.clone())).collect();
    want_sorted.sort();
    got_sorted.sort();
    assert!(got_sorted == want_sorted, "the listener heard other messages or bytes than the recording holds");
    // Each message at its recorded offset / 2 (0.4 s apart) from the first: never early, and late by
    // at most its transfer (heard = reassembled: a 35 MB tracking result takes ~0.4 s on a loaded
    // machine) and some scheduling noise. At the recorded speed the 12th would come 4.4 s late.
    let first = got.iter().map(|g| g.2).min().unwrap();
    for (topic, data, at) in &got {
        let index = sent.iter().position(|(t, d)| t == topic && d == data).unwrap();
        let offset = (at - first) as f64 * 1e-9;
        let planned = index as f64 * 0.4;
        let transfer = data.len() as f64 / 50e6;
        assert!(
            offset > planned - 0.15 && offset < planned + 0.3 + transfer,
            "{topic}: heard at +{offset:.3} s, planned +{planned:.3} s ({} bytes)",
            data.len()
        );
    }
}

#[test]
fn replay_names_what_is_wrong() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = valvetrack(&[&"replay", &tmp.path().join("nothing")]);
    let err = String::from_utf8_lossy(&missing.stderr);
    assert!(!missing.status.success() && err.contains("opening the recording"), "{err}");

    let manifest = small_case(&tmp.path().join("case"), 7);
    let params = quick_params(tmp.path());
    let rec = tmp.path().join("run.rec");
    recorded_run(&manifest, &params, &tmp.path().join("out"), &rec);
    let bad_topic = valvetrack(&[&"replay", &rec, &"--topics", &"progress"]);
    let err = String::from_utf8_lossy(&bad_topic.stderr);
    assert!(err.contains("`progress` is not a recorded valvetrack topic"), "{err}");
    // Nobody listens: the replay gives up after --timeout naming the topic and its consumers.
    let hosts = Hosts::new(&["lab"]);
    let lonely =
        output(&hosts, &[&"replay", &rec, &"--topics", &"case/open_frame", &"--timeout", &"2", &"--localhost-only"]);
    let err = String::from_utf8_lossy(&lonely.stderr);
    assert!(!lonely.status.success(), "{err}");
    assert!(
        err.contains("no readers within 2 s for case/open_frame (0 of 2: the register, strain or inspect node)"),
        "{err}"
    );
}
