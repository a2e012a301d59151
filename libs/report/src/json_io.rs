//! report.json on disk: pretty JSON written atomically, read back with errors that name
//! the file, line and column. (JSON has no NaN: a non-finite number is written as
//! `null`, which does not read back into a number; the pipeline keeps values finite.)

use std::path::Path;

use crate::{CaseReport, ReportError};

/// Writes `report` as pretty JSON to `path`, atomically.
pub fn write_report(path: &Path, report: &CaseReport) -> Result<(), ReportError> {
    let text = serde_json::to_string_pretty(report)
        .map_err(|e| ReportError::Json { path: path.to_path_buf(), message: e.to_string() })?;
    vt_atomic_file::write_bytes(path, text.as_bytes())
        .map_err(|source| ReportError::Io { path: path.to_path_buf(), source })
}

/// Reads a report.json; unknown keys are ignored (keys may be added over time).
pub fn read_report(path: &Path) -> Result<CaseReport, ReportError> {
    let text = std::fs::read_to_string(path).map_err(|source| ReportError::Io { path: path.to_path_buf(), source })?;
    serde_json::from_str(&text).map_err(|e| ReportError::Json {
        path: path.to_path_buf(),
        message: format!("not a valid report.json (DESIGN §7): {e}"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::report;

    #[test]
    fn report_json_round_trips_and_bad_files_name_the_problem() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("report.json");
        let r = report("TAV-A", "adult-trileaflet", "tee", Some((3.0, 2.0)), 0.05);
        write_report(&path, &r).unwrap();
        assert!(read_report(&path).unwrap() == r, "report.json does not read back bit-exact");
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\"improvement\": 0.33333333333333337"), "{text}");
        std::fs::write(&path, "{\"case_id\": 3}").unwrap();
        let err = read_report(&path).unwrap_err().to_string();
        assert!(err.contains("report.json") && err.contains("line 1"), "{err}");
        assert!(matches!(read_report(&dir.path().join("missing.json")), Err(ReportError::Io { .. })));
    }
}
