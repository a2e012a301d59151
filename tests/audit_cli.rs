//! `valvetrack run --in-process` records the run; `valvetrack audit` re-computes every step
//! of the recording bit for bit, and names the step of a flipped byte, a re-sealed forgery,
//! and changed parameters.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Output;

use vt_msgs::{CaseInfo, StrainResult};

mod common;
use common::{valvetrack, QUICK};

fn text(run: &Output) -> (String, String) {
    (String::from_utf8_lossy(&run.stdout).to_string(), String::from_utf8_lossy(&run.stderr).to_string())
}

fn ok(run: &Output) -> String {
    let (stdout, stderr) = text(run);
    assert!(run.status.success(), "stdout: {stdout}\nstderr: {stderr}");
    stdout
}

fn failed(run: &Output) -> (String, String) {
    let (stdout, stderr) = text(run);
    assert_eq!(run.status.code(), Some(1), "stdout: {stdout}\nstderr: {stderr}");
    (stdout, stderr)
}

/// A row of the audit table.
#[derive(Debug)]
struct Row {
    step: String,
    topic: String,
    recorded: String,
    recomputed: String,
    verdict: String,
}

fn rows(table: &str) -> Vec<Row> {
    let steps = ["ingest", "direct", "medial", "fe", "tracking", "strain", "report"];
    table
        .lines()
        .filter_map(|line| {
            let words: Vec<&str> = line.split_whitespace().collect();
            (line.starts_with("  ") && words.len() >= 8 && steps.contains(&words[0])).then(|| Row {
                step: words[0].into(),
                topic: words[2].into(),
                recorded: words[3].into(),
                recomputed: words[4].into(),
                verdict: words[5..words.len() - 2].join(" "),
            })
        })
        .collect()
}

fn row<'a>(rows: &'a [Row], step: &str) -> &'a Row {
    rows.iter().find(|r| r.step == step).unwrap_or_else(|| panic!("no {step} row in {rows:?}"))
}

/// A copy of the recording with one topic's messages edited.
fn rewritten(src: &Path, dst: PathBuf, topic: &str, mut edit: impl FnMut(&mut Vec<u8>)) -> PathBuf {
    let mut edited = 0;
    vt_audit::rewrite_recording(src, &dst, |t, _, bytes| {
        if t == topic {
            edit(bytes);
            edited += 1;
        }
        Ok(())
    })
    .unwrap();
    assert_eq!(edited, 1, "{topic}");
    dst
}

/// The bytes of the one message on `topic`.
fn recorded_bytes(rec: &Path, topic: &str) -> Vec<u8> {
    let recording = vt_record::Recording::open(rec).unwrap();
    let mut found = recording.messages().map(|m| m.unwrap()).filter(|m| &*m.topic == topic);
    found.next().unwrap().data
}

/// Offset of the first recorded `exact.areal` value's bytes in a StrainResult's CDR.
fn areal_offset(bytes: &[u8]) -> (usize, f64) {
    let m: StrainResult = vt_msgs::decode(bytes).unwrap();
    let value = m.exact.areal[0];
    let pattern = value.to_le_bytes();
    let at = bytes.windows(8).position(|w| w == pattern).unwrap();
    (at, value)
}

#[test]
fn a_recorded_run_audits_bit_exact_and_damage_names_its_step() {
    let tmp = tempfile::tempdir().unwrap();
    let case = tmp.path().join("case");
    ok(&valvetrack(&[&"phantom", &"--size", &"small", &"--seed", &"3", &"--out", &case]));
    let params = tmp.path().join("quick.json");
    fs::write(&params, QUICK).unwrap();
    let out = tmp.path().join("out");
    let stdout =
        ok(&valvetrack(&[&"run", &case.join("case.yaml"), &"--out", &out, &"--params", &params, &"--in-process"]));
    let rec = out.join("recording");
    assert!(stdout.contains(&format!("to {}", rec.display())), "{stdout}");

    // What the recording holds: the graph's topic names, its metadata.
    let recording = vt_record::Recording::open(&rec.join("recording_0.mcap")).unwrap();
    let topics: Vec<(&str, &str, u64)> =
        recording.topics().iter().map(|t| (t.name.as_str(), t.type_name.as_str(), t.message_count)).collect();
    let volume = "valvetrack_msgs/msg/Volume";
    assert_eq!(
        topics,
        [
            ("/vt/case/info", "valvetrack_msgs/msg/CaseInfo", 1),
            ("/vt/case/open_frame", volume, 1),
            ("/vt/case/closed_frame", volume, 1),
            ("/vt/case/open_segmentation", volume, 1),
            ("/vt/case/closed_segmentation", volume, 1),
            ("/vt/direct/registration", "valvetrack_msgs/msg/DirectRegistration", 1),
            ("/vt/medial/model", "valvetrack_msgs/msg/MedialModel", 1),
            ("/vt/fe/closure", "valvetrack_msgs/msg/FeClosure", 1),
            ("/vt/tracking/result", "valvetrack_msgs/msg/TrackingResult", 1),
            ("/vt/strain/result", "valvetrack_msgs/msg/StrainResult", 1),
            ("/vt/strain/marker", "visualization_msgs/msg/Marker", 1),
            ("/vt/case/report", "valvetrack_msgs/msg/CaseReport", 1),
        ]
    );
    let info = recording.info().unwrap();
    let case_info: CaseInfo = vt_msgs::decode(&recording.messages().next().unwrap().unwrap().data).unwrap();
    assert_eq!(info.case_ids, std::slice::from_ref(&case_info.header.case_id));
    assert_eq!(info.parameters_json, case_info.parameters_json);
    assert!(info.images_included && !info.host.is_empty() && !info.commit.is_empty());
    assert_eq!(info.software_version, env!("CARGO_PKG_VERSION"));

    // Clean: every step re-computes to the recorded hash.
    let table = ok(&valvetrack(&[&"audit", &rec]));
    let clean = rows(&table);
    assert_eq!(clean.len(), 12, "{table}");
    for step in ["direct", "medial", "fe", "tracking", "strain", "report"] {
        let r = row(&clean, step);
        assert_eq!((r.verdict.as_str(), &r.recomputed), ("match", &r.recorded), "{table}");
    }
    assert!(clean.iter().filter(|r| r.step == "ingest").all(|r| r.verdict == "input ok"), "{table}");
    let listed: Vec<&str> = clean.iter().map(|r| r.topic.as_str()).collect();
    assert_eq!(listed, topics.iter().map(|t| t.0).collect::<Vec<_>>(), "one row per recorded message");
    assert!(table.contains("passed: every step re-computes bit for bit"), "{table}");
    // The .mcap file is accepted as well as the directory.
    let again = ok(&valvetrack(&[&"audit", &rec.join("recording_0.mcap"), &"--step", &"strain"]));
    assert_eq!(row(&rows(&again), "strain").verdict, "match");
    assert_eq!(row(&rows(&again), "fe").verdict, "not re-run");

    // One flipped bit in the first exact areal strain: caught by the hash, shown by the diff.
    let mut flipped_value = 0.0;
    let flipped = rewritten(&rec, tmp.path().join("flipped"), "/vt/strain/result", |bytes| {
        let (at, value) = areal_offset(bytes);
        bytes[at] ^= 1;
        flipped_value = f64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
        assert_ne!(flipped_value, value);
    });
    let (table, stderr) = failed(&valvetrack(&[&"audit", &flipped, &"--step", &"strain"]));
    let strain = rows(&table).into_iter().find(|r| r.step == "strain").unwrap();
    assert_eq!(strain.verdict, "CORRUPT", "{table}");
    assert_eq!(strain.recomputed, strain.recorded, "re-computed from the intact inputs: {table}");
    let m: StrainResult = vt_msgs::decode(&recorded_bytes(&rec, "/vt/strain/result")).unwrap();
    let ulp = (flipped_value - m.exact.areal[0]).abs();
    let expected = format!("exact.areal: 1 of {} elements differ, max |difference| {ulp:.6e}", m.exact.areal.len());
    assert!(table.contains(&expected), "{expected}\n{table}");
    assert!(stderr.contains("step strain (") && stderr.contains("CORRUPT"), "{stderr}");
    // Only the strain step's rows (the strain result, and the marker made from it) are not ok.
    let not_ok: Vec<_> =
        rows(&table).into_iter().filter(|r| r.verdict != "input ok" && r.verdict != "not re-run").collect();
    assert!(!not_ok.is_empty() && not_ok.iter().all(|r| r.step == "strain"), "{table}");

    // The same flip, re-sealed so the message hashes to itself: re-computation catches it,
    // and the report, made from the original, no longer points at a recorded message.
    let forged = rewritten(&rec, tmp.path().join("forged"), "/vt/strain/result", |bytes| {
        let mut m: StrainResult = vt_msgs::decode(bytes).unwrap();
        m.exact.areal[0] = flipped_value;
        vt_msgs::seal(&mut m).unwrap();
        *bytes = vt_msgs::encode(&m).unwrap();
    });
    let (table, stderr) = failed(&valvetrack(&[&"audit", &forged, &"--step", &"strain"]));
    let forged_rows = rows(&table);
    let strain = row(&forged_rows, "strain");
    assert_eq!(strain.verdict, "MISMATCH", "{table}");
    assert_eq!(strain.recomputed, row(&clean, "strain").recorded, "{table}");
    assert!(table.contains(&expected), "{table}");
    assert_eq!(row(&forged_rows, "report").verdict, "CHAIN", "{table}");
    assert!(stderr.contains("step strain (") && stderr.contains("MISMATCH"), "{stderr}");

    // Changed parameters (well-formed, canonical, the message re-sealed): named as such.
    let changed = rewritten(&rec, tmp.path().join("params"), "/vt/case/info", |bytes| {
        let mut m: CaseInfo = vt_msgs::decode(bytes).unwrap();
        let mut p: vt_pipeline::PipelineParams = serde_json::from_str(&m.parameters_json).unwrap();
        p.medial.edge_mm = 1.25;
        m.parameters_json = p.canonical_json().unwrap();
        vt_msgs::seal(&mut m).unwrap();
        *bytes = vt_msgs::encode(&m).unwrap();
    });
    let (table, stderr) = failed(&valvetrack(&[&"audit", &changed]));
    assert!(table.contains("parameters_hash") && table.contains("FAILED"), "{table}");
    assert!(stderr.contains("parameters (case "), "{stderr}");
    for step in ["direct", "medial", "fe", "tracking", "strain", "report"] {
        assert_eq!(row(&rows(&table), step).verdict, "NOT RUN", "{table}");
    }
}

#[test]
fn audit_of_a_missing_recording_or_unknown_step_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    // A recording never goes over files: refused before the run starts.
    let case = tmp.path().join("case");
    ok(&valvetrack(&[&"phantom", &"--size", &"small", &"--seed", &"3", &"--out", &case]));
    let taken = tmp.path().join("taken");
    fs::create_dir_all(&taken).unwrap();
    fs::write(taken.join("old.txt"), "keep").unwrap();
    let out = tmp.path().join("out");
    let run = [&"run" as &dyn AsRef<std::ffi::OsStr>, &case.join("case.yaml"), &"--out", &out, &"--in-process"];
    let (_, stderr) = failed(&valvetrack(&[&run[..], &[&"--record", &taken]].concat()));
    assert!(stderr.contains("already holds files"), "{stderr}");
    assert!(!out.join("report.json").exists());

    let (_, stderr) = failed(&valvetrack(&[&"audit", &tmp.path().join("nothing")]));
    assert!(stderr.contains("nothing"), "{stderr}");
    let (_, stderr) = failed(&valvetrack(&[&"audit", &tmp.path(), &"--step", &"registration"]));
    assert!(stderr.contains("--step registration: expected one of ingest, direct"), "{stderr}");
}
