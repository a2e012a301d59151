//! The cohort's files: cohort.md (Table 3 with the paper's numbers beside ours, Table 4
//! per case, Fig. 7 values per group and leaflet, failed cases), cohort_groups.csv
//! (Table 3), cohort.csv (one row per case × mode × leaflet; a failed case is one row
//! with its error), cohort.json (everything) and the Fig. 7-like PNGs.

use std::path::{Path, PathBuf};

use crate::format::{
    csv_field, csv_number, fixed, group_name, mm, modality_name, pct, stat_pct, stat_pct_paper, table,
};
use crate::markdown::leaflet_order;
use crate::{paper, Cohort, GroupRow, MeanSd, ReportError, StrainSummary};

fn mean_sd(m: Option<MeanSd>, value: fn(f64) -> String) -> String {
    match m {
        Some(MeanSd { mean, sd: Some(sd), .. }) => format!("{} ± {}", value(mean), value(sd)),
        Some(MeanSd { mean, sd: None, .. }) => value(mean),
        None => "–".into(),
    }
}

fn row_label(r: &GroupRow) -> (String, String) {
    let group = match (r.group.as_str(), r.modality.as_str()) {
        ("all", "all") => "All patients".to_string(),
        ("all", _) => "All groups".to_string(),
        (g, _) => group_name(g),
    };
    let modality = if r.modality == "all" { "TEE & CT".to_string() } else { modality_name(&r.modality) };
    (group, modality)
}

fn dice(v: f64) -> String {
    fixed(v, 3)
}

fn table3_row(r: &GroupRow) -> Vec<String> {
    let (group, modality) = row_label(r);
    let msd = |s: &Option<crate::ScoreSummary>| mean_sd(s.map(|s| s.msd_mm), mm);
    let hd = |s: &Option<crate::ScoreSummary>| mean_sd(s.map(|s| s.hd95_mm), mm);
    let di = |s: &Option<crate::ScoreSummary>| mean_sd(s.map(|s| s.dice), dice);
    let reference = paper::table3_row(&r.group, &r.modality);
    let paper_msd = |f: fn(&paper::PaperTable3Row) -> paper::PaperMeanSd| {
        reference.map_or("–".into(), |p| format!("{:.2} ± {:.2}", f(p).mean, f(p).sd))
    };
    let paper_improvement = paper::improvement(&r.group, &r.modality)
        .or_else(|| reference.map(|p| 1.0 - p.proposed_mm.mean / p.direct_mm.mean))
        .map_or("–".into(), |v| format!("{} %", fixed(100.0 * v, 0)));
    vec![
        group,
        modality,
        format!("{}/{}", r.n_evaluated, r.n_cases),
        msd(&r.direct),
        msd(&r.proposed),
        r.improvement.map_or("–".into(), |v| format!("{} %", pct(v))),
        r.worst_change.map_or("–".into(), |v| format!("{} %", pct(v))),
        hd(&r.direct),
        hd(&r.proposed),
        di(&r.direct),
        di(&r.proposed),
        reference.map_or("–".into(), |p| p.n.to_string()),
        paper_msd(|p| p.direct_mm),
        paper_msd(|p| p.proposed_mm),
        paper_improvement,
    ]
}

/// cohort.md.
pub fn cohort_markdown(c: &Cohort) -> String {
    let mut md = String::from("# valvetrack cohort\n\n");
    md.push_str(&format!("{} cases with a report, {} failed.\n\n", c.cases.len(), c.failures.len()));
    md.push_str("## Registration accuracy (paper Table 3)\n\n");
    md.push_str(
        "Mean surface distance (MSD), HD95 and Dice of the propagated closed segmentation against the manual one, \
         mean ± SD over cases (sample SD). n = evaluated/reported cases. Improvement = 1 − mean proposed MSD / mean \
         direct MSD; worst = the largest per-case change of MSD (> 0: worse). The paper's numbers on the right \
         (its improvement as stated in the text for all cases, TEE and CT, else from its printed means).\n\n",
    );
    let header = [
        "Group",
        "Modality",
        "n",
        "Direct MSD (mm)",
        "Proposed MSD (mm)",
        "Improvement",
        "Worst case",
        "Direct HD95 (mm)",
        "Proposed HD95 (mm)",
        "Direct Dice",
        "Proposed Dice",
        "Paper n",
        "Paper direct (mm)",
        "Paper proposed (mm)",
        "Paper improvement",
    ];
    let rows: Vec<Vec<String>> = c.groups.iter().chain(&c.modalities).chain([&c.all]).map(table3_row).collect();
    let mut numeric = vec![false, false];
    numeric.extend([true; 13]);
    md.push_str(&table(&header, &numeric, &rows));
    md.push('\n');
    md.push_str(&table4_markdown(c));
    md.push_str(&fig7_markdown(c));
    if !c.failures.is_empty() {
        md.push_str("## Failed cases\n\n");
        let rows: Vec<Vec<String>> = c.failures.iter().map(|f| vec![f.case.clone(), f.error.clone()]).collect();
        md.push_str(&table(&["Case", "Error"], &[false, false], &rows));
        md.push('\n');
    }
    md
}

fn table4_markdown(c: &Cohort) -> String {
    let mut md = String::from("## Per case (paper Table 4)\n\n");
    md.push_str("Strain over all leaflets, in percent: mean (min & max).\n\n");
    let mut rows = Vec::new();
    for r in &c.cases {
        let kind = format!("{} / {}", group_name(&r.group), modality_name(&r.modality));
        let (direct, proposed) =
            r.segmentation.map_or(("–".into(), "–".into()), |s| (mm(s.direct.msd_mm), mm(s.proposed.msd_mm)));
        let strain = r.strain.as_ref();
        for (mode, by_leaflet) in [("exact", strain.map(|s| &s.exact)), ("paper", strain.map(|s| &s.paper))] {
            let all = by_leaflet.and_then(|b| b.get("all"));
            let show = |f: fn(&StrainSummary) -> &crate::Statistic| all.map_or("–".into(), |a| stat_pct_paper(f(a)));
            let errors = r.errors.iter().map(|e| format!("{}: {}", e.step, e.message)).collect::<Vec<_>>().join("; ");
            rows.push(vec![
                r.case_id.clone(),
                kind.clone(),
                mode.into(),
                direct.clone(),
                proposed.clone(),
                show(|a| &a.effective),
                show(|a| &a.areal),
                show(|a| &a.gl_magnitude),
                errors,
            ]);
        }
    }
    let header: Vec<&str> = crate::markdown::TABLE4_COLUMNS.into_iter().chain(["Errors"]).collect();
    md.push_str(&table(&header, &[false, false, false, true, true, true, true, true, false], &rows));
    md.push_str("\nThe paper's representative cases, for scale:\n\n");
    let rows: Vec<Vec<String>> = paper::TABLE4
        .iter()
        .map(|p| {
            let s = |v: &paper::PaperStrain| format!("{} ({} & {})", printed(v.mean), printed(v.min), printed(v.max));
            vec![
                p.case.to_string(),
                format!("{} / {}", p.kind, modality_name(p.modality)),
                format!("{:.2}", p.direct_mm),
                format!("{:.2}", p.proposed_mm),
                s(&p.effective),
                s(&p.areal),
            ]
        })
        .collect();
    let header = ["Case", "Valve type / Modality", "Direct MD (mm)", "Proposed MD (mm)", "Effective (%)", "Areal (%)"];
    md.push_str(&table(&header, &[false, false, true, true, true, true], &rows));
    md.push('\n');
    md
}

/// A paper number as printed: shortest form, at least one decimal (8.0, 2.15).
fn printed(v: f64) -> String {
    if v.fract() == 0.0 {
        format!("{v:.1}")
    } else {
        format!("{v}")
    }
}

fn fig7_markdown(c: &Cohort) -> String {
    let mut md = String::from("## Strain per group and leaflet (paper Fig. 7)\n\n");
    md.push_str(
        "Exact mode. Mean of the cases' mean strain [smallest, largest triangle value over the cases], percent; \
         the paper's group means where its text states them.\n\n",
    );
    let mut rows = Vec::new();
    for group in c.group_names() {
        for leaflet in c.leaflets() {
            let bar = |measure: &str| {
                c.leaflet_strain
                    .iter()
                    .find(|b| b.mode == "exact" && b.group == group && b.leaflet == leaflet && b.measure == measure)
            };
            let Some(areal) = bar("areal") else { continue };
            let show = |m: &str| {
                bar(m).map_or("–".into(), |b| stat_pct(&crate::Statistic { mean: b.mean, min: b.min, max: b.max }))
            };
            let reference = paper::fig7_mean(&group, &leaflet);
            rows.push(vec![
                group_name(&group),
                leaflet.clone(),
                areal.cases.len().to_string(),
                show("areal"),
                show("gl_magnitude"),
                show("effective"),
                reference.map_or("–".into(), |p| format!("{:.1}", p.areal)),
                reference.map_or("–".into(), |p| format!("{:.1}", p.gl_magnitude)),
            ]);
        }
    }
    let header = [
        "Group",
        "Leaflet",
        "n",
        "Areal (%)",
        "GL magnitude (%)",
        "Effective (%)",
        "Paper areal mean (%)",
        "Paper GL magnitude mean (%)",
    ];
    md.push_str(&table(&header, &[false, false, true, true, true, true, true, true], &rows));
    md.push('\n');
    md
}

/// cohort_groups.csv: Table 3 rows (ours), one per group × modality, per modality, all.
pub fn cohort_groups_csv(c: &Cohort) -> String {
    let mut out = String::from(
        "group,modality,n_cases,n_evaluated,direct_msd_mean_mm,direct_msd_sd_mm,proposed_msd_mean_mm,\
         proposed_msd_sd_mm,improvement,worst_change,direct_hd95_mean_mm,proposed_hd95_mean_mm,direct_dice_mean,\
         proposed_dice_mean\n",
    );
    for r in c.groups.iter().chain(&c.modalities).chain([&c.all]) {
        let d = r.direct;
        let p = r.proposed;
        let fields = [
            csv_field(&r.group),
            csv_field(&r.modality),
            r.n_cases.to_string(),
            r.n_evaluated.to_string(),
            csv_number(d.map(|s| s.msd_mm.mean)),
            csv_number(d.and_then(|s| s.msd_mm.sd)),
            csv_number(p.map(|s| s.msd_mm.mean)),
            csv_number(p.and_then(|s| s.msd_mm.sd)),
            csv_number(r.improvement),
            csv_number(r.worst_change),
            csv_number(d.map(|s| s.hd95_mm.mean)),
            csv_number(p.map(|s| s.hd95_mm.mean)),
            csv_number(d.map(|s| s.dice.mean)),
            csv_number(p.map(|s| s.dice.mean)),
        ];
        out.push_str(&fields.join(","));
        out.push('\n');
    }
    out
}

/// cohort.csv: one row per case × mode × leaflet with the case's segmentation scores;
/// a failed case (or one without strain) is one row with the error.
pub fn cohort_cases_csv(c: &Cohort) -> String {
    let mut out = String::from(
        "case_id,group,modality,status,error,direct_msd_mm,direct_hd95_mm,direct_dice,proposed_msd_mm,\
         proposed_hd95_mm,proposed_dice,improvement,mode,leaflet,areal_mean,areal_min,areal_max,effective_mean,\
         effective_min,effective_max,gl_magnitude_mean,gl_magnitude_min,gl_magnitude_max\n",
    );
    let blank_strain = [""; 11].join(",");
    for f in &c.failures {
        out.push_str(&format!("{},,,failed,{},{}\n", csv_field(&f.case), csv_field(&f.error), [""; 18].join(",")));
    }
    for r in &c.cases {
        let s = r.segmentation;
        let errors = r.errors.iter().map(|e| format!("{}: {}", e.step, e.message)).collect::<Vec<_>>().join("; ");
        let head = [
            csv_field(&r.case_id),
            csv_field(&r.group),
            csv_field(&r.modality),
            if r.errors.is_empty() { "ok".into() } else { "partial".into() },
            csv_field(&errors),
            csv_number(s.map(|s| s.direct.msd_mm)),
            csv_number(s.map(|s| s.direct.hd95_mm)),
            csv_number(s.map(|s| s.direct.dice)),
            csv_number(s.map(|s| s.proposed.msd_mm)),
            csv_number(s.map(|s| s.proposed.hd95_mm)),
            csv_number(s.map(|s| s.proposed.dice)),
            csv_number(s.map(|s| s.improvement)),
        ]
        .join(",");
        let Some(strain) = &r.strain else {
            out.push_str(&format!("{head},{blank_strain}\n"));
            continue;
        };
        for (mode, by_leaflet) in [("exact", &strain.exact), ("paper", &strain.paper)] {
            for leaflet in leaflet_order(by_leaflet) {
                let v = &by_leaflet[leaflet];
                let stats = [v.areal, v.effective, v.gl_magnitude]
                    .iter()
                    .flat_map(|st| [st.mean, st.min, st.max])
                    .map(|x| csv_number(Some(x)))
                    .collect::<Vec<_>>()
                    .join(",");
                out.push_str(&format!("{head},{mode},{},{stats}\n", csv_field(leaflet)));
            }
        }
    }
    out
}

/// The files [`write_cohort`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct CohortFiles {
    pub json: PathBuf,
    pub markdown: PathBuf,
    pub cases_csv: PathBuf,
    pub groups_csv: PathBuf,
    /// Fig. 7 for the exact and the paper mode.
    pub strain_figures: Vec<PathBuf>,
}

/// Writes cohort.json, cohort.md, cohort.csv, cohort_groups.csv, cohort_strain_exact.png
/// and cohort_strain_paper.png into `dir` (which must exist), each atomically.
pub fn write_cohort(dir: &Path, c: &Cohort) -> Result<CohortFiles, ReportError> {
    let write = |name: &str, text: &str| -> Result<PathBuf, ReportError> {
        let path = dir.join(name);
        vt_atomic_file::write_bytes(&path, text.as_bytes())
            .map_err(|source| ReportError::Io { path: path.clone(), source })?;
        Ok(path)
    };
    let json_path = dir.join("cohort.json");
    let json =
        serde_json::to_string_pretty(c).map_err(|e| ReportError::Json { path: json_path, message: e.to_string() })?;
    let files = CohortFiles {
        json: write("cohort.json", &json)?,
        markdown: write("cohort.md", &cohort_markdown(c))?,
        cases_csv: write("cohort.csv", &cohort_cases_csv(c))?,
        groups_csv: write("cohort_groups.csv", &cohort_groups_csv(c))?,
        strain_figures: vec![dir.join("cohort_strain_exact.png"), dir.join("cohort_strain_paper.png")],
    };
    for (path, mode) in files.strain_figures.iter().zip(["exact", "paper"]) {
        crate::strain_figure_png(path, c, mode)?;
    }
    Ok(files)
}

#[cfg(test)]
#[path = "cohort_tables_tests.rs"]
mod tests;
