use approx::assert_relative_eq;

use super::*;
use crate::test_support::cohort;

#[test]
fn mean_sd_is_the_sample_statistic() {
    let m = MeanSd::of(&[2.0, 3.0, 4.0]).unwrap();
    assert_eq!((m.n, m.mean, m.sd), (3, 3.0, Some(1.0)));
    assert_eq!(MeanSd::of(&[5.0]).unwrap().sd, None);
    assert!(MeanSd::of(&[]).is_none());
}

#[test]
fn table3_rows_are_grouped_in_the_papers_order_with_closed_form_statistics() {
    let c = cohort();
    let keys: Vec<(&str, &str, usize, usize)> =
        c.groups.iter().map(|g| (g.group.as_str(), g.modality.as_str(), g.n_cases, g.n_evaluated)).collect();
    assert_eq!(keys, [("adult-trileaflet", "tee", 3, 3), ("adult-bicuspid", "tee", 1, 0), ("pediatric", "ct", 1, 1)]);
    let tri = &c.groups[0];
    let (d, p) = (tri.direct.unwrap(), tri.proposed.unwrap());
    assert_eq!((d.msd_mm.mean, d.msd_mm.sd), (3.0, Some(1.0)));
    // Proposed 1, 2, 2.5: mean 11/6, SD sqrt(Σ(x − 11/6)²/2) = sqrt(7/12).
    assert_relative_eq!(p.msd_mm.mean, 11.0 / 6.0, epsilon = 1e-15);
    assert_relative_eq!(p.msd_mm.sd.unwrap(), (7.0f64 / 12.0).sqrt(), epsilon = 1e-15);
    assert_relative_eq!(d.hd95_mm.mean, 6.0);
    assert_relative_eq!(p.dice.mean, 0.7, epsilon = 1e-15);
    assert_relative_eq!(tri.improvement.unwrap(), 1.0 - 11.0 / 18.0, epsilon = 1e-15);
    assert_relative_eq!(tri.worst_change.unwrap(), 2.0 / 3.0 - 1.0, epsilon = 1e-15);
    let bi = &c.groups[1];
    assert!(bi.direct.is_none() && bi.improvement.is_none());
    // All cases: direct 2, 3, 4, 6 → mean 3.75, SD sqrt(8.75/3).
    let all = c.all.direct.unwrap().msd_mm;
    assert_eq!((c.all.n_cases, c.all.n_evaluated, all.n), (5, 4, 4));
    assert_relative_eq!(all.mean, 3.75);
    assert_relative_eq!(all.sd.unwrap(), (8.75f64 / 3.0).sqrt(), epsilon = 1e-15);
    let modalities: Vec<(&str, usize)> = c.modalities.iter().map(|m| (m.modality.as_str(), m.n_cases)).collect();
    assert_eq!(modalities, [("tee", 4), ("ct", 1)]);
    assert_eq!(c.failures, [CaseFailure { case: "BROKEN".into(), error: "open_image: no such file".into() }]);
    assert_eq!(c.cases.len(), 5);
}

#[test]
fn fig7_bars_are_means_of_case_means_with_the_extreme_ranges() {
    let c = cohort();
    let bar = |mode: &str, group: &str, leaflet: &str, measure: &str| {
        c.leaflet_strain
            .iter()
            .find(|b| b.mode == mode && b.group == group && b.leaflet == leaflet && b.measure == measure)
            .unwrap()
    };
    let l = bar("exact", "adult-trileaflet", "L", "areal");
    assert_relative_eq!(l.mean, 0.07, epsilon = 1e-15);
    assert_relative_eq!(l.min, 0.05 - 0.1, epsilon = 1e-15);
    assert_relative_eq!(l.max, 0.09 + 0.2, epsilon = 1e-15);
    let points: Vec<&str> = l.cases.iter().map(|v| v.case_id.as_str()).collect();
    assert_eq!(points, ["T1", "T2", "T3"]);
    // N is offset by +2 points in the constructed reports, effective 0.12 + 0.02.
    assert_relative_eq!(bar("exact", "adult-trileaflet", "N", "effective").mean, 0.14, epsilon = 1e-15);
    assert_relative_eq!(bar("paper", "pediatric", "R", "gl_magnitude").mean, 0.16, epsilon = 1e-15);
    assert_eq!(c.leaflets(), ["L", "N", "R"]);
    assert_eq!(c.group_names(), ["adult-trileaflet", "adult-bicuspid", "pediatric"]);
    // 2 modes × 3 groups × 3 leaflets × 3 measures.
    assert_eq!(c.leaflet_strain.len(), 54);
}

#[test]
fn a_non_finite_strain_is_left_out_of_the_bars() {
    let mut bad = crate::test_support::report("T9", "adult-trileaflet", "tee", None, 0.5);
    if let Some(s) = bad.strain.as_mut() {
        s.exact.get_mut("L").unwrap().areal.mean = f64::NAN;
    }
    let good = crate::test_support::report("T1", "adult-trileaflet", "tee", None, 0.05);
    let c = Cohort::from_reports(vec![Ok(bad), Ok(good)]);
    let l = c.leaflet_strain.iter().find(|b| b.mode == "exact" && b.leaflet == "L" && b.measure == "areal").unwrap();
    assert_eq!(l.cases.len(), 1);
    assert_eq!((l.mean, l.cases[0].case_id.as_str()), (0.05, "T1"));
    let r = c.leaflet_strain.iter().find(|b| b.mode == "exact" && b.leaflet == "R" && b.measure == "areal").unwrap();
    assert_eq!(r.cases.len(), 2, "the other leaflets of the case still count");
}
