//! Derived quantities of a phantom that PHANTOM §2.1/§2.3 gives ranges for: orifice
//! area, heights, free-edge lengths, wall clearance, coaptation, stretches. Measured on
//! the closed-form maps (finely sampled) or on the meshes, never read from parameters.

use nalgebra::{Point3, Vector3};
use vt_mesh::{TriMesh, TriangleLocator};

use crate::leaflet::{ValveGeometry, ValveState};
use crate::leaflet_mesh::LeafletLayout;
use crate::phantom::PhantomError;
use crate::wall::wall_radius;

const SAMPLES: usize = 800;

/// Area (mm²) of the free-edge polygon (all cusps in order) projected on the nadir plane.
pub fn orifice_area(geometry: &ValveGeometry, state: ValveState) -> f64 {
    let mut loop_points = Vec::new();
    for k in 0..geometry.cusps.len() {
        for i in 0..SAMPLES {
            loop_points.push(geometry.point(state, k, i as f64 / SAMPLES as f64, 1.0));
        }
    }
    let n = loop_points.len();
    let twice: f64 = (0..n)
        .map(|i| {
            let (a, b) = (loop_points[i], loop_points[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum();
    0.5 * twice.abs()
}

fn polyline_length(points: impl Iterator<Item = Point3<f64>>) -> f64 {
    let mut last: Option<Point3<f64>> = None;
    let mut total = 0.0;
    for p in points {
        if let Some(q) = last {
            total += (p - q).norm();
        }
        last = Some(p);
    }
    total
}

/// Free-edge length (mm) of cusp k, commissure to commissure.
pub fn free_edge_length(geometry: &ValveGeometry, state: ValveState, k: usize) -> f64 {
    polyline_length((0..=SAMPLES).map(|i| geometry.point(state, k, i as f64 / SAMPLES as f64, 1.0)))
}

/// Length (mm) of the radial curve u = const of cusp k, attachment to free edge.
pub fn radial_length(geometry: &ValveGeometry, state: ValveState, k: usize, u: f64) -> f64 {
    polyline_length((0..=SAMPLES).map(|i| geometry.point(state, k, u, i as f64 / SAMPLES as f64)))
}

/// Geometric (cusp) height: the longest closed radial curve for u ∈ [0.3, 0.7]
/// (u = 0.5 for a trileaflet cusp; off-centre beside a raphe).
pub fn geometric_height(geometry: &ValveGeometry, k: usize) -> f64 {
    (0..=40).map(|i| radial_length(geometry, ValveState::Closed, k, 0.3 + 0.01 * i as f64)).fold(0.0, f64::max)
}

/// Effective height: the lowest closed free-edge centre above the nadir plane.
pub fn effective_height(geometry: &ValveGeometry) -> f64 {
    (0..geometry.cusps.len()).map(|k| geometry.point(ValveState::Closed, k, 0.5, 1.0).z).fold(f64::INFINITY, f64::min)
}

/// Coaptation height of cusp k at u: length of the radial curve whose mid-surface lies
/// within `contact_gap` of another cusp's closed mid-surface (mesh).
pub fn coaptation_height(
    geometry: &ValveGeometry,
    layout: &LeafletLayout,
    closed_mesh: &TriMesh,
    k: usize,
    u: f64,
    contact_gap: f64,
) -> Result<f64, PhantomError> {
    let others = sub_mesh(closed_mesh, layout, |c| c != k)?;
    let locator = TriangleLocator::new(&others, contact_gap)?;
    let mut length = 0.0;
    let mut last: Option<(Point3<f64>, bool)> = None;
    for i in 0..=SAMPLES {
        let p = geometry.point(ValveState::Closed, k, u, i as f64 / SAMPLES as f64);
        let touching = locator.nearest(&p, contact_gap).is_some();
        if let Some((q, was)) = last {
            if touching && was {
                length += (p - q).norm();
            }
        }
        last = Some((p, touching));
    }
    Ok(length)
}

/// Smallest distance from closed coaptation-band points of cusp k with s = |1 − 2u| ≤
/// `s_max` to the other cusps' closed mesh.
pub fn band_separation(
    geometry: &ValveGeometry,
    layout: &LeafletLayout,
    closed_mesh: &TriMesh,
    k: usize,
    s_max: f64,
) -> Result<f64, PhantomError> {
    let others = sub_mesh(closed_mesh, layout, |c| c != k)?;
    let locator = TriangleLocator::new(&others, geometry.params.thickness)?;
    let mut best = f64::INFINITY;
    for i in 0..=100 {
        let s = s_max * i as f64 / 100.0;
        for u in [0.5 * (1.0 - s), 0.5 * (1.0 + s)] {
            let vb = geometry.belly_fraction(k, u);
            for j in 1..=20 {
                let v = vb + (1.0 - vb) * j as f64 / 20.0;
                let p = geometry.point(ValveState::Closed, k, u, v);
                if let Some((_, d, _)) = locator.nearest(&p, 5.0 * geometry.params.thickness) {
                    best = best.min(d);
                }
            }
        }
    }
    Ok(best)
}

/// (smallest normal distance of the mid-surface from the inner wall over v ≥ v_min,
/// largest r / R_w over all v) in `state`.
pub fn wall_clearance(geometry: &ValveGeometry, state: ValveState, v_min: f64) -> (f64, f64) {
    let p = &geometry.params;
    let dilation = geometry.dilation(state);
    let (mut clearance, mut ratio) = (f64::INFINITY, 0.0f64);
    for k in 0..geometry.cusps.len() {
        for i in 1..200 {
            for j in 0..=60 {
                let (u, v) = (i as f64 / 200.0, j as f64 / 60.0);
                let x = geometry.point(state, k, u, v);
                let f = dilation.factor(x.z, p.sinus_height);
                let (radius, slope) = wall_radius(p, &geometry.cusps, x.y.atan2(x.x), x.z);
                let r = x.x.hypot(x.y);
                ratio = ratio.max(r / (f * radius));
                if v >= v_min {
                    clearance = clearance.min((f * radius - r) / (1.0 + (f * slope).powi(2)).sqrt());
                }
            }
        }
    }
    (clearance, ratio)
}

/// Medians of the closed/open stretches over a (u, v) grid with u ∈ [0.1, 0.9]:
/// (radial |x_v|/|X_v|, circumferential |x_u|/|X_u|, areal J).
pub fn stretch_medians(geometry: &ValveGeometry) -> (f64, f64, f64) {
    let (mut radial, mut circ, mut areal) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..geometry.cusps.len() {
        for i in 0..40 {
            for j in 0..20 {
                let (u, v) = (0.1 + 0.8 * (i as f64 + 0.5) / 40.0, (j as f64 + 0.5) / 20.0);
                let (xu_o, xv_o) = geometry.tangents(ValveState::Open, k, u, v);
                let (xu_c, xv_c) = geometry.tangents(ValveState::Closed, k, u, v);
                radial.push(xv_c.norm() / xv_o.norm());
                circ.push(xu_c.norm() / xu_o.norm());
                areal.push(xu_c.cross(&xv_c).norm() / xu_o.cross(&xv_o).norm());
            }
        }
    }
    (median(radial), median(circ), median(areal))
}

fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(|a, b| a.total_cmp(b));
    let n = values.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// The triangles of `mesh` whose cusp passes `keep`, with all vertices (unused ones are harmless).
fn sub_mesh(mesh: &TriMesh, layout: &LeafletLayout, keep: impl Fn(usize) -> bool) -> Result<TriMesh, PhantomError> {
    let mut out = mesh.clone();
    out.point_data.clear();
    out.cell_data.clear();
    let chosen: Vec<usize> = (0..mesh.triangles.len()).filter(|&t| keep(layout.triangle_cusp[t])).collect();
    out.triangles = chosen.iter().map(|&t| mesh.triangles[t]).collect();
    out.leaflet = chosen.iter().map(|&t| mesh.leaflet[t]).collect();
    out.validate()?;
    Ok(out)
}

/// Unit normal of the aortic side at (k, u, v): x_u × x_v normalised.
pub fn aortic_normal(geometry: &ValveGeometry, state: ValveState, k: usize, u: f64, v: f64) -> Vector3<f64> {
    let (a, b) = geometry.tangents(state, k, u, v);
    a.cross(&b).normalize()
}
