//! Taking a case as done from its out dir: what lets a coordinator that was killed and
//! started again (same cases, same out dir) finish a cohort without running a case twice.
//! `report.json` is the last file a case writes (vt-pipeline `write_outputs`, each file
//! atomically), so a report.json that parses, names the case and was made with these
//! parameters by this version means every file of the case is complete.

use std::path::Path;

use vt_report::CaseReport;

/// The complete result of `case_id` in `out_dir`, if there is one made with the parameters
/// hashing to `parameters_hash` by valvetrack `version`; why not otherwise (no report, or
/// one from another run, which the case's new run then replaces).
pub fn finished_report(
    out_dir: &Path,
    case_id: &str,
    parameters_hash: &str,
    version: &str,
) -> Result<CaseReport, String> {
    let path = out_dir.join("report.json");
    if !path.is_file() {
        return Err(format!("no {}", path.display()));
    }
    let report = vt_report::read_report(&path).map_err(|e| e.to_string())?;
    let differs = |what: &str, found: &str, want: &str| Err(format!("{}: {what} {found}, not {want}", path.display()));
    if report.case_id != case_id {
        return differs("case", &report.case_id, case_id);
    }
    if report.parameters_hash != parameters_hash {
        return differs("parameters hash", &report.parameters_hash, parameters_hash);
    }
    if report.valvetrack_version != version {
        return differs("valvetrack version", &report.valvetrack_version, version);
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(case: &str, hash: &str, version: &str) -> String {
        serde_json::json!({
            "case_id": case, "group": "adult-trileaflet", "modality": "tee",
            "valvetrack_version": version, "parameters_hash": hash, "timings_s": {"total": 1.0}
        })
        .to_string()
    }

    #[test]
    fn only_a_parsing_report_of_the_same_case_parameters_and_version_counts() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let check = |text: Option<&str>| {
            match text {
                Some(t) => std::fs::write(d.join("report.json"), t).unwrap(),
                None => {
                    let _ = std::fs::remove_file(d.join("report.json"));
                }
            }
            finished_report(d, "c1", "h1", "0.1.0")
        };
        assert_eq!(check(Some(&report("c1", "h1", "0.1.0"))).unwrap().case_id, "c1");
        assert!(check(None).unwrap_err().starts_with("no "));
        assert!(check(Some(&report("c2", "h1", "0.1.0"))).unwrap_err().contains("case c2, not c1"));
        assert!(check(Some(&report("c1", "h2", "0.1.0"))).unwrap_err().contains("parameters hash h2, not h1"));
        assert!(check(Some(&report("c1", "h1", "0.0.9"))).unwrap_err().contains("version 0.0.9, not 0.1.0"));
        // A torn file (which atomic writes never leave, but a copy could) is not a result.
        let full = report("c1", "h1", "0.1.0");
        assert!(check(Some(&full[..full.len() / 2])).unwrap_err().contains("not a valid report.json"));
    }
}
