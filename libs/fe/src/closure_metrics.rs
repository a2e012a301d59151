//! Measures of a closed valve: coaptation, gaps, folded triangles, how close the free edges
//! come to the valve axis, and the strain of the closed state.

use std::collections::HashMap;

use nalgebra::Vector3;
use vt_mesh::{BoundaryTag, TriMesh};

use crate::{FeError, ShellModel};

/// What a closure achieved at positions x.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosureMetrics {
    /// Smallest mid-surface distance over admissible vertex–triangle pairs closer than 3 h
    /// (`None` without contact settings or without such pairs) [mm].
    pub min_gap: Option<f64>,
    /// Vertex–triangle pairs of different leaflets inside the contact activation distance.
    pub coapting_pairs: usize,
    /// Reference area of the vertices in leaflet–leaflet contact [mm²].
    pub coaptation_area: f64,
    /// Triangles folded over: the current normal points away (dot < 0) from the current normal
    /// of a neighbour across an edge whose two faces were not folded in the reference.
    pub folded_triangles: usize,
    /// Per leaflet id (ascending): the smallest distance of its free-edge vertices to the axis [mm].
    pub free_edge_to_axis: Vec<(u16, f64)>,
    /// Reference-area-weighted mean and the maximum of the effective strain.
    pub mean_effective_strain: f64,
    pub max_effective_strain: f64,
}

/// Measures the closure of `mesh` (the model's mesh, for tags and leaflets) at positions x;
/// the valve axis is the line through `axis_point` along `axis`.
pub fn closure_metrics(
    model: &ShellModel,
    mesh: &TriMesh,
    x: &[Vector3<f64>],
    axis_point: Vector3<f64>,
    axis: Vector3<f64>,
) -> Result<ClosureMetrics, FeError> {
    if mesh.vertices.len() != x.len() || mesh.vertices.len() != model.vertex_count() {
        return Err(FeError::Settings(format!(
            "closure metrics: {} positions, {} mesh vertices, {} model vertices",
            x.len(),
            mesh.vertices.len(),
            model.vertex_count()
        )));
    }
    let axis = axis.try_normalize(0.0).ok_or_else(|| FeError::Settings("closure metrics: zero axis".into()))?;
    let h = model.settings().thickness;
    let states = model.face_states(x)?;
    let areas: Vec<f64> = model.faces.iter().map(|f| f.membrane.area).collect();
    let total_area: f64 = areas.iter().sum();
    let effective: Vec<f64> = states.iter().map(|s| s.effective_strain()).collect();
    let mean_effective_strain = effective.iter().zip(&areas).map(|(e, a)| e * a).sum::<f64>() / total_area;
    let max_effective_strain = effective.iter().copied().fold(0.0, f64::max);
    let normal = |p: &[Vector3<f64>], f: usize| {
        let t = mesh.triangles[f].map(|v| p[v as usize]);
        (t[1] - t[0]).cross(&(t[2] - t[0]))
    };
    let reference: Vec<Vector3<f64>> = mesh.vertices.iter().map(|p| p.coords).collect();
    let directed: HashMap<(u32, u32), usize> =
        mesh.triangles.iter().enumerate().flat_map(|(f, t)| (0..3).map(move |i| ((t[i], t[(i + 1) % 3]), f))).collect();
    let folded_triangles = (0..mesh.triangles.len())
        .filter(|&f| {
            let t = mesh.triangles[f];
            (0..3).filter_map(|i| directed.get(&(t[(i + 1) % 3], t[i]))).any(|&g| {
                normal(&reference, f).dot(&normal(&reference, g)) > 0.0 && normal(x, f).dot(&normal(x, g)) < 0.0
            })
        })
        .count();
    let free_edge_to_axis = free_edge_to_axis(mesh, x, axis_point, axis);
    Ok(ClosureMetrics {
        min_gap: model.min_contact_distance(x, 3.0 * h),
        coapting_pairs: model.coapting_pairs(x),
        coaptation_area: model.coaptation_area(x),
        folded_triangles,
        free_edge_to_axis,
        mean_effective_strain,
        max_effective_strain,
    })
}

/// Per leaflet id (ascending): the smallest distance of its free-edge vertices at x to the
/// line through `axis_point` along the unit vector `axis` [mm].
pub fn free_edge_to_axis(
    mesh: &TriMesh,
    x: &[Vector3<f64>],
    axis_point: Vector3<f64>,
    axis: Vector3<f64>,
) -> Vec<(u16, f64)> {
    let mut best: Vec<(u16, f64)> = Vec::new();
    for (f, tri) in mesh.triangles.iter().enumerate() {
        let leaflet = mesh.leaflet[f];
        for &v in tri.iter().filter(|&&v| mesh.boundary[v as usize] == BoundaryTag::FreeEdge) {
            let r = x[v as usize] - axis_point;
            let d = (r - axis * r.dot(&axis)).norm();
            match best.iter_mut().find(|(l, _)| *l == leaflet) {
                Some((_, b)) => *b = b.min(d),
                None => best.push((leaflet, d)),
            }
        }
    }
    best.sort_by_key(|(l, _)| *l);
    best
}
