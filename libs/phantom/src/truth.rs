//! Ground-truth strain, open (reference) → closed (PHANTOM §2.4), per triangle and per
//! leaflet: the exact continuum value at the triangle's (u, v) centroid from the metrics
//! of the closed-form maps (finite differences that never cross a crease), and the
//! mesh discretisation of vt-strain on the same triangles. Circumferential direction:
//! ∂x_open/∂u. Only triangles with centroid u ∈ [0.1, 0.9] are evaluated (the leaflet
//! degenerates at the commissures); the rest are flagged `evaluated: false`.

use std::collections::BTreeMap;

use nalgebra::{Matrix2, Point3, Vector3};
use serde::Serialize;
use vt_strain::{area_weighted_statistics, strain_from_metrics, triangle_strain, StrainMeasures, StrainSummary};

use crate::leaflet::{ValveGeometry, ValveState};
use crate::leaflet_mesh::LeafletLayout;
use crate::phantom::PhantomError;

/// u range of the evaluated triangles.
pub const TRUTH_U_RANGE: [f64; 2] = [0.1, 0.9];

/// One strain value, serialisable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StrainRecord {
    /// J − 1.
    pub areal: f64,
    /// In-plane Green–Lagrange tensor in (e1 circumferential, e2) of the open triangle.
    pub green_lagrange_2d: [[f64; 2]; 2],
    /// E33 = ½(1/J² − 1) (incompressible shell).
    pub green_lagrange_33: f64,
    /// sqrt(E:E) of the 3D tensor.
    pub magnitude: f64,
    /// sqrt(E':E').
    pub effective: f64,
    pub stretch_circumferential: f64,
    /// Stretch along e2 (in-plane, normal to e1).
    pub stretch_e2: f64,
}

impl StrainRecord {
    pub fn from_measures(m: &StrainMeasures) -> Self {
        StrainRecord {
            areal: m.areal,
            green_lagrange_2d: m.green_lagrange_2d_rows(),
            green_lagrange_33: m.green_lagrange[(2, 2)],
            magnitude: m.magnitude,
            effective: m.effective,
            stretch_circumferential: m.stretch_e1,
            stretch_e2: m.stretch_e2,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TriangleTruth {
    pub leaflet: u16,
    /// (u, v) centroid.
    pub u: f64,
    pub v: f64,
    pub evaluated: bool,
    pub exact: Option<StrainRecord>,
    pub mesh: Option<StrainRecord>,
}

/// truth/strain.json.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrainTruth {
    pub reference_state: &'static str,
    pub current_state: &'static str,
    pub u_range: [f64; 2],
    pub frame: &'static str,
    /// Per leaflet name and "all": area-weighted (open areas) mean, min, max.
    pub exact: BTreeMap<String, StrainSummary>,
    pub mesh: BTreeMap<String, StrainSummary>,
    pub triangles: Vec<TriangleTruth>,
}

/// The exact continuum strain at (k, u, v) and the circumferential direction there.
pub fn continuum_strain(
    geometry: &ValveGeometry,
    k: usize,
    u: f64,
    v: f64,
) -> Result<(StrainMeasures, Vector3<f64>), PhantomError> {
    let (xu_o, xv_o) = geometry.tangents(ValveState::Open, k, u, v);
    let (xu_c, xv_c) = geometry.tangents(ValveState::Closed, k, u, v);
    let metric = |a: Vector3<f64>, b: Vector3<f64>| Matrix2::new(a.dot(&a), a.dot(&b), b.dot(&a), b.dot(&b));
    let m = strain_from_metrics(&metric(xu_o, xv_o), &metric(xu_c, xv_c))
        .map_err(|e| PhantomError::Geometry(format!("continuum strain of cusp {k} at u = {u}, v = {v}: {e}")))?;
    Ok((m, xu_o))
}

/// Ground truth for a layout, with the open and closed vertex positions of the valve frame.
pub fn strain_truth(
    geometry: &ValveGeometry,
    layout: &LeafletLayout,
    open: &[Point3<f64>],
    closed: &[Point3<f64>],
) -> Result<StrainTruth, PhantomError> {
    let n = layout.triangles.len();
    let mut triangles = Vec::with_capacity(n);
    let mut exact_measures = Vec::with_capacity(n);
    let mut mesh_measures = Vec::with_capacity(n);
    let mut weights = Vec::with_capacity(n);
    let mut include = Vec::with_capacity(n);
    let mut groups = Vec::with_capacity(n);
    for t in 0..n {
        let k = layout.triangle_cusp[t];
        let (u, v) = layout.centroid_uv(t);
        let label = geometry.cusps[k].label;
        let evaluated = (TRUTH_U_RANGE[0]..=TRUTH_U_RANGE[1]).contains(&u);
        let corners = |p: &[Point3<f64>]| layout.triangles[t].map(|i| p[i as usize]);
        let (ro, rc) = (corners(open), corners(closed));
        let area = 0.5 * (ro[1] - ro[0]).cross(&(ro[2] - ro[0])).norm();
        let (mut exact, mut mesh) = (None, None);
        if evaluated {
            let (e, circumferential) = continuum_strain(geometry, k, u, v)?;
            let m = triangle_strain(&ro, &rc, &circumferential, t)
                .map_err(|err| PhantomError::Geometry(format!("mesh strain of triangle {t} (cusp {k}): {err}")))?;
            exact_measures.push(e);
            mesh_measures.push(m.measures);
            exact = Some(StrainRecord::from_measures(&e));
            mesh = Some(StrainRecord::from_measures(&m.measures));
        } else {
            let identity = StrainMeasures::from_cauchy_green(Matrix2::identity());
            exact_measures.push(identity);
            mesh_measures.push(identity);
        }
        weights.push(area);
        include.push(evaluated);
        groups.push(label);
        triangles.push(TriangleTruth { leaflet: label, u, v, evaluated, exact, mesh });
    }
    let names: BTreeMap<u16, String> = geometry.cusps.iter().map(|c| (c.label, c.name.to_string())).collect();
    let stats = |m: &[StrainMeasures]| {
        area_weighted_statistics(m, &weights, &groups, Some(&include))
            .map(|s| s.by_name(&names))
            .map_err(|e| PhantomError::Geometry(format!("strain statistics: {e}")))
    };
    Ok(StrainTruth {
        reference_state: "open",
        current_state: "closed",
        u_range: TRUTH_U_RANGE,
        frame: "e1 = dx_open/du projected into the open triangle, e3 = normal (aortic side), e2 = e3 x e1",
        exact: stats(&exact_measures)?,
        mesh: stats(&mesh_measures)?,
        triangles,
    })
}
