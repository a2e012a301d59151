//! The results of the later steps ↔ messages: the FE closure (frames and summary), the
//! tracking (prior, synthetic image, φ3, proposed segmentation, tracked mesh), the strain
//! (per-triangle fields and per-leaflet statistics) and the case report.

use std::collections::BTreeMap;
use std::sync::Arc;

use vt_pipeline::{FeClosure, FeFrame, PriorMap, StrainArrays, StrainResult, Tracking};
use vt_report::{CaseReport, FeSummary, Statistic, StrainReport, StrainSummary};

use super::grid::{
    binary_gray_from_msg, binary_gray_to_msg, field_from_msg, field_to_msg, gray_from_msg, gray_to_msg, label_from_msg,
    label_to_msg, registration_from_msg, registration_to_msg,
};
use super::mesh::{mesh_from_msg, mesh_to_msg};
use crate::GraphError;

type FeClosureMsg = vt_msgs::FeClosure;
type TrackingMsg = vt_msgs::TrackingResult;
type StrainMsg = vt_msgs::StrainResult;
type ReportMsg = vt_msgs::CaseReport;

fn to_u32(value: usize, what: &'static str) -> Result<u32, GraphError> {
    u32::try_from(value).map_err(|_| GraphError::Unrepresentable { what, problem: format!("{value} exceeds u32") })
}

pub fn fe_summary_to_msg(s: &FeSummary) -> Result<vt_msgs::FeSummary, GraphError> {
    Ok(vt_msgs::FeSummary {
        converged: s.converged,
        steps: to_u32(s.steps, "FE steps")?,
        newton_iterations: to_u32(s.newton_iterations, "FE Newton iterations")?,
        min_gap_mm: s.min_gap_mm,
        triangles: to_u32(s.triangles, "FE triangles")?,
        simulated_time_s: s.simulated_time_s,
    })
}

pub fn fe_summary_from_msg(m: &vt_msgs::FeSummary) -> FeSummary {
    FeSummary {
        converged: m.converged,
        steps: m.steps as usize,
        newton_iterations: m.newton_iterations as usize,
        min_gap_mm: m.min_gap_mm,
        triangles: m.triangles as usize,
        simulated_time_s: m.simulated_time_s,
    }
}

/// The kept frames (index k of count N, role `fe_frame`) and the summary.
pub fn fe_to_msg(fe: &FeClosure) -> Result<FeClosureMsg, GraphError> {
    let count = to_u32(fe.frames.len(), "FE frames")?;
    let frames = fe
        .frames
        .iter()
        .enumerate()
        .map(|(k, f)| {
            Ok(vt_msgs::FeFrame {
                header: Default::default(),
                index: k as u32,
                count,
                time_s: f.time_s,
                mesh: mesh_to_msg(&f.mesh, "fe_frame")?,
            })
        })
        .collect::<Result<Vec<_>, GraphError>>()?;
    Ok(FeClosureMsg {
        header: Default::default(),
        outcome: Default::default(),
        summary: fe_summary_to_msg(&fe.summary)?,
        has_summary: true,
        frames,
    })
}

/// The closure of a message: at least two frames, numbered in order, one topology.
pub fn fe_from_msg(m: &FeClosureMsg) -> Result<FeClosure, GraphError> {
    let n = m.frames.len();
    if n < 2 {
        return Err(GraphError::malformed::<FeClosureMsg>("frames", format!("{n} frame(s), expected at least 2")));
    }
    if !m.has_summary {
        return Err(GraphError::malformed::<FeClosureMsg>("has_summary", "a finished closure always has a summary"));
    }
    let mut frames = Vec::with_capacity(n);
    for (k, f) in m.frames.iter().enumerate() {
        if f.index as usize != k || f.count as usize != n {
            return Err(GraphError::malformed::<FeClosureMsg>(
                format!("frames[{k}]"),
                format!("numbered {} of {}, expected {k} of {n}", f.index, f.count),
            ));
        }
        let mesh = mesh_from_msg(&f.mesh).map_err(|e| e.within::<FeClosureMsg>(&format!("frames[{k}].mesh")))?;
        frames.push(FeFrame { time_s: f.time_s, mesh });
    }
    let first = &frames[0].mesh;
    if let Some(k) =
        frames.iter().position(|f| f.mesh.vertices.len() != first.vertices.len() || f.mesh.triangles != first.triangles)
    {
        return Err(GraphError::malformed::<FeClosureMsg>(
            format!("frames[{k}].mesh"),
            "has other vertices or triangles than frame 0 (frames share the open mesh's topology)",
        ));
    }
    Ok(FeClosure { frames, summary: fe_summary_from_msg(&m.summary) })
}

/// The tracking's values (header and outcome left for the caller).
pub fn tracking_to_msg(t: &Tracking) -> Result<TrackingMsg, GraphError> {
    let mut m = TrackingMsg::default();
    match &t.prior {
        PriorMap::Registration { binaries, steps } => {
            for b in binaries {
                m.prior_binaries.push(binary_gray_to_msg(b, "binary_frame")?);
            }
            for (k, r) in steps.iter().enumerate() {
                m.prior_steps.push(registration_to_msg(r, &format!("phi{}", k + 1))?);
            }
        }
        PriorMap::Extension(field) => m.prior_extension.push(field_to_msg(field, "prior_warp")?),
    }
    m.synthetic = gray_to_msg(&t.synthetic, "synthetic_closed")?;
    m.phi3 = registration_to_msg(&t.phi3, "phi3")?;
    m.proposed = label_to_msg(&t.proposed, "proposed_segmentation")?;
    m.tracked = mesh_to_msg(&t.tracked, "tracked_closed")?;
    Ok(m)
}

fn prior_from_msg(m: &TrackingMsg) -> Result<PriorMap, GraphError> {
    let within = |field: String| move |e: GraphError| e.within::<TrackingMsg>(&field);
    match (m.prior_extension.len(), m.prior_steps.len(), m.prior_binaries.len()) {
        (1, 0, 0) => Ok(PriorMap::Extension(Arc::new(
            field_from_msg(&m.prior_extension[0]).map_err(within("prior_extension[0]".into()))?,
        ))),
        (0, steps, binaries) if binaries >= 2 && binaries == steps + 1 => {
            let binaries = (m.prior_binaries.iter().enumerate())
                .map(|(k, b)| binary_gray_from_msg(b).map_err(within(format!("prior_binaries[{k}]"))))
                .collect::<Result<Vec<_>, _>>()?;
            let steps = (m.prior_steps.iter().enumerate())
                .map(|(k, r)| registration_from_msg(r).map_err(within(format!("prior_steps[{k}]"))))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(PriorMap::Registration { binaries, steps })
        }
        (e, s, b) => Err(GraphError::malformed::<TrackingMsg>(
            "prior_extension",
            format!(
                "{e} extension field(s), {s} registration(s), {b} binary frame(s): expected one field, or N ≥ 2 \
                 frames and N − 1 registrations"
            ),
        )),
    }
}

pub fn tracking_from_msg(m: &TrackingMsg) -> Result<Tracking, GraphError> {
    let within = |field: &'static str| move |e: GraphError| e.within::<TrackingMsg>(field);
    Ok(Tracking {
        prior: prior_from_msg(m)?,
        synthetic: gray_from_msg(&m.synthetic).map_err(within("synthetic"))?,
        phi3: registration_from_msg(&m.phi3).map_err(within("phi3"))?,
        proposed: label_from_msg(&m.proposed).map_err(within("proposed"))?,
        tracked: mesh_from_msg(&m.tracked).map_err(within("tracked"))?,
    })
}

const MODES: [&str; 2] = ["exact", "paper"];

fn field_msg(mode: &str, a: &StrainArrays) -> vt_msgs::StrainField {
    vt_msgs::StrainField {
        mode: mode.to_string(),
        areal: a.areal.clone(),
        gl_magnitude: a.gl_magnitude.clone(),
        effective: a.effective.clone(),
    }
}

fn statistic_msg(s: &Statistic) -> vt_msgs::Statistic {
    vt_msgs::Statistic { mean: s.mean, min: s.min, max: s.max }
}

fn statistic(s: &vt_msgs::Statistic) -> Statistic {
    Statistic { mean: s.mean, min: s.min, max: s.max }
}

/// Both modes' fields, the weights and one LeafletStatistics per (mode, leaflet).
pub fn strain_to_msg(s: &StrainResult) -> StrainMsg {
    let mut statistics = Vec::new();
    for (mode, table) in MODES.into_iter().zip([&s.report.exact, &s.report.paper]) {
        for (leaflet, summary) in table {
            statistics.push(vt_msgs::LeafletStatistics {
                leaflet: leaflet.clone(),
                mode: mode.to_string(),
                areal: statistic_msg(&summary.areal),
                gl_magnitude: statistic_msg(&summary.gl_magnitude),
                effective: statistic_msg(&summary.effective),
            });
        }
    }
    StrainMsg {
        header: Default::default(),
        outcome: Default::default(),
        exact: field_msg("exact", &s.exact),
        paper: field_msg("paper", &s.paper),
        reference_areas: s.reference_areas.clone(),
        statistics,
    }
}

fn arrays_from_msg(f: &vt_msgs::StrainField, mode: &str, n: usize) -> Result<StrainArrays, GraphError> {
    if f.mode != mode {
        return Err(GraphError::malformed::<StrainMsg>(
            format!("{mode}.mode"),
            format!("`{}`, expected `{mode}`", f.mode),
        ));
    }
    for (name, values) in [("areal", &f.areal), ("gl_magnitude", &f.gl_magnitude), ("effective", &f.effective)] {
        if values.len() != n {
            return Err(GraphError::malformed::<StrainMsg>(
                format!("{mode}.{name}"),
                format!("{} values for {n} triangles (reference_areas)", values.len()),
            ));
        }
    }
    Ok(StrainArrays { areal: f.areal.clone(), gl_magnitude: f.gl_magnitude.clone(), effective: f.effective.clone() })
}

pub fn strain_from_msg(m: &StrainMsg) -> Result<StrainResult, GraphError> {
    let n = m.reference_areas.len();
    let exact = arrays_from_msg(&m.exact, "exact", n)?;
    let paper = arrays_from_msg(&m.paper, "paper", n)?;
    let mut tables: [BTreeMap<String, StrainSummary>; 2] = Default::default();
    for (k, s) in m.statistics.iter().enumerate() {
        let field = || format!("statistics[{k}]");
        let mode = MODES.iter().position(|&x| x == s.mode).ok_or_else(|| {
            GraphError::malformed::<StrainMsg>(
                format!("{}.mode", field()),
                format!("`{}`, expected exact or paper", s.mode),
            )
        })?;
        let summary = StrainSummary {
            areal: statistic(&s.areal),
            gl_magnitude: statistic(&s.gl_magnitude),
            effective: statistic(&s.effective),
        };
        if tables[mode].insert(s.leaflet.clone(), summary).is_some() {
            return Err(GraphError::malformed::<StrainMsg>(
                format!("{}.leaflet", field()),
                format!("`{}` appears twice in mode {}", s.leaflet, s.mode),
            ));
        }
    }
    let [exact_table, paper_table] = tables;
    Ok(StrainResult {
        exact,
        paper,
        reference_areas: m.reference_areas.clone(),
        report: StrainReport { exact: exact_table, paper: paper_table },
    })
}

/// report.json exactly as `write_outputs` writes it (pretty, with a final newline).
pub fn report_json(report: &CaseReport) -> Result<String, GraphError> {
    let mut text = serde_json::to_string_pretty(report)
        .map_err(|e| GraphError::Unrepresentable { what: "the case report", problem: e.to_string() })?;
    text.push('\n');
    Ok(text)
}

/// The report's headline numbers (NaN where not evaluated), its errors and report.json.
pub fn report_to_msg(report: &CaseReport, out_dir: &str) -> Result<ReportMsg, GraphError> {
    let direct = report.segmentation.map(|s| s.direct).or(report.direct_segmentation);
    let proposed = report.segmentation.map(|s| s.proposed);
    Ok(ReportMsg {
        header: Default::default(),
        group: report.group.clone(),
        modality: report.modality.clone(),
        complete: report.errors.is_empty(),
        msd_direct_mm: direct.map_or(f64::NAN, |s| s.msd_mm),
        msd_proposed_mm: proposed.map_or(f64::NAN, |s| s.msd_mm),
        dice_direct: direct.map_or(f64::NAN, |s| s.dice),
        dice_proposed: proposed.map_or(f64::NAN, |s| s.dice),
        errors: report.errors.iter().map(|e| format!("{}: {}", e.step, e.message)).collect(),
        out_dir: out_dir.to_string(),
        report_json: report_json(report)?,
    })
}

/// The report of a message: report.json parsed, and checked against the headline fields.
pub fn report_from_msg(m: &ReportMsg) -> Result<CaseReport, GraphError> {
    let report: CaseReport = serde_json::from_str(&m.report_json)
        .map_err(|e| GraphError::malformed::<ReportMsg>("report_json", e.to_string()))?;
    let expected = report_to_msg(&report, &m.out_dir)?;
    let same = |a: f64, b: f64| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
    let checks = [
        ("group", m.group == expected.group),
        ("modality", m.modality == expected.modality),
        ("complete", m.complete == expected.complete),
        ("errors", m.errors == expected.errors),
        ("msd_direct_mm", same(m.msd_direct_mm, expected.msd_direct_mm)),
        ("msd_proposed_mm", same(m.msd_proposed_mm, expected.msd_proposed_mm)),
        ("dice_direct", same(m.dice_direct, expected.dice_direct)),
        ("dice_proposed", same(m.dice_proposed, expected.dice_proposed)),
    ];
    if let Some((field, _)) = checks.iter().find(|(_, ok)| !ok) {
        return Err(GraphError::malformed::<ReportMsg>(*field, "differs from report_json"));
    }
    Ok(report)
}
