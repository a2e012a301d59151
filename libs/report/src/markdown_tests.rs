use super::*;
use crate::test_support::report;
use crate::{LeafletStrainError, StepError, StrainError, TruthComparison};

#[test]
fn report_md_has_the_table_rows_with_rounded_numbers() {
    let r = report("TAV-A", "adult-trileaflet", "tee", Some((3.14659, 1.8049)), 0.03456);
    let md = case_markdown(&r);
    assert!(md.starts_with("# valvetrack report: TAV-A\n"));
    assert!(md.contains("Adult trileaflet · 4D TEE · valvetrack 0.1.0"));
    // Table 3 row: MSD, HD95 (2·MSD), Dice.
    assert!(md.contains("| Direct | 3.15 | 6.29 | 0.500 |"), "{md}");
    assert!(md.contains("| Proposed (FE-augmented) | 1.80 | 3.61 | 0.700 |"), "{md}");
    // 1 − 1.8049/3.14659 = 0.42639… → 42.6 %.
    assert!(md.contains("Improvement of the mean surface distance: 42.6 %"), "{md}");
    // Table 4 row, exact mode: effective 12.0 (2.0 & 32.0), areal 3.5 (−6.5 & 23.5), magnitude 15.0 (5.0 & 35.0).
    let row = "| TAV-A | Adult trileaflet / 4D TEE | exact | 3.15 | 1.80 | 12.0 (2.0 & 32.0) | 3.5 (-6.5 & 23.5) | 15.0 (5.0 & 35.0) |";
    assert!(md.contains(row), "{md}");
    // Paper mode: areal + 0.5 points → 4.0 (−6.0 & 24.0).
    assert!(md.contains("| paper | 3.15 | 1.80 | 13.0 (3.0 & 33.0) | 4.0 (-6.0 & 24.0) |"), "{md}");
    // Per leaflet, L R N then all: R has +1 point (areal 0.04456 → 4.5).
    assert!(md.contains("| exact | R | 4.5 [-5.5, 24.5] | 13.0 [3.0, 33.0] | 16.0 [6.0, 36.0] |"), "{md}");
    let l = md.find("| exact | L |").unwrap();
    let n = md.find("| exact | N |").unwrap();
    let all = md.find("| exact | all |").unwrap();
    assert!(l < n && n < all);
    // FE and timings (pipeline order, total last).
    assert!(md.contains("| Smallest gap (mm) | 0.457 |"));
    let t = md.find("## Timings").unwrap();
    let timings = &md[t..];
    let pos = |s: &str| timings.find(s).unwrap();
    assert!(pos("| direct_registration | 1.25 |") < pos("| medial | 0.50 |"));
    assert!(pos("| medial | 0.50 |") < pos("| fe | 10.00 |"));
    assert!(pos("| fe | 10.00 |") < pos("| total | 12.00 |"));
    assert!(!md.contains("## Errors"));
    assert!(!md.contains("ground truth"));
}

#[test]
fn without_evaluation_or_strain_the_sections_say_so() {
    let mut r = report("P-1", "pediatric", "ct", None, -0.0004);
    let md = case_markdown(&r);
    assert!(!md.contains("Table 3"), "no evaluation section without a manual segmentation");
    assert!(
        md.contains("| P-1 | Pediatric / 4D CT | exact | – | – | 12.0 (2.0 & 32.0) | 0.0 (-10.0 & 20.0) |"),
        "{md}"
    );
    r.strain = None;
    r.errors.push(StepError { step: "fe".into(), message: "Newton | diverged at step 3".into() });
    let md = case_markdown(&r);
    assert!(md.contains("No strain: the FE-augmented tracking did not finish"));
    assert!(md.contains("| fe | Newton \\| diverged at step 3 |"), "{md}");
}

#[test]
fn truth_comparison_is_listed_in_points() {
    let mut r = report("PH-1", "adult-trileaflet", "tee", None, 0.0);
    let e = |m: f64, s: f64| StrainError { mean_error: m, rmse: s };
    let le = LeafletStrainError { areal: e(0.0123, 0.0456), effective: e(-0.002, 0.03), gl_magnitude: e(0.0, 0.01) };
    let mut exact = std::collections::BTreeMap::new();
    exact.insert("all".to_string(), le);
    r.truth = Some(TruthComparison {
        tracked_mesh_msd_mm: 0.314,
        synthetic_mesh_msd_mm: 1.0,
        exact,
        paper: Default::default(),
    });
    let md = case_markdown(&r);
    assert!(md.contains("tracked 0.31 mm, FE synthetic closed 1.00 mm"));
    assert!(md.contains("| exact | all | 1.2 / 4.6 | -0.2 / 3.0 | 0.0 / 1.0 |"), "{md}");
}

#[test]
fn report_md_is_written_atomically() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("report.md");
    let r = report("TAV-A", "adult-trileaflet", "tee", None, 0.01);
    write_case_markdown(&path, &r).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), case_markdown(&r));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    assert!(matches!(write_case_markdown(&dir.path().join("no/dir/report.md"), &r), Err(ReportError::Io { .. })));
}
