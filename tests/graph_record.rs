//! The graph's record node: `valvetrack run` on the node graph records into OUT/recording, the
//! recording audits clean (`valvetrack audit`: every step re-computed bit for bit), and it holds
//! the same topics, types and message content as the in-process recording of the same case and
//! parameters (both runs write into the same OUT path, one after the other, so even CaseInfo's
//! out_dir agrees; the report is compared without its wall times).

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

use vt_msgs::{CaseReport, Header, Marker, RosMessage};

mod common;
use common::{valvetrack, QUICK};

fn ok(args: &[&dyn AsRef<std::ffi::OsStr>]) -> String {
    let out = valvetrack(args);
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success(), "stdout: {stdout}\nstderr: {}", String::from_utf8_lossy(&out.stderr));
    stdout
}

/// Topic → (type, content of each message): the content hash of a case message (header and
/// step duration left out), the report with report.json's `timings_s` removed, the marker's
/// CDR with an empty header (its stamp is its strain result's).
fn contents(rec: &Path) -> BTreeMap<String, (String, Vec<String>)> {
    let recording = vt_record::Recording::open(rec).unwrap();
    assert!(recording.truncated().is_none(), "{rec:?} is incomplete");
    let mut out: BTreeMap<String, (String, Vec<String>)> = BTreeMap::new();
    for m in recording.messages() {
        let m = m.unwrap();
        let type_name = recording.topics()[m.topic_index].type_name.clone();
        let content = if type_name == Marker::TYPE_NAME {
            let mut marker: Marker = vt_msgs::decode(&m.data).unwrap();
            marker.header = Header::default();
            vt_msgs::sha256_hex(&vt_msgs::encode(&marker).unwrap())
        } else if type_name == CaseReport::TYPE_NAME {
            let mut report: CaseReport = vt_msgs::decode(&m.data).unwrap();
            let mut json: serde_json::Value = serde_json::from_str(&report.report_json).unwrap();
            json.as_object_mut().unwrap().remove("timings_s");
            report.report_json = json.to_string();
            vt_msgs::content_hash(&report).unwrap()
        } else {
            let message = vt_audit::CaseMsg::decode(&m.topic, &type_name, &m.data).unwrap().unwrap();
            let hash = message.content_hash().unwrap();
            assert_eq!(hash, message.header().provenance.content_hash, "{}", m.topic);
            hash
        };
        out.entry(m.topic.to_string()).or_insert_with(|| (type_name, Vec::new())).1.push(content);
    }
    out
}

#[test]
fn the_graph_records_what_the_in_process_run_records_and_audits_clean() {
    let tmp = tempfile::tempdir().unwrap();
    let case = tmp.path().join("case");
    ok(&[&"phantom", &"--size", &"small", &"--seed", &"3", &"--out", &case]);
    let params = tmp.path().join("quick.json");
    fs::write(&params, QUICK).unwrap();
    let manifest = case.join("case.yaml");
    let out = tmp.path().join("out");
    let (graph, library) = (tmp.path().join("graph"), tmp.path().join("library"));
    let stdout = ok(&[&"run", &manifest, &"--out", &out, &"--params", &params]);
    assert!(stdout.contains(&format!("recorded to {}", out.join("recording").display())), "{stdout}");
    fs::rename(&out, &graph).unwrap();
    ok(&[&"run", &manifest, &"--out", &out, &"--params", &params, &"--in-process"]);
    fs::rename(&out, &library).unwrap();

    let table = ok(&[&"audit", &graph.join("recording")]);
    assert!(table.contains("passed: every step re-computes bit for bit"), "{table}");
    for step in ["direct ", "medial ", "fe ", "tracking ", "strain ", "report "] {
        let rows: Vec<&str> = table.lines().filter(|l| l.trim_start().starts_with(step)).collect();
        assert!(!rows.is_empty() && rows.iter().all(|r| r.contains(" match ")), "{step}: {table}");
    }
    assert!(table.contains("/vt/strain/marker"), "{table}");

    let (g, l) = (contents(&graph.join("recording")), contents(&library.join("recording")));
    let names: Vec<&String> = l.keys().collect();
    assert_eq!(g.keys().collect::<Vec<_>>(), names);
    assert!(names.len() >= 12 && l.contains_key("/vt/strain/marker") && l.contains_key("/vt/case/report"), "{names:?}");
    for (topic, (type_name, hashes)) in &l {
        assert_eq!(hashes.len(), 1, "{topic}");
        assert_eq!(&g[topic], &(type_name.clone(), hashes.clone()), "{topic}");
    }
    let described = |dir: &Path| -> Vec<(String, String, String, String)> {
        let r = vt_record::Recording::open(&dir.join("recording")).unwrap();
        let mut topics: Vec<_> = r
            .topics()
            .iter()
            .map(|t| (t.name.clone(), t.type_name.clone(), t.schema_text.clone(), t.qos_yaml.clone()))
            .collect();
        topics.sort();
        topics
    };
    assert_eq!(described(&graph), described(&library), "topic names, types, schemas and QoS texts");
    let info = vt_record::Recording::open(&graph.join("recording")).unwrap().info().cloned().unwrap();
    let library_info = vt_record::Recording::open(&library.join("recording")).unwrap().info().cloned().unwrap();
    assert_eq!((&info.case_ids, &info.parameters_json), (&library_info.case_ids, &library_info.parameters_json));
    assert!(info.images_included);
}
