//! The paper's reported numbers, as data, so cohort tables can show ours beside them.
//! Source: the method paper's Table 3 (registration accuracy), Table 4 (representative
//! cases) and the text of its Fig. 7 section. Units as printed there: mm and percent.
//! Group and modality use our keys ("adult-trileaflet", "tee", …).

/// A mean ± SD as printed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperMeanSd {
    pub mean: f64,
    pub sd: f64,
}

const fn msd(mean: f64, sd: f64) -> PaperMeanSd {
    PaperMeanSd { mean, sd }
}

/// A row of Table 3: mean surface distance (mm) of the propagated closed segmentation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperTable3Row {
    pub group: &'static str,
    pub modality: &'static str,
    pub n: usize,
    pub direct_mm: PaperMeanSd,
    pub proposed_mm: PaperMeanSd,
}

pub const TABLE3: [PaperTable3Row; 4] = [
    PaperTable3Row {
        group: "adult-trileaflet",
        modality: "tee",
        n: 11,
        direct_mm: msd(2.52, 0.56),
        proposed_mm: msd(1.68, 0.52),
    },
    PaperTable3Row {
        group: "adult-bicuspid",
        modality: "tee",
        n: 3,
        direct_mm: msd(3.69, 0.34),
        proposed_mm: msd(2.04, 0.59),
    },
    PaperTable3Row {
        group: "adult-trileaflet",
        modality: "ct",
        n: 2,
        direct_mm: msd(7.47, 0.25),
        proposed_mm: msd(4.91, 0.83),
    },
    PaperTable3Row {
        group: "pediatric",
        modality: "ct",
        n: 4,
        direct_mm: msd(6.44, 2.32),
        proposed_mm: msd(3.49, 1.68),
    },
];

/// Table 3's "All patients" row (TEE & CT, n = 20).
pub const TABLE3_ALL: PaperTable3Row =
    PaperTable3Row { group: "all", modality: "all", n: 20, direct_mm: msd(3.70, 2.30), proposed_mm: msd(2.23, 1.27) };

/// Improvement of the mean distance as stated in the text: all 20 cases, the 14 TEE and
/// the 6 CT cases (fractions).
pub const IMPROVEMENT_ALL: f64 = 0.40;
pub const IMPROVEMENT_TEE: f64 = 0.33;
pub const IMPROVEMENT_CT: f64 = 0.46;

/// The paper's Table 3 row for a (group, modality), if it has one; ("all", "all") gives
/// the all-patients row.
pub fn table3_row(group: &str, modality: &str) -> Option<&'static PaperTable3Row> {
    if group == "all" && modality == "all" {
        return Some(&TABLE3_ALL);
    }
    TABLE3.iter().find(|r| r.group == group && r.modality == modality)
}

/// The stated improvement for a Table 3 row ("all" × modality or all × all).
pub fn improvement(group: &str, modality: &str) -> Option<f64> {
    match (group, modality) {
        ("all", "all") => Some(IMPROVEMENT_ALL),
        ("all", "tee") => Some(IMPROVEMENT_TEE),
        ("all", "ct") => Some(IMPROVEMENT_CT),
        _ => None,
    }
}

/// Mean (min & max) strain in percent, as in Table 4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperStrain {
    pub mean: f64,
    pub min: f64,
    pub max: f64,
}

const fn strain(mean: f64, min: f64, max: f64) -> PaperStrain {
    PaperStrain { mean, min, max }
}

/// A row of Table 4 (strain averaged over all leaflets of the case).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperTable4Row {
    pub case: &'static str,
    pub kind: &'static str,
    pub group: &'static str,
    pub modality: &'static str,
    pub direct_mm: f64,
    pub proposed_mm: f64,
    pub effective: PaperStrain,
    pub areal: PaperStrain,
}

const fn t4(
    case: &'static str,
    kind: &'static str,
    group: &'static str,
    modality: &'static str,
    md: (f64, f64),
    effective: PaperStrain,
    areal: PaperStrain,
) -> PaperTable4Row {
    PaperTable4Row { case, kind, group, modality, direct_mm: md.0, proposed_mm: md.1, effective, areal }
}

pub const TABLE4: [PaperTable4Row; 10] = [
    t4(
        "TAV-A",
        "Adult trileaflet",
        "adult-trileaflet",
        "tee",
        (1.96, 1.23),
        strain(11.7, 2.15, 30.9),
        strain(-3.6, -12.2, 8.0),
    ),
    t4(
        "TAV-B",
        "Adult trileaflet",
        "adult-trileaflet",
        "tee",
        (2.08, 1.27),
        strain(14.4, 2.91, 34.2),
        strain(3.1, -13.4, 22.1),
    ),
    t4(
        "TAV-C",
        "Adult trileaflet",
        "adult-trileaflet",
        "tee",
        (2.58, 2.43),
        strain(14.2, 4.6, 28.1),
        strain(-4.9, -19.8, 9.2),
    ),
    t4(
        "TAV-D",
        "Adult trileaflet",
        "adult-trileaflet",
        "tee",
        (3.45, 2.73),
        strain(12.2, 2.9, 36.4),
        strain(6.9, -12.8, 26.5),
    ),
    t4(
        "BAV-A",
        "Adult bicuspid",
        "adult-bicuspid",
        "tee",
        (3.38, 1.62),
        strain(13.2, 4.5, 41.9),
        strain(-3.2, -26.7, 13.0),
    ),
    t4(
        "BAV-B",
        "Adult bicuspid",
        "adult-bicuspid",
        "tee",
        (3.63, 1.78),
        strain(14.1, 3.5, 40.3),
        strain(-10.7, -30.4, 17.6),
    ),
    t4(
        "BAV-C",
        "Adult bicuspid",
        "adult-bicuspid",
        "tee",
        (4.06, 2.71),
        strain(13.0, 2.6, 23.4),
        strain(-14.0, -26.4, -1.9),
    ),
    t4(
        "A",
        "Pediatric trileaflet",
        "pediatric",
        "ct",
        (2.97, 1.91),
        strain(15.5, 4.2, 34.3),
        strain(-1.8, -24.0, 15.0),
    ),
    t4(
        "B",
        "Pediatric trileaflet",
        "pediatric",
        "ct",
        (4.50, 2.30),
        strain(15.7, 3.9, 37.8),
        strain(-0.6, -25.5, 17.6),
    ),
    t4("C", "Pediatric unicuspid", "pediatric", "ct", (9.62, 5.12), strain(15.8, 4.5, 45.0), strain(2.4, -31.1, 23.3)),
];

/// Fig. 7 group means per leaflet (percent) stated in the text: areal strain (panel A)
/// and Green–Lagrange magnitude (panel B). The effective strain (panel C) is only given
/// as ranges of the leaflet means: adult trileaflet 15.9–16.5 %, pediatric 14.7–16.4 %.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperLeafletMean {
    pub group: &'static str,
    pub leaflet: &'static str,
    pub areal: f64,
    pub gl_magnitude: f64,
}

const fn lm(group: &'static str, leaflet: &'static str, areal: f64, gl_magnitude: f64) -> PaperLeafletMean {
    PaperLeafletMean { group, leaflet, areal, gl_magnitude }
}

pub const FIG7_MEANS: [PaperLeafletMean; 9] = [
    lm("adult-trileaflet", "L", 5.9, 17.3),
    lm("adult-trileaflet", "N", 6.2, 17.7),
    lm("adult-trileaflet", "R", 7.2, 17.6),
    lm("adult-bicuspid", "L", -10.6, 16.5),
    lm("adult-bicuspid", "N", -4.6, 11.9),
    lm("adult-bicuspid", "R", -10.6, 13.8),
    lm("pediatric", "L", -1.0, 16.6),
    lm("pediatric", "N", 2.3, 14.8),
    lm("pediatric", "R", -1.1, 15.9),
];

/// The paper's Fig. 7 means for a group and leaflet, if stated.
pub fn fig7_mean(group: &str, leaflet: &str) -> Option<&'static PaperLeafletMean> {
    FIG7_MEANS.iter().find(|m| m.group == group && m.leaflet == leaflet)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_numbers_are_consistent_with_the_stated_improvements() {
        // The text: 40 % = 1 − 2.23/3.70 (rounded).
        let all = table3_row("all", "all").unwrap();
        assert!((1.0 - all.proposed_mm.mean / all.direct_mm.mean - IMPROVEMENT_ALL).abs() < 0.005);
        // n adds up to 20, 14 TEE and 6 CT.
        assert_eq!(TABLE3.iter().map(|r| r.n).sum::<usize>(), 20);
        assert_eq!(TABLE3.iter().filter(|r| r.modality == "tee").map(|r| r.n).sum::<usize>(), 14);
        // TEE: n-weighted means of the two TEE rows give 1 − 1.76/2.77 ≈ 0.36 (the text says 33 %
        // from per-case data; the rounding of the printed means explains the gap only partly, so
        // this checks the ballpark, not the digit).
        let tee: Vec<_> = TABLE3.iter().filter(|r| r.modality == "tee").collect();
        let w = |f: fn(&PaperTable3Row) -> f64| tee.iter().map(|r| r.n as f64 * f(r)).sum::<f64>() / 14.0;
        let tee_improvement = 1.0 - w(|r| r.proposed_mm.mean) / w(|r| r.direct_mm.mean);
        assert!((tee_improvement - IMPROVEMENT_TEE).abs() < 0.05, "{tee_improvement}");
        assert_eq!(table3_row("pediatric", "ct").unwrap().proposed_mm, PaperMeanSd { mean: 3.49, sd: 1.68 });
        assert!(table3_row("adult-bicuspid", "ct").is_none());
        assert_eq!(fig7_mean("adult-bicuspid", "N").unwrap().gl_magnitude, 11.9);
        assert_eq!(TABLE4.iter().filter(|r| r.group == "pediatric").count(), 3);
    }
}
