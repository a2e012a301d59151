//! The contact broad phase: which vertex–triangle pairs are close at the current positions.
//!
//! A uniform hash grid of triangle boxes (inflated by the search radius) is rebuilt at every
//! call, so the pair set is a function of the positions alone. Candidates are filtered by each
//! triangle's bounding sphere before the exact point–triangle distance is computed, and the
//! exclusion rules (the vertex's own neighbourhood) are precomputed once per model from the
//! reference configuration as a sorted list per vertex.

use std::collections::HashMap;

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::contact::{closest_region, ContactSettings};

/// Static geometry the contact search needs: triangles, leaflet ids, vertex weights and the
/// pairs that are never in contact.
#[derive(Debug, Clone)]
pub(crate) struct ContactGeometry {
    pub triangles: Vec<[usize; 3]>,
    pub leaflet: Vec<u16>,
    /// Reference lumped area (⅓ of the adjacent triangle areas) of every vertex.
    pub vertex_area: Vec<f64>,
    /// Leaflet of each vertex, `None` when its triangles belong to several leaflets (or none).
    pub vertex_leaflet: Vec<Option<u16>>,
    /// Excluded triangles of vertex v: `excluded[excluded_start[v]..excluded_start[v + 1]]`, sorted.
    excluded_start: Vec<usize>,
    excluded: Vec<u32>,
}

/// Uniform hash grid of triangles' boxes inflated by a radius, with each triangle's bounding
/// sphere (centre, radius) for a cheap rejection of far candidates.
struct TriangleHash {
    cell: f64,
    cells: HashMap<[i64; 3], Vec<u32>>,
    spheres: Vec<(Vector3<f64>, f64)>,
}

impl TriangleHash {
    fn key(&self, p: &Vector3<f64>) -> [i64; 3] {
        [0, 1, 2].map(|c| (p[c] / self.cell).floor() as i64)
    }

    /// Cell size: the radius, the mean triangle box size or 1/64 of the largest box, whichever is largest.
    fn new(x: &[Vector3<f64>], triangles: &[[usize; 3]], radius: f64) -> Self {
        let boxes: Vec<(Vector3<f64>, Vector3<f64>)> = triangles
            .iter()
            .map(|t| {
                let lo = x[t[0]].inf(&x[t[1]]).inf(&x[t[2]]);
                let hi = x[t[0]].sup(&x[t[1]]).sup(&x[t[2]]);
                (lo.add_scalar(-radius), hi.add_scalar(radius))
            })
            .collect();
        let spheres = triangles
            .iter()
            .map(|t| {
                let c = (x[t[0]] + x[t[1]] + x[t[2]]) / 3.0;
                let r2 = t.iter().map(|&i| (x[i] - c).norm_squared()).fold(0.0, f64::max);
                (c, r2.sqrt())
            })
            .collect();
        let extents = boxes.iter().map(|(lo, hi)| (hi - lo).amax());
        let mean = extents.clone().sum::<f64>() / boxes.len().max(1) as f64;
        // The largest box spans at most 64 cells per axis, so a distorted iterate stays cheap.
        let largest = extents.fold(0.0f64, f64::max);
        let cell = mean.max(radius).max(largest / 64.0).max(1e-12);
        let mut hash = TriangleHash { cell, cells: HashMap::new(), spheres };
        for (t, (lo, hi)) in boxes.iter().enumerate() {
            let (a, b) = (hash.key(lo), hash.key(hi));
            for i in a[0]..=b[0] {
                for j in a[1]..=b[1] {
                    for k in a[2]..=b[2] {
                        hash.cells.entry([i, j, k]).or_default().push(t as u32);
                    }
                }
            }
        }
        hash
    }

    /// Triangles that may lie within `radius` of p (a superset; sorted by index).
    fn candidates<'a>(&'a self, p: &'a Vector3<f64>, radius: f64) -> impl Iterator<Item = usize> + 'a {
        self.cells.get(&self.key(p)).into_iter().flatten().map(|&t| t as usize).filter(move |&t| {
            let (c, r) = &self.spheres[t];
            (p - c).norm_squared() < (r + radius) * (r + radius)
        })
    }
}

impl ContactGeometry {
    /// Vertex weights, leaflets and the exclusion lists: vertex v and triangle t are never in
    /// contact when v belongs to t, when they lie on the same leaflet within `self_exclusion`
    /// of each other in the reference (the vertex's own neighbourhood), or when they lie on
    /// different leaflets closer than the activation distance in the reference (shared
    /// commissure regions).
    pub fn new(
        reference: &[Vector3<f64>],
        triangles: Vec<[usize; 3]>,
        leaflet: Vec<u16>,
        settings: &ContactSettings,
    ) -> Self {
        let n = reference.len();
        let mut vertex_area = vec![0.0; n];
        let mut vertex_leaflet: Vec<Option<Option<u16>>> = vec![None; n];
        for (t, tri) in triangles.iter().enumerate() {
            let [a, b, c] = tri.map(|i| reference[i]);
            let area = 0.5 * (b - a).cross(&(c - a)).norm();
            for &v in tri {
                vertex_area[v] += area / 3.0;
                vertex_leaflet[v] = match vertex_leaflet[v] {
                    None => Some(Some(leaflet[t])),
                    Some(Some(l)) if l == leaflet[t] => Some(Some(l)),
                    Some(_) => Some(None),
                };
            }
        }
        let vertex_leaflet: Vec<Option<u16>> = vertex_leaflet.into_iter().map(Option::flatten).collect();
        let radius = settings.self_exclusion.max(settings.activation());
        let hash = TriangleHash::new(reference, &triangles, radius);
        let lists: Vec<Vec<u32>> = (0..n)
            .into_par_iter()
            .map(|v| {
                let mut list: Vec<u32> = hash
                    .candidates(&reference[v], radius)
                    .filter(|&t| {
                        let tri = triangles[t];
                        if tri.contains(&v) {
                            return true;
                        }
                        let other_leaflet = vertex_leaflet[v].is_some_and(|l| l != leaflet[t]);
                        let limit = if other_leaflet { settings.activation() } else { settings.self_exclusion };
                        closest_region(&reference[v], &tri.map(|i| reference[i])).1 < limit
                    })
                    .map(|t| t as u32)
                    .collect();
                list.sort_unstable();
                list
            })
            .collect();
        let mut excluded_start = Vec::with_capacity(n + 1);
        excluded_start.push(0);
        for list in &lists {
            excluded_start.push(excluded_start.last().copied().unwrap_or(0) + list.len());
        }
        let excluded = lists.concat();
        ContactGeometry { triangles, leaflet, vertex_area, vertex_leaflet, excluded_start, excluded }
    }

    /// Whether vertex v and triangle t may be in contact at all.
    fn admissible(&self, v: usize, t: usize) -> bool {
        self.excluded[self.excluded_start[v]..self.excluded_start[v + 1]].binary_search(&(t as u32)).is_err()
    }
}

/// All admissible vertex–triangle pairs with current distance below `radius`, in (vertex,
/// triangle) order, with their distance. Parallel over vertices, deterministic.
pub(crate) fn close_pairs(geometry: &ContactGeometry, x: &[Vector3<f64>], radius: f64) -> Vec<(usize, usize, f64)> {
    if !x.iter().all(|p| p.iter().all(|c| c.is_finite())) {
        // Non-finite iterates are rejected by the element terms; no pair can be located.
        return Vec::new();
    }
    let hash = TriangleHash::new(x, &geometry.triangles, radius);
    let per_vertex: Vec<Vec<(usize, usize, f64)>> = (0..x.len())
        .into_par_iter()
        .map(|v| {
            let mut found: Vec<(usize, usize, f64)> = hash
                .candidates(&x[v], radius)
                .filter(|&t| geometry.admissible(v, t))
                .filter_map(|t| {
                    let (_, d) = closest_region(&x[v], &geometry.triangles[t].map(|i| x[i]));
                    (d < radius).then_some((v, t, d))
                })
                .collect();
            found.sort_by_key(|p| p.1);
            found
        })
        .collect();
    per_vertex.into_iter().flatten().collect()
}

/// Largest step factor α ∈ (0, 1] such that moving x by α·step shrinks no admissible
/// vertex–triangle distance by more than `step_fraction` of itself. A triangle point moves by
/// a convex combination of its vertices' steps, so the distance of pair (v, t) changes by at
/// most α·max_i |s_v − s_{t_i}| (the pair's relative motion; a pair sliding together is not
/// limited). The search reach 2α max|step| is capped at 2 d̂ (α capped accordingly: no vertex
/// moves more than d̂ per Newton step): pairs beyond it cannot close, so the search stays local
/// and one huge Newton step cannot carry a surface through another.
pub(crate) fn step_limit(
    geometry: &ContactGeometry,
    settings: &ContactSettings,
    x: &[Vector3<f64>],
    step: &[Vector3<f64>],
) -> f64 {
    let largest = step.iter().fold(0.0f64, |m, s| m.max(s.norm()));
    if largest == 0.0 {
        return 1.0;
    }
    let alpha_cap = (settings.activation() / largest).min(1.0);
    let reach = 2.0 * alpha_cap * largest;
    close_pairs(geometry, x, reach).iter().fold(alpha_cap, |alpha, &(v, t, d)| {
        let relative = geometry.triangles[t].iter().map(|&i| (step[v] - step[i]).norm()).fold(0.0, f64::max);
        if relative > 0.0 {
            alpha.min(settings.step_fraction * d / relative)
        } else {
            alpha
        }
    })
}
