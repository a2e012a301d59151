//! Step 10 (segmentations against the manual closed one) and the comparison with a
//! phantom's exact ground truth (truth/ next to the case, PHANTOM.md).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use vt_mesh::{TriMesh, TriangleLocator};
use vt_report::{LeafletStrainError, SegmentationEvaluation, SegmentationScores, StrainError, TruthComparison};
use vt_volume::LabelVolume;

use crate::strain_step::{centroid, StrainArrays};
use crate::{PipelineError, StrainResult};

/// MSD, HD95 and Dice (all leaflets together) of `ours` against `manual`.
pub fn segmentation_scores(
    manual: &LabelVolume,
    ours: &LabelVolume,
    labels: &BTreeMap<String, u16>,
    what: &'static str,
) -> Result<SegmentationScores, PipelineError> {
    let report = vt_metrics::agreement_report(manual, ours, labels)
        .map_err(|source| PipelineError::Metrics { step: what, source })?;
    Ok(SegmentationScores { msd_mm: report.all.msd_mm, hd95_mm: report.all.hd95_mm, dice: report.all.dice })
}

/// Direct and proposed against the manual closed segmentation (all on the manual's grid).
pub fn evaluate_segmentations(
    manual: &LabelVolume,
    direct: &LabelVolume,
    proposed: &LabelVolume,
    labels: &BTreeMap<String, u16>,
) -> Result<SegmentationEvaluation, PipelineError> {
    Ok(SegmentationEvaluation::new(
        segmentation_scores(manual, direct, labels, "evaluation (direct)")?,
        segmentation_scores(manual, proposed, labels, "evaluation (proposed)")?,
    ))
}

/// A phantom's ground truth: the open and closed mid-surfaces (same vertex order) and the
/// exact per-triangle strain of the truth mesh.
#[derive(Debug, Clone)]
pub struct PhantomTruth {
    pub open: TriMesh,
    pub closed: TriMesh,
    /// Triangles where the truth is evaluated (u ∈ [0.1, 0.9]; the leaflet degenerates at
    /// the commissures).
    pub evaluated: Vec<bool>,
    pub strain: StrainArrays,
}

/// Reads `dir/truth/` when it exists (`None` otherwise).
pub fn read_truth(case_dir: &Path) -> Result<Option<PhantomTruth>, PipelineError> {
    let dir = case_dir.join("truth");
    if !dir.is_dir() {
        return Ok(None);
    }
    let read = |name: &str| -> Result<(PathBuf, TriMesh), PipelineError> {
        let path = dir.join(name);
        let mesh = vt_mesh::read_mesh(&path)
            .map_err(|e| PipelineError::Truth { path: path.clone(), message: e.to_string() })?;
        Ok((path, mesh))
    };
    let (open_path, open) = read("open_midsurface.vtk")?;
    let (closed_path, closed) = read("closed_midsurface.vtk")?;
    if open.vertices.len() != closed.vertices.len() || open.triangles != closed.triangles {
        return Err(PipelineError::Truth {
            path: closed_path,
            message: format!("expected the vertex order and triangles of {}", open_path.display()),
        });
    }
    let column = |name: &str| -> Result<Vec<f64>, PipelineError> {
        match open.cell_array(name) {
            Some(a) if a.components == 1 && a.values.len() == open.triangles.len() => Ok(a.values.clone()),
            _ => Err(PipelineError::Truth {
                path: open_path.clone(),
                message: format!("expected the cell array `{name}` with one value per triangle"),
            }),
        }
    };
    let strain = StrainArrays {
        areal: column("truth_areal_strain")?,
        gl_magnitude: column("truth_gl_magnitude")?,
        effective: column("truth_effective_strain")?,
    };
    let evaluated = column("truth_evaluated")?.iter().map(|&v| v != 0.0).collect();
    Ok(Some(PhantomTruth { open, closed, evaluated, strain }))
}

/// Symmetric mean surface distance of two meshes: the mean of the two directed,
/// area-weighted means of triangle-centroid distances to the other surface (mm).
pub fn mesh_msd(a: &TriMesh, b: &TriMesh) -> Result<f64, PipelineError> {
    Ok(0.5 * (directed_mean(a, b)? + directed_mean(b, a)?))
}

fn directed_mean(from: &TriMesh, to: &TriMesh) -> Result<f64, PipelineError> {
    let locator = TriangleLocator::new(to, 2.0).map_err(PipelineError::mesh("mesh distance"))?;
    let (mut sum, mut area) = (0.0, 0.0);
    for t in 0..from.triangles.len() {
        let c = centroid(from, t);
        let d =
            [2.0, 8.0, 64.0, 1e4].iter().find_map(|&r| locator.nearest(&c, r)).map(|(_, d, _)| d).ok_or_else(|| {
                PipelineError::Parameter { name: "mesh distance", message: "empty target mesh".into() }
            })?;
        let w = from.triangle_area(t);
        sum += w * d;
        area += w;
    }
    if area.is_nan() || area <= 0.0 {
        return Err(PipelineError::Parameter { name: "mesh distance", message: "mesh without area".into() });
    }
    Ok(sum / area)
}

/// How far our open triangles may lie from the truth's open surface to be compared (mm).
const MATCH_DISTANCE_MM: f64 = 3.0;

/// The truth triangle at each of our open triangles' centroids (same leaflet, evaluated,
/// within [`MATCH_DISTANCE_MM`]); `None` where there is none.
pub fn match_to_truth(open: &TriMesh, truth: &PhantomTruth) -> Result<Vec<Option<usize>>, PipelineError> {
    let locator = TriangleLocator::new(&truth.open, MATCH_DISTANCE_MM).map_err(PipelineError::mesh("truth match"))?;
    Ok((0..open.triangles.len())
        .map(|t| {
            locator
                .nearest(&centroid(open, t), MATCH_DISTANCE_MM)
                .map(|(k, _, _)| k)
                .filter(|&k| truth.evaluated[k] && truth.open.leaflet[k] == open.leaflet[t])
        })
        .collect())
}

/// Mean error and per-location RMSE (area-weighted over matched triangles) of each measure.
fn errors_of(
    ours: &StrainArrays,
    truth: &StrainArrays,
    matches: &[Option<usize>],
    weights: &[f64],
    members: &[usize],
) -> Option<LeafletStrainError> {
    let error = |o: &[f64], t: &[f64]| {
        let (mut sum, mut sq, mut area) = (0.0, 0.0, 0.0);
        for &i in members {
            if let Some(k) = matches[i] {
                let e = o[i] - t[k];
                sum += weights[i] * e;
                sq += weights[i] * e * e;
                area += weights[i];
            }
        }
        (area > 0.0).then(|| StrainError { mean_error: sum / area, rmse: (sq / area).sqrt() })
    };
    Some(LeafletStrainError {
        areal: error(&ours.areal, &truth.areal)?,
        effective: error(&ours.effective, &truth.effective)?,
        gl_magnitude: error(&ours.gl_magnitude, &truth.gl_magnitude)?,
    })
}

/// Per leaflet name and "all": strain errors of one mode.
fn strain_errors(
    ours: &StrainArrays,
    truth: &PhantomTruth,
    matches: &[Option<usize>],
    weights: &[f64],
    leaflet: &[u16],
    names: &BTreeMap<u16, String>,
) -> BTreeMap<String, LeafletStrainError> {
    let mut groups: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for (t, l) in leaflet.iter().enumerate() {
        groups.entry("all".into()).or_default().push(t);
        groups.entry(names.get(l).cloned().unwrap_or_else(|| l.to_string())).or_default().push(t);
    }
    groups
        .into_iter()
        .filter_map(|(name, members)| {
            errors_of(ours, &truth.strain, matches, weights, &members).map(|errors| (name, errors))
        })
        .collect()
}

/// Tracked and synthetic closed meshes against the true closed mid-surface, and the
/// strain errors of both modes (our open triangles located on the truth's open surface).
pub fn compare_with_truth(
    truth: &PhantomTruth,
    open: &TriMesh,
    synthetic: &TriMesh,
    tracked: &TriMesh,
    strain: &StrainResult,
    names: &BTreeMap<u16, String>,
) -> Result<TruthComparison, PipelineError> {
    let matches = match_to_truth(open, truth)?;
    if matches.iter().all(Option::is_none) {
        return Err(PipelineError::Truth {
            path: PathBuf::from("truth/open_midsurface.vtk"),
            message: format!("no triangle of the open mesh lies within {MATCH_DISTANCE_MM} mm of the truth"),
        });
    }
    let w = &strain.reference_areas;
    Ok(TruthComparison {
        tracked_mesh_msd_mm: mesh_msd(tracked, &truth.closed)?,
        synthetic_mesh_msd_mm: mesh_msd(synthetic, &truth.closed)?,
        exact: strain_errors(&strain.exact, truth, &matches, w, &open.leaflet, names),
        paper: strain_errors(&strain.paper, truth, &matches, w, &open.leaflet, names),
    })
}
