//! Agreement of two label maps: per label and for a set of labels taken together.

use std::collections::BTreeMap;

use rayon::prelude::*;
use vt_volume::{BinaryVolume, LabelVolume};

use crate::surface::{check_same_grid, surface_distances};
use crate::{MetricsError, Side};

/// Which labels form the compared region.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LabelSelection {
    /// Every non-zero label (all leaflets together, when the map holds only leaflets).
    AllNonZero,
    /// The union of these label values (one value: a single leaflet).
    Labels(Vec<u16>),
}

impl LabelSelection {
    fn describe(&self) -> String {
        match self {
            LabelSelection::AllNonZero => "the union of all non-zero labels".into(),
            LabelSelection::Labels(v) if v.len() == 1 => format!("label {}", v[0]),
            LabelSelection::Labels(v) => format!("the union of labels {v:?}"),
        }
    }

    fn mask(&self, labels: &LabelVolume) -> BinaryVolume {
        match self {
            LabelSelection::AllNonZero => labels.mask(None),
            LabelSelection::Labels(values) => {
                let mut selected = vec![false; 1 << 16];
                for &v in values {
                    selected[v as usize] = true;
                }
                labels.map(|&v| u8::from(selected[v as usize]))
            }
        }
    }
}

/// Agreement of two regions, distances in mm (definitions in the crate doc).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Agreement {
    /// ½ (mean_a_to_b_mm + mean_b_to_a_mm).
    pub msd_mm: f64,
    /// Robust Hausdorff, 95th area-weighted percentile, larger direction.
    pub hd95_mm: f64,
    /// Hausdorff: the largest surfel distance in either direction.
    pub hd_mm: f64,
    /// Area-weighted mean distance from the surface of a to the surface of b.
    pub mean_a_to_b_mm: f64,
    /// Area-weighted mean distance from the surface of b to the surface of a.
    pub mean_b_to_a_mm: f64,
    /// 2|A∩B| / (|A| + |B|).
    pub dice: f64,
    pub voxels_a: u64,
    pub voxels_b: u64,
    pub voxels_both: u64,
}

/// Agreement of all leaflets together and of each named leaflet.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AgreementReport {
    pub all: Agreement,
    pub per_label: BTreeMap<String, Agreement>,
}

/// Voxel counts |A|, |B|, |A∩B| (integer sums: exact and order-independent).
fn overlap_counts(a: &BinaryVolume, b: &BinaryVolume) -> (u64, u64, u64) {
    a.data()
        .par_iter()
        .zip(b.data().par_iter())
        .map(|(&x, &y)| (u64::from(x != 0), u64::from(y != 0), u64::from(x != 0 && y != 0)))
        .reduce(|| (0, 0, 0), |p, q| (p.0 + q.0, p.1 + q.1, p.2 + q.2))
}

/// Dice coefficient of two masks on the same grid. Two empty masks are an error
/// (the package returns NaN).
pub fn dice(a: &BinaryVolume, b: &BinaryVolume) -> Result<f64, MetricsError> {
    check_same_grid(a.geometry(), b.geometry())?;
    let (na, nb, both) = overlap_counts(a, b);
    if na + nb == 0 {
        return Err(MetricsError::EmptyMask(Side::Both));
    }
    Ok(2.0 * both as f64 / (na + nb) as f64)
}

/// Agreement of two masks (non-zero = inside) on the same grid.
pub fn agreement_of_masks(a: &BinaryVolume, b: &BinaryVolume) -> Result<Agreement, MetricsError> {
    let distances = surface_distances(a, b)?;
    let (voxels_a, voxels_b, voxels_both) = overlap_counts(a, b);
    Ok(Agreement {
        msd_mm: distances.mean_surface_distance_mm(),
        hd95_mm: distances.robust_hausdorff_mm(95.0)?,
        hd_mm: distances.hausdorff_mm(),
        mean_a_to_b_mm: distances.mean_a_to_b_mm(),
        mean_b_to_a_mm: distances.mean_b_to_a_mm(),
        dice: 2.0 * voxels_both as f64 / (voxels_a + voxels_b) as f64,
        voxels_a,
        voxels_b,
        voxels_both,
    })
}

/// Agreement of the region `labels` in label map `a` with the same region in `b`.
/// An empty region in either map is an error naming the label(s) and the map.
pub fn agreement(a: &LabelVolume, b: &LabelVolume, labels: LabelSelection) -> Result<Agreement, MetricsError> {
    let description = labels.describe();
    agreement_described(a, b, &labels, description)
}

fn agreement_described(
    a: &LabelVolume,
    b: &LabelVolume,
    labels: &LabelSelection,
    description: String,
) -> Result<Agreement, MetricsError> {
    if matches!(labels, LabelSelection::Labels(v) if v.is_empty()) {
        return Err(MetricsError::NoLabels);
    }
    check_same_grid(a.geometry(), b.geometry())?;
    let (mask_a, mask_b) = (labels.mask(a), labels.mask(b));
    match agreement_of_masks(&mask_a, &mask_b) {
        Err(MetricsError::EmptyMask(side)) => Err(MetricsError::EmptyLabel { labels: description, side }),
        other => other,
    }
}

/// Agreement for all named labels together (`all`: the union of the values in
/// `label_names`, e.g. every leaflet) and for each name alone. Errors name the label,
/// e.g. "label 2 (R) has no voxel in volume b".
pub fn agreement_report(
    a: &LabelVolume,
    b: &LabelVolume,
    label_names: &BTreeMap<String, u16>,
) -> Result<AgreementReport, MetricsError> {
    let values: Vec<u16> = label_names.values().copied().collect();
    let all_description = format!(
        "the union of labels {}",
        label_names.iter().map(|(n, v)| format!("{v} ({n})")).collect::<Vec<_>>().join(", ")
    );
    let all = agreement_described(a, b, &LabelSelection::Labels(values), all_description)?;
    let mut per_label = BTreeMap::new();
    for (name, &value) in label_names {
        let selection = LabelSelection::Labels(vec![value]);
        let result = agreement_described(a, b, &selection, format!("label {value} ({name})"))?;
        per_label.insert(name.clone(), result);
    }
    Ok(AgreementReport { all, per_label })
}
