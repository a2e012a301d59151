//! A cohort of case reports summarised like the paper: Table 3 (segmentation distance per
//! group × modality, direct vs proposed, mean ± SD), Table 4 (per-case rows) and Fig. 7
//! (per group and leaflet: mean of the cases' mean strains, the min–max range over all
//! triangles of the group's cases, each case's mean as a point).
//!
//! Conventions: SD is the sample standard deviation (n − 1), absent for n < 2; the
//! improvement of a row is 1 − mean(proposed MSD)/mean(direct MSD), as the paper's "40 %"
//! (1 − 2.23/3.70). Rows come in the paper's order: modality (TEE, CT), then group
//! (adult trileaflet, adult bicuspid, pediatric), unknown names after, alphabetically.

use serde::{Deserialize, Serialize};

use crate::{CaseReport, SegmentationScores, StrainByLeaflet};

/// A case that failed before it had a report; the cohort lists it and goes on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseFailure {
    /// Case id, or the manifest / report path when the id is unknown.
    pub case: String,
    pub error: String,
}

/// What one case gave: its report or why there is none.
pub type CaseOutcome = Result<CaseReport, CaseFailure>;

/// Mean and sample standard deviation of n values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanSd {
    pub n: usize,
    pub mean: f64,
    /// sqrt(Σ(x − mean)²/(n − 1)); absent for n < 2.
    pub sd: Option<f64>,
}

impl MeanSd {
    /// `None` for no values. Sums run in the given order (reproducible).
    pub fn of(values: &[f64]) -> Option<MeanSd> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let sd = (n >= 2).then(|| (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt());
        Some(MeanSd { n, mean, sd })
    }
}

/// Mean ± SD of the three segmentation scores over a row's evaluated cases.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScoreSummary {
    pub msd_mm: MeanSd,
    pub hd95_mm: MeanSd,
    pub dice: MeanSd,
}

impl ScoreSummary {
    fn of(scores: &[SegmentationScores]) -> Option<ScoreSummary> {
        let pick = |f: fn(&SegmentationScores) -> f64| MeanSd::of(&scores.iter().map(f).collect::<Vec<_>>());
        Some(ScoreSummary { msd_mm: pick(|s| s.msd_mm)?, hd95_mm: pick(|s| s.hd95_mm)?, dice: pick(|s| s.dice)? })
    }
}

/// One row of Table 3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroupRow {
    /// Group key ("adult-trileaflet", …) or "all".
    pub group: String,
    /// Modality key ("tee", "ct") or "all".
    pub modality: String,
    /// Cases with a report in this row.
    pub n_cases: usize,
    /// Of those, cases with a segmentation evaluation (the n of the mean ± SD).
    pub n_evaluated: usize,
    pub direct: Option<ScoreSummary>,
    pub proposed: Option<ScoreSummary>,
    /// 1 − mean(proposed MSD)/mean(direct MSD).
    pub improvement: Option<f64>,
    /// Largest proposed/direct − 1 of MSD over the row's cases (> 0: a case got worse).
    pub worst_change: Option<f64>,
}

impl GroupRow {
    fn of(group: &str, modality: &str, cases: &[&CaseReport]) -> GroupRow {
        let evaluated: Vec<_> = cases.iter().filter_map(|c| c.segmentation).collect();
        let direct = ScoreSummary::of(&evaluated.iter().map(|e| e.direct).collect::<Vec<_>>());
        let proposed = ScoreSummary::of(&evaluated.iter().map(|e| e.proposed).collect::<Vec<_>>());
        let improvement = match (&direct, &proposed) {
            (Some(d), Some(p)) => Some(1.0 - p.msd_mm.mean / d.msd_mm.mean),
            _ => None,
        };
        let worst_change = evaluated
            .iter()
            .map(|e| e.proposed.msd_mm / e.direct.msd_mm - 1.0)
            .fold(None, |w: Option<f64>, c| Some(w.map_or(c, |w| w.max(c))));
        GroupRow {
            group: group.into(),
            modality: modality.into(),
            n_cases: cases.len(),
            n_evaluated: evaluated.len(),
            direct,
            proposed,
            improvement,
            worst_change,
        }
    }
}

/// One case's mean strain of one leaflet (a point of Fig. 7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseValue {
    pub case_id: String,
    pub value: f64,
}

/// One bar of Fig. 7: a strain measure of one leaflet over one group's cases.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LeafletGroupStrain {
    /// "exact" or "paper".
    pub mode: String,
    pub group: String,
    /// Leaflet name (L, R, N, fused names).
    pub leaflet: String,
    /// "areal", "gl_magnitude" or "effective".
    pub measure: String,
    /// Mean of the cases' (area-weighted) means.
    pub mean: f64,
    /// Smallest triangle value over the cases (the min of their mins).
    pub min: f64,
    /// Largest triangle value over the cases.
    pub max: f64,
    pub cases: Vec<CaseValue>,
}

/// The measures of Fig. 7, in the paper's panel order (A areal, B magnitude, C effective).
pub const MEASURES: [&str; 3] = ["areal", "gl_magnitude", "effective"];

/// A cohort: the reports, the failures and the tables made from them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cohort {
    /// Table 3 rows per group × modality.
    pub groups: Vec<GroupRow>,
    /// Per modality over all groups (the paper's "33 % TEE, 46 % CT").
    pub modalities: Vec<GroupRow>,
    /// All cases.
    pub all: GroupRow,
    /// Fig. 7 bars for both modes.
    pub leaflet_strain: Vec<LeafletGroupStrain>,
    /// Table 4: the reports, in the given order.
    pub cases: Vec<CaseReport>,
    pub failures: Vec<CaseFailure>,
}

/// Sort key of a group or modality name: known names in the paper's order, then others.
pub(crate) fn rank(order: &[&str], name: &str) -> (usize, String) {
    (order.iter().position(|o| *o == name).unwrap_or(order.len()), name.to_string())
}

pub(crate) const GROUP_ORDER: [&str; 3] = ["adult-trileaflet", "adult-bicuspid", "pediatric"];
pub(crate) const MODALITY_ORDER: [&str; 2] = ["tee", "ct"];

fn distinct(mut names: Vec<String>, order: &[&str]) -> Vec<String> {
    names.sort_by_key(|n| rank(order, n));
    names.dedup();
    names
}

impl Cohort {
    /// Summarises the outcomes (failed cases are listed, not counted).
    pub fn from_reports(outcomes: Vec<CaseOutcome>) -> Cohort {
        let (mut cases, mut failures) = (Vec::new(), Vec::new());
        for outcome in outcomes {
            match outcome {
                Ok(report) => cases.push(report),
                Err(failure) => failures.push(failure),
            }
        }
        let modalities = distinct(cases.iter().map(|c| c.modality.clone()).collect(), &MODALITY_ORDER);
        let groups = distinct(cases.iter().map(|c| c.group.clone()).collect(), &GROUP_ORDER);
        let select = |g: Option<&str>, m: Option<&str>| -> Vec<&CaseReport> {
            cases.iter().filter(|c| g.is_none_or(|g| c.group == g) && m.is_none_or(|m| c.modality == m)).collect()
        };
        let mut group_rows = Vec::new();
        for m in &modalities {
            for g in &groups {
                let members = select(Some(g), Some(m));
                if !members.is_empty() {
                    group_rows.push(GroupRow::of(g, m, &members));
                }
            }
        }
        let modality_rows = modalities.iter().map(|m| GroupRow::of("all", m, &select(None, Some(m)))).collect();
        let all = GroupRow::of("all", "all", &select(None, None));
        let mut leaflet_strain = Vec::new();
        for mode in ["exact", "paper"] {
            for g in &groups {
                leaflet_strain.extend(leaflet_bars(mode, g, &select(Some(g), None)));
            }
        }
        Cohort { groups: group_rows, modalities: modality_rows, all, leaflet_strain, cases, failures }
    }

    /// Leaflet names over all cases in display order (the paper's L, N, R, then others).
    pub fn leaflets(&self) -> Vec<String> {
        let names: Vec<String> = self.leaflet_strain.iter().map(|b| b.leaflet.clone()).collect();
        distinct(names, &["L", "N", "R"])
    }

    /// Group names of the cohort in the paper's order.
    pub fn group_names(&self) -> Vec<String> {
        distinct(self.cases.iter().map(|c| c.group.clone()).collect(), &GROUP_ORDER)
    }
}

fn by_mode<'a>(c: &'a CaseReport, mode: &str) -> Option<&'a StrainByLeaflet> {
    let s = c.strain.as_ref()?;
    match mode {
        "exact" => Some(&s.exact),
        _ => Some(&s.paper),
    }
}

fn leaflet_bars(mode: &str, group: &str, cases: &[&CaseReport]) -> Vec<LeafletGroupStrain> {
    let leaflets: Vec<String> = distinct(
        cases.iter().filter_map(|c| by_mode(c, mode)).flat_map(|s| s.keys().filter(|k| *k != "all").cloned()).collect(),
        &["L", "N", "R"],
    );
    let mut bars = Vec::new();
    for leaflet in &leaflets {
        for measure in MEASURES {
            let mut values = Vec::new();
            let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
            for c in cases {
                let Some(summary) = by_mode(c, mode).and_then(|s| s.get(leaflet)) else { continue };
                let stat = match measure {
                    "areal" => summary.areal,
                    "gl_magnitude" => summary.gl_magnitude,
                    _ => summary.effective,
                };
                // A non-finite statistic (a degenerate case) is left out rather than spoiling the bar.
                if !(stat.mean.is_finite() && stat.min.is_finite() && stat.max.is_finite()) {
                    continue;
                }
                values.push(CaseValue { case_id: c.case_id.clone(), value: stat.mean });
                min = min.min(stat.min);
                max = max.max(stat.max);
            }
            let Some(m) = MeanSd::of(&values.iter().map(|v| v.value).collect::<Vec<_>>()) else { continue };
            bars.push(LeafletGroupStrain {
                mode: mode.into(),
                group: group.into(),
                leaflet: leaflet.clone(),
                measure: measure.into(),
                mean: m.mean,
                min,
                max,
                cases: values,
            });
        }
    }
    bars
}

#[cfg(test)]
#[path = "cohort_tests.rs"]
mod tests;
