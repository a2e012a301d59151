//! End-to-end test of `valvetrack cohort --from-reports`: reports in, Table 3 / Table 4 /
//! Fig. 7 files out; an unreadable report is listed as a failed case, not a stop.

use std::fs;
use std::path::Path;

mod common;
use common::valvetrack;

fn strain(areal: f64) -> String {
    let stat = |m: f64| format!("{{\"mean\": {m}, \"min\": {}, \"max\": {}}}", m - 0.1, m + 0.2);
    let summary =
        format!("{{\"areal\": {}, \"gl_magnitude\": {}, \"effective\": {}}}", stat(areal), stat(0.15), stat(0.12));
    format!("{{\"all\": {summary}, \"L\": {summary}, \"R\": {summary}, \"N\": {summary}}}")
}

/// A report.json as the pipeline writes it (DESIGN §7), with an unknown key that must be ignored.
fn write_report(dir: &Path, case: &str, direct: f64, proposed: f64, areal: f64) {
    fs::create_dir_all(dir).unwrap();
    let text = format!(
        "{{\"case_id\": \"{case}\", \"group\": \"adult-trileaflet\", \"modality\": \"tee\",
          \"valvetrack_version\": \"0.1.0\", \"parameters_hash\": \"x\", \"future_key\": 1,
          \"segmentation\": {{\"direct\": {{\"msd_mm\": {direct}, \"hd95_mm\": 5.0, \"dice\": 0.4}},
                              \"proposed\": {{\"msd_mm\": {proposed}, \"hd95_mm\": 3.0, \"dice\": 0.6}},
                              \"improvement\": {}}},
          \"strain\": {{\"exact\": {s}, \"paper\": {s}}},
          \"timings_s\": {{\"total\": 1.0}}}}",
        1.0 - proposed / direct,
        s = strain(areal)
    );
    fs::write(dir.join("report.json"), text).unwrap();
}

#[test]
fn cohort_from_reports_writes_tables_and_lists_the_unreadable_case() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b, broken, out) =
        (tmp.path().join("a"), tmp.path().join("b"), tmp.path().join("broken"), tmp.path().join("out"));
    write_report(&a, "TAV-1", 3.0, 2.0, 0.05);
    write_report(&b, "TAV-2", 5.0, 2.0, 0.07);
    fs::create_dir_all(&broken).unwrap();
    fs::write(broken.join("report.json"), "{\"case_id\": ").unwrap();
    let run = valvetrack(&[&"cohort", &"--from-reports", &a, &b, &broken, &"--out", &out]);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "stderr: {}", String::from_utf8_lossy(&run.stderr));
    assert!(stdout.contains("2 cases, 1 failed"), "{stdout}");
    // Direct 3, 5 → 4.00 ± 1.41; proposed 2, 2 → 2.00 ± 0.00; improvement 1 − 2/4 = 50 %.
    assert!(stdout.contains("direct 4.00 mm, proposed 2.00 mm, improvement 50.0 %"), "{stdout}");
    let md = fs::read_to_string(out.join("cohort.md")).unwrap();
    assert!(md.contains("| Adult trileaflet | 4D TEE | 2/2 | 4.00 ± 1.41 | 2.00 ± 0.00 | 50.0 % |"), "{md}");
    assert!(
        md.contains(
            "| TAV-2 | Adult trileaflet / 4D TEE | exact | 5.00 | 2.00 | 12.0 (2.0 & 32.0) | 7.0 (-3.0 & 27.0) |"
        ),
        "{md}"
    );
    assert!(md.contains("broken") && md.contains("not a valid report.json"), "{md}");
    for f in ["cohort.json", "cohort.csv", "cohort_groups.csv", "cohort_strain_exact.png", "cohort_strain_paper.png"] {
        assert!(out.join(f).is_file(), "{f} written");
    }
}

#[test]
fn cohort_without_any_readable_report_fails_clearly() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("nothing-here");
    let run = valvetrack(&[&"cohort", &"--from-reports", &missing, &"--out", &tmp.path().join("out")]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("no report could be read") && stderr.contains("nothing-here"), "{stderr}");
    assert!(!stderr.contains("panicked"));
}

/// A cohort runs each case as `run --in-process` does and records it: the same files (report.json
/// without its wall times), and the case's recording audits clean.
#[test]
fn cohort_cases_are_recorded_and_give_the_run_s_files() {
    let tmp = tempfile::tempdir().unwrap();
    let case = tmp.path().join("case");
    let made = valvetrack(&[&"phantom", &"--size", &"small", &"--seed", &"4", &"--out", &case]);
    assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    let params = tmp.path().join("quick.json");
    fs::write(&params, common::QUICK).unwrap();
    let manifest = case.join("case.yaml");
    let (single, cohort) = (tmp.path().join("single"), tmp.path().join("cohort"));
    let run = valvetrack(&[&"run", &manifest, &"--out", &single, &"--params", &params, &"--in-process"]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let run = valvetrack(&[&"cohort", &manifest, &"--params", &params, &"--out", &cohort]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let ids: Vec<_> = fs::read_dir(cohort.join("cases")).unwrap().map(|e| e.unwrap().path()).collect();
    let [dir] = ids.as_slice() else { panic!("{ids:?}") };
    let without_timings = |path: &Path| {
        let mut v: serde_json::Value = serde_json::from_slice(&fs::read(path).unwrap()).unwrap();
        v.as_object_mut().unwrap().remove("timings_s");
        v
    };
    assert_eq!(without_timings(&dir.join("report.json")), without_timings(&single.join("report.json")));
    let audit = valvetrack(&[&"audit", &dir.join("recording")]);
    let table = String::from_utf8_lossy(&audit.stdout);
    assert!(audit.status.success() && table.contains("passed: every step re-computes bit for bit"), "{table}");
}
