//! `report.md`: one case as the paper presents it — its row of Table 3 (segmentation
//! distance, direct vs proposed) and of Table 4 (mean strain with min & max), then
//! per-leaflet strain in both modes, the FE closure, the ground-truth comparison of a
//! phantom, the errors of failed steps and the timing table.

use std::collections::BTreeMap;
use std::path::Path;

use crate::format::{fixed, group_name, mm, modality_name, pct, stat_pct, stat_pct_paper, table};
use crate::{
    CaseReport, LeafletStrainError, ReportError, SegmentationEvaluation, StrainByLeaflet, StrainReport, TruthComparison,
};

/// The pipeline's step names in the order they run (timings are listed in this order,
/// unknown steps after them alphabetically, "total" last).
pub const STEP_ORDER: [&str; 8] =
    ["direct_registration", "medial", "fe", "fe_prior", "synthetic_registration", "strain", "evaluation", "outputs"];

/// The report of one case as Markdown.
pub fn case_markdown(r: &CaseReport) -> String {
    let mut md = format!("# valvetrack report: {}\n\n", r.case_id);
    md.push_str(&format!(
        "{} · {} · valvetrack {} · parameters `{}`\n\n",
        group_name(&r.group),
        modality_name(&r.modality),
        r.valvetrack_version,
        r.parameters_hash
    ));
    md.push_str(
        "Strains are relative to the open valve, in percent: mean [min, max] over the leaflet, area-weighted. ",
    );
    md.push_str("*exact*: F = F2·F1 from open to tracked closed; *paper*: E_FE + E_2D summed as in the paper.\n\n");
    if let Some(seg) = &r.segmentation {
        md.push_str(&segmentation_section(seg));
    } else if let Some(direct) = &r.direct_segmentation {
        md.push_str(&format!(
            "## Segmentation tracking (paper Table 3)\n\nDirect registration only (the FE-augmented tracking \
             failed, see Errors): MSD {} mm, HD95 {} mm, Dice {}.\n\n",
            mm(direct.msd_mm),
            mm(direct.hd95_mm),
            fixed(direct.dice, 3)
        ));
    }
    md.push_str(&table4_section(r));
    if let Some(strain) = &r.strain {
        md.push_str(&leaflet_section(strain));
    }
    if let Some(fe) = &r.fe {
        md.push_str("## FE closure\n\n");
        let rows = vec![
            vec!["Converged".into(), if fe.converged { "yes".into() } else { "no".into() }],
            vec!["Steps".into(), fe.steps.to_string()],
            vec!["Newton iterations".into(), fe.newton_iterations.to_string()],
            vec!["Smallest gap (mm)".into(), fixed(fe.min_gap_mm, 3)],
            vec!["Triangles".into(), fe.triangles.to_string()],
            vec!["Simulated time (s)".into(), fixed(fe.simulated_time_s, 3)],
        ];
        md.push_str(&table(&["", "value"], &[false, true], &rows));
        md.push('\n');
    }
    if let Some(truth) = &r.truth {
        md.push_str(&truth_section(truth));
    }
    if !r.errors.is_empty() {
        md.push_str("## Errors\n\nThese steps failed; the case continued without their results.\n\n");
        let rows: Vec<Vec<String>> = r.errors.iter().map(|e| vec![e.step.clone(), e.message.clone()]).collect();
        md.push_str(&table(&["Step", "Error"], &[false, false], &rows));
        md.push('\n');
    }
    md.push_str(&timing_section(&r.timings_s));
    md
}

/// Writes [`case_markdown`] to `path` (report.md), atomically.
/// The columns of the paper's Table 4 (per-case rows), shared by report.md and cohort.md.
pub(crate) const TABLE4_COLUMNS: [&str; 8] = [
    "Case",
    "Valve type / Modality",
    "Mode",
    "Direct MD (mm)",
    "Proposed MD (mm)",
    "Mean effective strain (%) (min & max)",
    "Mean areal strain (%) (min & max)",
    "Mean GL magnitude (%) (min & max)",
];

pub fn write_case_markdown(path: &Path, r: &CaseReport) -> Result<(), ReportError> {
    vt_atomic_file::write_bytes(path, case_markdown(r).as_bytes())
        .map_err(|source| ReportError::Io { path: path.to_path_buf(), source })
}

fn segmentation_section(seg: &SegmentationEvaluation) -> String {
    let mut md = String::from("## Segmentation tracking (paper Table 3)\n\n");
    md.push_str("Propagated closed segmentation against the manual closed segmentation.\n\n");
    let row = |name: &str, s: &crate::SegmentationScores| {
        vec![name.to_string(), mm(s.msd_mm), mm(s.hd95_mm), fixed(s.dice, 3)]
    };
    let rows = vec![row("Direct", &seg.direct), row("Proposed (FE-augmented)", &seg.proposed)];
    md.push_str(&table(&["Registration", "MSD (mm)", "HD95 (mm)", "Dice"], &[false, true, true, true], &rows));
    md.push_str(&format!(
        "\nImprovement of the mean surface distance: {} % (1 − proposed/direct).\n\n",
        pct(seg.improvement)
    ));
    md
}

/// The paper's Table 4 row (all leaflets), one line per strain mode.
fn table4_section(r: &CaseReport) -> String {
    let mut md = String::from("## Case summary (paper Table 4)\n\n");
    let Some(strain) = &r.strain else {
        md.push_str("No strain: the FE-augmented tracking did not finish (see Errors).\n\n");
        return md;
    };
    let (direct, proposed) = match &r.segmentation {
        Some(s) => (mm(s.direct.msd_mm), mm(s.proposed.msd_mm)),
        None => ("–".to_string(), "–".to_string()),
    };
    let kind = format!("{} / {}", group_name(&r.group), modality_name(&r.modality));
    let mut rows = Vec::new();
    for (mode, by_leaflet) in [("exact", &strain.exact), ("paper", &strain.paper)] {
        let Some(all) = by_leaflet.get("all") else { continue };
        rows.push(vec![
            r.case_id.clone(),
            kind.clone(),
            mode.to_string(),
            direct.clone(),
            proposed.clone(),
            stat_pct_paper(&all.effective),
            stat_pct_paper(&all.areal),
            stat_pct_paper(&all.gl_magnitude),
        ]);
    }
    let header = TABLE4_COLUMNS;
    md.push_str(&table(&header, &[false, false, false, true, true, true, true, true], &rows));
    md.push('\n');
    md
}

/// Leaflet keys in display order: L, R, N, then other names, "all" last.
pub fn leaflet_order(by_leaflet: &StrainByLeaflet) -> Vec<&str> {
    let rank = |k: &str| match k {
        "L" => 0,
        "R" => 1,
        "N" => 2,
        "all" => 4,
        _ => 3,
    };
    let mut keys: Vec<&str> = by_leaflet.keys().map(String::as_str).collect();
    keys.sort_by_key(|k| (rank(k), k.to_string()));
    keys
}

fn leaflet_section(strain: &StrainReport) -> String {
    let mut md = String::from("## Strain per leaflet\n\n");
    let mut rows = Vec::new();
    for (mode, by_leaflet) in [("exact", &strain.exact), ("paper", &strain.paper)] {
        for key in leaflet_order(by_leaflet) {
            let s = &by_leaflet[key];
            rows.push(vec![
                mode.to_string(),
                key.to_string(),
                stat_pct(&s.areal),
                stat_pct(&s.effective),
                stat_pct(&s.gl_magnitude),
            ]);
        }
    }
    let header = ["Mode", "Leaflet", "Areal strain (%)", "Effective strain (%)", "GL magnitude (%)"];
    md.push_str(&table(&header, &[false, false, true, true, true], &rows));
    md.push('\n');
    md
}

fn truth_section(t: &TruthComparison) -> String {
    let mut md = String::from("## Against the phantom's ground truth\n\n");
    md.push_str(&format!(
        "Mean distance to the true closed mid-surface: tracked {} mm, FE synthetic closed {} mm.\n\n",
        mm(t.tracked_mesh_msd_mm),
        mm(t.synthetic_mesh_msd_mm)
    ));
    md.push_str("Strain errors in percentage points: mean error (ours − truth) / per-location RMSE.\n\n");
    let mut rows = Vec::new();
    for (mode, errors) in [("exact", &t.exact), ("paper", &t.paper)] {
        for (leaflet, e) in ordered(errors) {
            let pair = |s: &crate::StrainError| format!("{} / {}", pct(s.mean_error), pct(s.rmse));
            rows.push(vec![
                mode.to_string(),
                leaflet.to_string(),
                pair(&e.areal),
                pair(&e.effective),
                pair(&e.gl_magnitude),
            ]);
        }
    }
    let header = ["Mode", "Leaflet", "Areal (pts)", "Effective (pts)", "GL magnitude (pts)"];
    md.push_str(&table(&header, &[false, false, true, true, true], &rows));
    md.push('\n');
    md
}

fn ordered(errors: &BTreeMap<String, LeafletStrainError>) -> Vec<(&str, &LeafletStrainError)> {
    let mut v: Vec<(&str, &LeafletStrainError)> = errors.iter().map(|(k, e)| (k.as_str(), e)).collect();
    let rank = |k: &str| ["L", "R", "N"].iter().position(|n| *n == k).unwrap_or(if k == "all" { 4 } else { 3 });
    v.sort_by_key(|(k, _)| (rank(k), k.to_string()));
    v
}

fn timing_section(timings: &BTreeMap<String, f64>) -> String {
    let mut md = String::from("## Timings\n\n");
    let rank = |k: &str| STEP_ORDER.iter().position(|s| *s == k).unwrap_or(if k == "total" { 99 } else { 50 });
    let mut steps: Vec<(&String, &f64)> = timings.iter().collect();
    steps.sort_by_key(|(k, _)| (rank(k), k.to_string()));
    let rows: Vec<Vec<String>> = steps.iter().map(|(k, v)| vec![k.to_string(), fixed(**v, 2)]).collect();
    md.push_str(&table(&["Step", "Time (s)"], &[false, true], &rows));
    md
}

#[cfg(test)]
#[path = "markdown_tests.rs"]
mod tests;
