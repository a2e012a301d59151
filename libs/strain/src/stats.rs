//! Area-weighted per-leaflet statistics of strain measures (DESIGN §1 step 12, §7).

use std::collections::BTreeMap;

use serde::Serialize;

use crate::{StrainError, StrainMeasures};

/// Area-weighted mean, and min and max, of one strain measure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct Statistic {
    pub mean: f64,
    pub min: f64,
    pub max: f64,
}

/// The three reported measures of one group, with report.json's keys (DESIGN §7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub struct StrainSummary {
    /// Areal strain J − 1.
    pub areal: Statistic,
    /// sqrt(E:E) of the 3D Green–Lagrange tensor.
    pub gl_magnitude: Statistic,
    /// sqrt(E':E'), E' = E − tr(E)/3 I.
    pub effective: Statistic,
}

/// Statistics over all included triangles and per group (leaflet label).
/// Serialises as {"all": {…}, "<label>": {…}, …}; use [`StrainStatistics::by_name`]
/// for leaflet names as keys.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrainStatistics {
    pub all: StrainSummary,
    #[serde(flatten)]
    pub groups: BTreeMap<u16, StrainSummary>,
}

impl StrainStatistics {
    /// {"all": …, name: …} with `names` mapping group label → leaflet name (e.g. 1 → "L");
    /// a label without a name keeps its number as key.
    pub fn by_name(&self, names: &BTreeMap<u16, String>) -> BTreeMap<String, StrainSummary> {
        let mut out = BTreeMap::new();
        out.insert("all".to_string(), self.all);
        for (label, summary) in &self.groups {
            let key = names.get(label).cloned().unwrap_or_else(|| label.to_string());
            out.insert(key, *summary);
        }
        out
    }
}

/// Area-weighted statistics of `measures` (one per triangle) with `weights` (reference
/// areas) grouped by `groups` (leaflet labels). `include`, if given, selects the
/// triangles that count (e.g. u ∈ [0.1, 0.9]). Sums run sequentially in triangle order,
/// so the result is bit-reproducible.
pub fn area_weighted_statistics(
    measures: &[StrainMeasures],
    weights: &[f64],
    groups: &[u16],
    include: Option<&[bool]>,
) -> Result<StrainStatistics, StrainError> {
    let n = measures.len();
    for (what, got) in [("weights (one per triangle)", weights.len()), ("groups (one per triangle)", groups.len())] {
        if got != n {
            return Err(StrainError::Length { what, expected: n, got });
        }
    }
    if let Some(mask) = include {
        if mask.len() != n {
            return Err(StrainError::Length { what: "include mask (one per triangle)", expected: n, got: mask.len() });
        }
    }
    if weights.iter().any(|w| !w.is_finite() || *w < 0.0) {
        return Err(StrainError::NonFinite { what: "weights (must be finite and ≥ 0)" });
    }
    let selected = |t: usize| include.is_none_or(|m| m[t]);
    let all_members: Vec<usize> = (0..n).filter(|&t| selected(t)).collect();
    let all = summarise(measures, weights, &all_members).ok_or(StrainError::NoTriangles { group: None })?;
    let mut members: BTreeMap<u16, Vec<usize>> = BTreeMap::new();
    for &t in &all_members {
        members.entry(groups[t]).or_default().push(t);
    }
    let mut by_group = BTreeMap::new();
    for (label, list) in members {
        let summary = summarise(measures, weights, &list).ok_or(StrainError::NoTriangles { group: Some(label) })?;
        by_group.insert(label, summary);
    }
    Ok(StrainStatistics { all, groups: by_group })
}

fn summarise(measures: &[StrainMeasures], weights: &[f64], members: &[usize]) -> Option<StrainSummary> {
    let total: f64 = members.iter().map(|&t| weights[t]).sum();
    if members.is_empty() || !(total > 0.0) {
        return None;
    }
    let stat = |value: &dyn Fn(&StrainMeasures) -> f64| {
        let mut sum = 0.0;
        let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
        for &t in members {
            let x = value(&measures[t]);
            sum += weights[t] * x;
            min = min.min(x);
            max = max.max(x);
        }
        Statistic { mean: sum / total, min, max }
    };
    Some(StrainSummary {
        areal: stat(&|m| m.areal),
        gl_magnitude: stat(&|m| m.magnitude),
        effective: stat(&|m| m.effective),
    })
}
