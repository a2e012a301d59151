//! Step 11: strain per triangle with the open mesh as reference, in both modes
//! (DESIGN §1 step 11), and the area-weighted statistics per leaflet (step 12).
//!
//! - exact: F = F2·F1 from open to tracked closed directly, `triangle_strains(open, tracked)`;
//! - paper: E_FE + E_2D with step 1 = open → FE last frame and step 2 = FE last frame →
//!   tracked, each in its own reference triangle's frame (`PaperStrain::sum`).

use std::collections::BTreeMap;

use nalgebra::Point3;
use vt_medial::ValveAxis;
use vt_mesh::{DataArray, TriMesh};
use vt_report::{Statistic, StrainByLeaflet, StrainReport, StrainSummary};
use vt_strain::{triangle_strains, PaperStrain};

use crate::medial_step::circumferential_directions;
use crate::PipelineError;

/// One value per triangle of each reported measure.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StrainArrays {
    /// J − 1 (paper mode: ε_A1 + ε_A2).
    pub areal: Vec<f64>,
    /// sqrt(E:E).
    pub gl_magnitude: Vec<f64>,
    /// sqrt(E':E').
    pub effective: Vec<f64>,
}

impl StrainArrays {
    fn push(&mut self, areal: f64, gl_magnitude: f64, effective: f64) {
        self.areal.push(areal);
        self.gl_magnitude.push(gl_magnitude);
        self.effective.push(effective);
    }

    /// (name, values) of the three measures, for files and comparisons.
    pub fn measures(&self) -> [(&'static str, &[f64]); 3] {
        [("areal", &self.areal), ("gl_magnitude", &self.gl_magnitude), ("effective", &self.effective)]
    }
}

/// The strain of the tracked closed valve relative to the open one.
#[derive(Debug, Clone, PartialEq)]
pub struct StrainResult {
    pub exact: StrainArrays,
    pub paper: StrainArrays,
    /// Open triangle areas (the weights of the statistics), mm².
    pub reference_areas: Vec<f64>,
    pub report: StrainReport,
}

/// Strain of `tracked` (and `synthetic`, the FE's last frame) relative to `open`; all three
/// share the vertex order. `names` maps leaflet label → name (L, R, N, …).
pub fn strain(
    open: &TriMesh,
    synthetic: &TriMesh,
    tracked: &TriMesh,
    axis: &ValveAxis,
    names: &BTreeMap<u16, String>,
) -> Result<StrainResult, PipelineError> {
    let tris = &open.triangles;
    let circ_open = circumferential_directions(open, &open.vertices, axis);
    let circ_synthetic = circumferential_directions(open, &synthetic.vertices, axis);
    let err = PipelineError::strain;
    let exact = triangle_strains(&open.vertices, &tracked.vertices, tris, &circ_open).map_err(err("strain (exact)"))?;
    let step1 =
        triangle_strains(&open.vertices, &synthetic.vertices, tris, &circ_open).map_err(err("strain (FE step)"))?;
    let step2 = triangle_strains(&synthetic.vertices, &tracked.vertices, tris, &circ_synthetic)
        .map_err(err("strain (image step)"))?;
    let mut exact_arrays = StrainArrays::default();
    for s in &exact {
        exact_arrays.push(s.measures.areal, s.measures.magnitude, s.measures.effective);
    }
    let mut paper_arrays = StrainArrays::default();
    for (a, b) in step1.iter().zip(&step2) {
        let p = PaperStrain::sum(&a.measures, &b.measures);
        paper_arrays.push(p.areal, p.magnitude, p.effective);
    }
    let reference_areas: Vec<f64> = exact.iter().map(|s| s.reference_area).collect();
    let report = StrainReport {
        exact: summarise(&exact_arrays, &reference_areas, &open.leaflet, names, None)?,
        paper: summarise(&paper_arrays, &reference_areas, &open.leaflet, names, None)?,
    };
    Ok(StrainResult { exact: exact_arrays, paper: paper_arrays, reference_areas, report })
}

/// Area-weighted mean, min and max of each measure over all (included) triangles and per
/// leaflet; keys "all" and the leaflet names (a label without a name keeps its number).
/// Sums run sequentially in triangle order (bit-reproducible).
pub fn summarise(
    values: &StrainArrays,
    weights: &[f64],
    groups: &[u16],
    names: &BTreeMap<u16, String>,
    include: Option<&[bool]>,
) -> Result<StrainByLeaflet, PipelineError> {
    let n = weights.len();
    if values.areal.len() != n || groups.len() != n || include.is_some_and(|m| m.len() != n) {
        return Err(PipelineError::Parameter {
            name: "strain statistics",
            message: format!("{} values, {} weights, {} leaflet ids", values.areal.len(), n, groups.len()),
        });
    }
    let selected: Vec<usize> = (0..n).filter(|&t| include.is_none_or(|m| m[t])).collect();
    let mut members: BTreeMap<u16, Vec<usize>> = BTreeMap::new();
    for &t in &selected {
        members.entry(groups[t]).or_default().push(t);
    }
    let mut out = BTreeMap::new();
    let no_area = |group: &str| PipelineError::Parameter {
        name: "strain statistics",
        message: format!("no triangle with positive area in {group}"),
    };
    out.insert("all".to_string(), summary(values, weights, &selected).ok_or_else(|| no_area("all"))?);
    for (label, list) in members {
        let key = names.get(&label).cloned().unwrap_or_else(|| label.to_string());
        let s = summary(values, weights, &list).ok_or_else(|| no_area(&key))?;
        out.insert(key, s);
    }
    Ok(out)
}

fn summary(values: &StrainArrays, weights: &[f64], members: &[usize]) -> Option<StrainSummary> {
    let total: f64 = members.iter().map(|&t| weights[t]).sum();
    if members.is_empty() || total.is_nan() || total <= 0.0 {
        return None;
    }
    let stat = |v: &[f64]| {
        let (mut sum, mut min, mut max) = (0.0, f64::INFINITY, f64::NEG_INFINITY);
        for &t in members {
            sum += weights[t] * v[t];
            min = min.min(v[t]);
            max = max.max(v[t]);
        }
        Statistic { mean: sum / total, min, max }
    };
    Some(StrainSummary {
        areal: stat(&values.areal),
        gl_magnitude: stat(&values.gl_magnitude),
        effective: stat(&values.effective),
    })
}

/// Adds the cell arrays `exact_areal`, `exact_gl_magnitude`, `exact_effective` and the
/// `paper_…` ones to a mesh with the open mesh's triangles.
pub fn attach_strain_arrays(mesh: &mut TriMesh, strain: &StrainResult) -> Result<(), PipelineError> {
    for (mode, arrays) in [("exact", &strain.exact), ("paper", &strain.paper)] {
        for (name, values) in arrays.measures() {
            mesh.set_cell_array(DataArray::new(format!("{mode}_{name}"), 1, values.to_vec()))
                .map_err(PipelineError::mesh("strain arrays"))?;
        }
    }
    Ok(())
}

/// Centroid of triangle `t` of `mesh`.
pub(crate) fn centroid(mesh: &TriMesh, t: usize) -> Point3<f64> {
    let [a, b, c] = mesh.corners(t);
    Point3::from((a.coords + b.coords + c.coords) / 3.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Unit, Vector3};

    /// A flat fan of triangles about the z axis at radius 10, two leaflets.
    fn fan() -> TriMesh {
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        for k in 0..6 {
            let a = k as f64 * 0.3;
            for (r, z) in [(10.0, 0.0), (10.0, 2.0)] {
                vertices.push(Point3::new(r * a.cos(), r * a.sin(), z));
            }
            if k > 0 {
                let (p, q) = (2 * k as u32 - 2, 2 * k as u32);
                triangles.push([p, q, p + 1]);
                triangles.push([q, q + 1, p + 1]);
            }
        }
        let mut mesh = TriMesh::new(vertices, triangles, 1).unwrap();
        for t in 0..mesh.leaflet.len() / 2 {
            mesh.leaflet[t] = 2;
        }
        mesh
    }

    fn axis() -> ValveAxis {
        ValveAxis { centre: Point3::origin(), direction: Unit::new_normalize(Vector3::z()) }
    }

    #[test]
    fn uniform_stretch_is_exact_and_paper_equals_exact_when_step_two_is_the_identity() {
        let open = fan();
        let mut closed = open.clone();
        for p in &mut closed.vertices {
            p.z *= 1.2; // radial-like stretch along the height
        }
        let names = BTreeMap::from([(1, "L".to_string()), (2, "R".to_string())]);
        let s = strain(&open, &closed, &closed, &axis(), &names).unwrap();
        for t in 0..open.triangles.len() {
            assert!((s.exact.areal[t] - 0.2).abs() < 1e-12);
            // Step 2 is the identity: its strains vanish up to round-off.
            assert!((s.paper.areal[t] - s.exact.areal[t]).abs() < 1e-12);
            assert!((s.paper.effective[t] - s.exact.effective[t]).abs() < 1e-12);
            assert!((s.paper.gl_magnitude[t] - s.exact.gl_magnitude[t]).abs() < 1e-12);
        }
        // E22 = ½(1.44 − 1) = 0.22, E11 = 0, E33 = ½(1/1.44 − 1).
        let e33 = 0.5 * (1.0 / 1.44 - 1.0);
        let magnitude = (0.22f64.powi(2) + e33 * e33).sqrt();
        let all = &s.report.exact["all"];
        assert!((all.gl_magnitude.mean - magnitude).abs() < 1e-12);
        assert_eq!(s.report.exact.keys().collect::<Vec<_>>(), ["L", "R", "all"]);
        for (name, summary) in &s.report.exact {
            let paper = &s.report.paper[name];
            assert!((paper.areal.mean - summary.areal.mean).abs() < 1e-12);
            assert!((paper.effective.max - summary.effective.max).abs() < 1e-12);
        }
    }

    #[test]
    fn statistics_match_the_strain_library() {
        let open = fan();
        let mut closed = open.clone();
        for (i, p) in closed.vertices.iter_mut().enumerate() {
            p.z *= 1.0 + 0.05 * i as f64;
            p.x *= 1.0 + 0.01 * i as f64;
        }
        let circ = circumferential_directions(&open, &open.vertices, &axis());
        let t = triangle_strains(&open.vertices, &closed.vertices, &open.triangles, &circ).unwrap();
        let measures: Vec<_> = t.iter().map(|s| s.measures).collect();
        let areas: Vec<f64> = t.iter().map(|s| s.reference_area).collect();
        let names = BTreeMap::from([(1, "L".to_string()), (2, "R".to_string())]);
        let library =
            vt_strain::area_weighted_statistics(&measures, &areas, &open.leaflet, None).unwrap().by_name(&names);
        let ours = strain(&open, &closed, &closed, &axis(), &names).unwrap();
        assert_eq!(ours.report.exact, library);
    }
}
