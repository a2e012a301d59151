//! Constructed reports for the tests.

use std::collections::BTreeMap;

use vt_strain::{Statistic, StrainSummary};

use crate::*;

pub fn summary(areal: f64, effective: f64, magnitude: f64) -> StrainSummary {
    let stat = |m: f64| Statistic { mean: m, min: m - 0.1, max: m + 0.2 };
    StrainSummary { areal: stat(areal), gl_magnitude: stat(magnitude), effective: stat(effective) }
}

/// A case with strain for leaflets L, R, N (areal = `areal`, effective 0.12, magnitude
/// 0.15 for "all"; leaflets offset by 0.01 each) and segmentation scores when `msd` is given.
pub fn report(case_id: &str, group: &str, modality: &str, msd: Option<(f64, f64)>, areal: f64) -> CaseReport {
    let mut exact = BTreeMap::new();
    exact.insert("all".to_string(), summary(areal, 0.12, 0.15));
    for (n, leaflet) in ["L", "R", "N"].iter().enumerate() {
        let d = 0.01 * n as f64;
        exact.insert(leaflet.to_string(), summary(areal + d, 0.12 + d, 0.15 + d));
    }
    let paper: StrainByLeaflet =
        exact.iter().map(|(k, s)| (k.clone(), summary(s.areal.mean + 0.005, 0.13, 0.16))).collect();
    let segmentation = msd.map(|(direct, proposed)| {
        SegmentationEvaluation::new(
            SegmentationScores { msd_mm: direct, hd95_mm: 2.0 * direct, dice: 0.5 },
            SegmentationScores { msd_mm: proposed, hd95_mm: 2.0 * proposed, dice: 0.7 },
        )
    });
    let timings_s = [("direct_registration", 1.25), ("fe", 10.0), ("medial", 0.5), ("total", 12.0)]
        .iter()
        .map(|(k, v)| (k.to_string(), *v))
        .collect();
    CaseReport {
        case_id: case_id.into(),
        group: group.into(),
        modality: modality.into(),
        valvetrack_version: "0.1.0".into(),
        parameters_hash: "abc123".into(),
        segmentation,
        direct_segmentation: None,
        strain: Some(StrainReport { exact, paper }),
        fe: Some(FeSummary {
            converged: true,
            steps: 40,
            newton_iterations: 123,
            min_gap_mm: 0.4567,
            triangles: 8271,
            simulated_time_s: 0.1,
        }),
        timings_s,
        truth: None,
        errors: vec![],
    }
}

/// Three adult trileaflet TEE cases (direct, proposed MSD) = (2, 1), (3, 2), (4, 2.5) with
/// areal strain 0.05, 0.07, 0.09; one pediatric CT (6, 3); one bicuspid TEE without
/// evaluation; one failure.
pub fn cohort() -> Cohort {
    Cohort::from_reports(vec![
        Ok(report("T1", "adult-trileaflet", "tee", Some((2.0, 1.0)), 0.05)),
        Err(CaseFailure { case: "BROKEN".into(), error: "open_image: no such file".into() }),
        Ok(report("P1", "pediatric", "ct", Some((6.0, 3.0)), -0.01)),
        Ok(report("T2", "adult-trileaflet", "tee", Some((3.0, 2.0)), 0.07)),
        Ok(report("B1", "adult-bicuspid", "tee", None, -0.1)),
        Ok(report("T3", "adult-trileaflet", "tee", Some((4.0, 2.5)), 0.09)),
    ])
}
