//! The graph equals the library: a small phantom through `run_in_process` (every message
//! through its CDR) gives the report and the files `run_case` + `write_outputs` give, also
//! when a step fails; two graph runs give the same message contents.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};
use vt_case::{Case, Modality};
use vt_msgs::{CaseHeader, CaseMessage, RosMessage, StepOutcome};
use vt_phantom::{Age, CaseSpec, ImageSize, ValveType};
use vt_pipeline::PipelineParams;

fn make_case(seed: u64) -> (tempfile::TempDir, Case) {
    let dir = tempfile::tempdir().unwrap();
    let spec =
        CaseSpec { valve: ValveType::Tav, age: Age::Adult, modality: Modality::Tee, seed, size: ImageSize::Small };
    let written = vt_phantom::write_case(&spec, dir.path(), &vt_observe::Silent).unwrap();
    (dir, Case::load(&written.manifest).unwrap().0)
}

/// The paper's registration settings with a coarse mesh and a short closure (with fewer
/// registration iterations the small case's tracking is rejected as implausible).
fn test_params() -> PipelineParams {
    let mut p = PipelineParams::default();
    p.medial.edge_mm = 1.5;
    p.fe.end_s = 0.08;
    p
}

/// The library's report and files.
fn library(case: &Case, params: &PipelineParams, out: &Path) -> vt_report::CaseReport {
    let mut outcome = vt_pipeline::run_case(case, params, &vt_observe::Silent).unwrap();
    vt_pipeline::write_outputs(&mut outcome, out).unwrap();
    outcome.report
}

fn graph(
    case: &Case,
    params: &PipelineParams,
    out: &Path,
    run_id: &str,
) -> (vt_report::CaseReport, vt_graph::MessageLog) {
    vt_graph::run_in_process(case, params, out, run_id, &vt_observe::Silent).unwrap()
}

fn without_timings(mut r: vt_report::CaseReport) -> vt_report::CaseReport {
    r.timings_s.clear();
    r
}

/// Relative path → SHA-256 of every file under `dir`.
fn file_hashes(dir: &Path) -> BTreeMap<PathBuf, String> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, String>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let digest = Sha256::digest(std::fs::read(&path).unwrap());
                out.insert(path.strip_prefix(root).unwrap().to_path_buf(), format!("{digest:x}"));
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// report.json without `timings_s`, and report.md before its timings section.
fn reports_without_timings(dir: &Path) -> (serde_json::Value, String) {
    let mut json: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
    assert!(json.as_object_mut().unwrap().remove("timings_s").is_some());
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let cut = md.find("## Timings").expect("report.md has a timings section");
    (json, md[..cut].to_string())
}

/// Every output file is the library's: the same names, the same bytes (the reports apart
/// from their timings).
fn assert_same_outputs(library_dir: &Path, graph_dir: &Path, at_least: usize) {
    let (mut a, mut b) = (file_hashes(library_dir), file_hashes(graph_dir));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>(), "the same files");
    for name in ["report.json", "report.md"] {
        a.remove(Path::new(name)).unwrap();
        b.remove(Path::new(name)).unwrap();
    }
    assert!(a.len() >= at_least, "{:?}", a.keys());
    for (name, hash) in &a {
        assert_eq!(&b[name], hash, "{} differs", name.display());
    }
    assert_eq!(reports_without_timings(library_dir), reports_without_timings(graph_dir));
}

/// What a test reads of a message: header, outcome, and its content hash with the step
/// durations (and the report's timings) left out, which is what two runs share.
struct Seen {
    role: String,
    header: CaseHeader,
    outcome: Option<StepOutcome>,
    stable_hash: String,
}

fn seen<T: CaseMessage>(role: &str, bytes: &[u8], outcome: impl Fn(&mut T) -> Option<&mut StepOutcome>) -> Seen {
    let mut m: T = vt_msgs::decode(bytes).unwrap();
    assert_eq!(vt_msgs::content_hash(&m).unwrap(), m.case_header().provenance.content_hash, "{role} is sealed");
    let header = m.case_header().clone();
    let kept = outcome(&mut m).map(|o| {
        let kept = o.clone();
        o.duration_s = 0.0;
        kept
    });
    Seen { role: role.to_string(), header, outcome: kept, stable_hash: vt_msgs::content_hash(&m).unwrap() }
}

/// The report without its timings (they are in report_json).
fn report_seen(role: &str, bytes: &[u8]) -> Seen {
    let mut s = seen::<vt_msgs::CaseReport>(role, bytes, |_| None);
    let mut m: vt_msgs::CaseReport = vt_msgs::decode(bytes).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&m.report_json).unwrap();
    assert!(json.as_object_mut().unwrap().remove("timings_s").is_some());
    m.report_json = json.to_string();
    s.stable_hash = vt_msgs::content_hash(&m).unwrap();
    s
}

fn read_log(log: &vt_graph::MessageLog) -> Vec<Seen> {
    use vt_graph::roles::*;
    log.iter()
        // The Foxglove marker has a std_msgs header, no case header (the audit checks it).
        .filter(|(role, _)| role != STRAIN_MARKER)
        .map(|(role, bytes)| match role.as_str() {
            INFO => seen::<vt_msgs::CaseInfo>(role, bytes, |_| None),
            OPEN_FRAME | CLOSED_FRAME | OPEN_SEGMENTATION | CLOSED_SEGMENTATION => {
                seen::<vt_msgs::Volume>(role, bytes, |_| None)
            }
            DIRECT_REGISTRATION => seen::<vt_msgs::DirectRegistration>(role, bytes, |m| Some(&mut m.outcome)),
            MEDIAL_MODEL => seen::<vt_msgs::MedialModel>(role, bytes, |m| Some(&mut m.outcome)),
            FE_CLOSURE => seen::<vt_msgs::FeClosure>(role, bytes, |m| Some(&mut m.outcome)),
            TRACKING_RESULT => seen::<vt_msgs::TrackingResult>(role, bytes, |m| Some(&mut m.outcome)),
            STRAIN_RESULT => seen::<vt_msgs::StrainResult>(role, bytes, |m| Some(&mut m.outcome)),
            CASE_REPORT => report_seen(role, bytes),
            other => panic!("unexpected role {other}"),
        })
        .collect()
}

/// Every header: case, run, frame, version, parameters; inputs are earlier messages.
fn assert_headers(messages: &[Seen], case_id: &str, run_id: &str, params: &PipelineParams) {
    let mut earlier: Vec<&str> = Vec::new();
    for m in messages {
        let h = &m.header;
        assert_eq!((h.case_id.as_str(), h.run_id.as_str(), h.header.frame_id.as_str()), (case_id, run_id, "ras"));
        assert_eq!(h.provenance.parameters_hash, params.hash().unwrap());
        assert_eq!(h.provenance.version, vt_graph::VERSION);
        assert!(h.header.stamp.sec > 1_600_000_000, "{}: stamped", m.role);
        for input in &h.provenance.input_hashes {
            assert!(earlier.contains(&input.as_str()), "{}: input {input} was not sent before", m.role);
        }
        earlier.push(&h.provenance.content_hash);
    }
    let by_role = |role: &str| messages.iter().find(|m| m.role == role).unwrap();
    let fe = by_role(vt_graph::roles::FE_CLOSURE);
    let expected: Vec<&str> =
        [vt_graph::roles::INFO, vt_graph::roles::MEDIAL_MODEL, vt_graph::roles::DIRECT_REGISTRATION]
            .iter()
            .map(|r| by_role(r).header.provenance.content_hash.as_str())
            .collect();
    assert_eq!(fe.header.provenance.input_hashes, expected);
    assert_eq!(fe.header.provenance.node, "fesim");
}

#[test]
fn the_graph_equals_the_library_and_two_runs_make_the_same_messages() {
    let (_dir, case) = make_case(1);
    let params = test_params();
    let out = tempfile::tempdir().unwrap();
    let (lib_dir, graph_dir) = (out.path().join("library"), out.path().join("graph"));
    let lib_report = library(&case, &params, &lib_dir);
    let (graph_report, log) = graph(&case, &params, &graph_dir, "run-1");
    assert!(lib_report.errors.is_empty(), "{:?}", lib_report.errors);
    assert!(lib_report.segmentation.is_some() && lib_report.strain.is_some() && lib_report.truth.is_some());
    assert_eq!(without_timings(graph_report.clone()), without_timings(lib_report.clone()));
    assert_same_outputs(&lib_dir, &graph_dir, 25);
    // The graph's timings are its steps' durations, and add up to the total.
    let t = &graph_report.timings_s;
    for key in ["direct_registration", "medial", "fe", "tracking", "strain", "evaluation", "truth", "outputs"] {
        assert!(t[key] > 0.0, "{key}: {t:?}");
    }
    let sum: f64 = t.iter().filter(|(k, _)| k.as_str() != "total").map(|(_, v)| v).sum();
    assert!((t["total"] - sum).abs() < 1e-9 * sum, "{t:?}");

    let messages = read_log(&log);
    let roles: Vec<&str> = messages.iter().map(|m| m.role.as_str()).collect();
    use vt_graph::roles::*;
    let expected = [INFO, OPEN_FRAME, CLOSED_FRAME, OPEN_SEGMENTATION, CLOSED_SEGMENTATION, DIRECT_REGISTRATION];
    assert_eq!(roles[..6], expected);
    assert_eq!(roles[6..], [MEDIAL_MODEL, FE_CLOSURE, TRACKING_RESULT, STRAIN_RESULT, CASE_REPORT]);
    assert!(messages.iter().filter_map(|m| m.outcome.as_ref()).all(|o| o.ok && o.error.is_empty()));
    assert_headers(&messages, &case.manifest.case_id, "run-1", &params);

    // Again into the same directory (the out_dir is part of CaseInfo and the report).
    let (mut first_files, first_reports) = (file_hashes(&graph_dir), reports_without_timings(&graph_dir));
    let (_, again) = graph(&case, &params, &graph_dir, "run-2");
    let again = read_log(&again);
    assert_eq!(again.len(), messages.len());
    for (a, b) in messages.iter().zip(&again) {
        assert_eq!(a.stable_hash, b.stable_hash, "{} differs between runs", a.role);
        assert_eq!(b.header.run_id, "run-2");
    }
    let mut again_files = file_hashes(&graph_dir);
    for name in ["report.json", "report.md"] {
        assert_ne!(first_files.remove(Path::new(name)), None);
        assert_ne!(again_files.remove(Path::new(name)), None);
    }
    assert_eq!(first_files, again_files);
    assert_eq!(first_reports, reports_without_timings(&graph_dir));
}

#[test]
fn a_failing_fe_gives_the_same_errors_on_both_paths_and_skips_the_later_steps() {
    let (_dir, case) = make_case(3);
    let mut params = test_params();
    params.fe.max_iterations = 1;
    params.fe.max_retries = 0;
    let out = tempfile::tempdir().unwrap();
    let lib_report = library(&case, &params, &out.path().join("library"));
    let (graph_report, log) = graph(&case, &params, &out.path().join("graph"), "run-fe");
    assert_eq!(lib_report.errors.len(), 1, "{:?}", lib_report.errors);
    assert_eq!(lib_report.errors[0].step, "fe");
    assert_eq!(graph_report.errors, lib_report.errors);
    assert!(!graph_report.fe.unwrap().converged, "the summary of the failed solve is kept");
    assert_eq!(without_timings(graph_report), without_timings(lib_report));
    assert_same_outputs(&out.path().join("library"), &out.path().join("graph"), 7);
    let messages = read_log(&log);
    let outcome = |role: &str| messages.iter().find(|m| m.role == role).unwrap().outcome.clone().unwrap();
    let fe = outcome(vt_graph::roles::FE_CLOSURE);
    assert!(!fe.ok && fe.step == "fe" && fe.error.contains("FE closure"), "{fe:?}");
    for role in [vt_graph::roles::TRACKING_RESULT, vt_graph::roles::STRAIN_RESULT] {
        let o = outcome(role);
        assert!(!o.ok && o.error == "skipped: step `fe` failed" && o.duration_s == 0.0, "{role}: {o:?}");
        assert!(vt_graph::is_skipped(&o));
    }
    let report: vt_msgs::CaseReport = vt_msgs::decode(&log.last().unwrap().1).unwrap();
    assert!(!report.complete);
    assert!(report.msd_proposed_mm.is_nan() && report.msd_direct_mm > 0.0, "direct scores only");
    assert_eq!(report.errors, [format!("fe: {}", fe.error)]);
    assert_eq!(vt_msgs::CaseReport::TYPE_NAME, "valvetrack_msgs/msg/CaseReport");
}
