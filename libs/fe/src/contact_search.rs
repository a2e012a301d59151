//! The contact broad phase: which vertex–triangle pairs are close at the current positions.
//!
//! A uniform hash grid of triangle boxes (inflated by the search radius) is rebuilt at every
//! call, so the pair set is a function of the positions alone. Candidates are filtered by each
//! triangle's bounding sphere before the exact point–triangle distance is computed, and the
//! exclusion rules (the vertex's own neighbourhood) are precomputed once per model from the
//! reference configuration as a sorted list per vertex.
//!
//! A Newton iteration searches many times at nearly the same positions (contact terms at
//! every line-search trial, the step limiter, the end-of-step check), so searches go through
//! Verlet lists ([`VerletLists`]): the pairs within a padded radius of the last positions,
//! valid while no vertex has moved more than half the padding.

use std::collections::HashMap;
use std::sync::Mutex;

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
    verlet: VerletLists,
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
        let (excluded_start, excluded) = compressed_rows(&lists);
        ContactGeometry {
            triangles,
            leaflet,
            vertex_area,
            vertex_leaflet,
            excluded_start,
            excluded,
            verlet: VerletLists::default(),
        }
    }

    /// Whether vertex v and triangle t may be in contact at all.
    fn admissible(&self, v: usize, t: usize) -> bool {
        self.excluded[self.excluded_start[v]..self.excluded_start[v + 1]].binary_search(&(t as u32)).is_err()
    }
}

/// All admissible vertex–triangle pairs with current distance below `radius`, in (vertex,
/// triangle) order, with their distance. Parallel over vertices, deterministic; the same
/// pairs and distances (bit for bit) whether they come from a Verlet list or a fresh search.
pub(crate) fn close_pairs(geometry: &ContactGeometry, x: &[Vector3<f64>], radius: f64) -> Vec<(usize, usize, f64)> {
    if !x.iter().all(|p| p.iter().all(|c| c.is_finite())) {
        // Non-finite iterates are rejected by the element terms; no pair can be located.
        return Vec::new();
    }
    geometry.verlet.pairs_within(geometry, x, radius)
}

/// Admissible pairs closer than `radius` at x from the hash grid, grouped by vertex (CSR:
/// the pairs of vertex v are `pairs[start[v]..start[v + 1]]`, sorted by triangle).
fn search(geometry: &ContactGeometry, x: &[Vector3<f64>], radius: f64) -> VerletList {
    let hash = TriangleHash::new(x, &geometry.triangles, radius);
    let per_vertex: Vec<Vec<(u32, f64)>> = (0..x.len())
        .into_par_iter()
        .map(|v| {
            let mut found: Vec<(u32, f64)> = hash
                .candidates(&x[v], radius)
                .filter(|&t| geometry.admissible(v, t))
                .filter_map(|t| {
                    let (_, d) = closest_region(&x[v], &geometry.triangles[t].map(|i| x[i]));
                    (d < radius).then_some((t as u32, d))
                })
                .collect();
            found.sort_by_key(|p| p.0);
            found
        })
        .collect();
    let (start, pairs) = compressed_rows(&per_vertex);
    VerletList { last_use: 0, positions: x.to_vec(), radius, start, pairs }
}

/// Per-vertex lists as compressed rows: the items of vertex v are `items[start[v]..start[v + 1]]`.
fn compressed_rows<T: Clone>(lists: &[Vec<T>]) -> (Vec<usize>, Vec<T>) {
    let mut start = Vec::with_capacity(lists.len() + 1);
    start.push(0);
    for list in lists {
        start.push(start[start.len() - 1] + list.len());
    }
    (start, lists.concat())
}

/// The admissible pairs within `radius` of `positions` (a search result kept for reuse).
struct VerletList {
    /// When the list was last used (the lists' clock: the least recently used one goes).
    last_use: u64,
    positions: Vec<Vector3<f64>>,
    radius: f64,
    start: Vec<usize>,
    pairs: Vec<(u32, f64)>,
}

impl VerletList {
    /// Whether every pair closer than `radius` at x is in this list: a vertex–triangle
    /// distance changes by at most the vertex's motion plus the largest motion of the
    /// triangle's corners, so pairs closer than r at x were closer than r + 2 max|x − x₀|
    /// at x₀. Lists more than twice as wide as needed are not used (too many candidates).
    fn covers(&self, x: &[Vector3<f64>], radius: f64) -> bool {
        if x.len() != self.positions.len() || self.radius > 2.0 * radius {
            return false;
        }
        let moved = x.iter().zip(&self.positions).fold(0.0f64, |m, (a, b)| m.max((a - b).norm()));
        // The margin keeps round-off in the distances on the safe side.
        radius + 2.0 * moved * (1.0 + 1e-9) + 1e-12 < self.radius
    }

    /// The pairs closer than `radius` at x (exact distances at x), in (vertex, triangle) order.
    fn within(&self, geometry: &ContactGeometry, x: &[Vector3<f64>], radius: f64) -> Vec<(usize, usize, f64)> {
        let unchanged = x == self.positions.as_slice();
        let per_vertex: Vec<Vec<(usize, usize, f64)>> = (0..x.len())
            .into_par_iter()
            .map(|v| {
                self.pairs[self.start[v]..self.start[v + 1]]
                    .iter()
                    .filter_map(|&(t, d0)| {
                        let t = t as usize;
                        let d =
                            if unchanged { d0 } else { closest_region(&x[v], &geometry.triangles[t].map(|i| x[i])).1 };
                        (d < radius).then_some((v, t, d))
                    })
                    .collect()
            })
            .collect();
        per_vertex.concat()
    }
}

/// Recent search results of one contact geometry. Two lists, since the searches come in two
/// sizes (contact terms and the end-of-step check near the activation distance; the step
/// limiter up to twice that); a search no list covers replaces the least recently used one.
/// The lists only save time: [`close_pairs`] returns the same bits with or without them.
#[derive(Default)]
struct VerletLists {
    /// The clock (counts uses) and the lists.
    lists: Mutex<(u64, [Option<VerletList>; 2])>,
    /// Searches the lists could not answer (for the tests: the lists must be used).
    #[cfg(test)]
    searches: std::sync::atomic::AtomicUsize,
}

impl VerletLists {
    /// The padding of a new list: half the radius asked for.
    const PADDING: f64 = 0.5;

    fn pairs_within(&self, geometry: &ContactGeometry, x: &[Vector3<f64>], radius: f64) -> Vec<(usize, usize, f64)> {
        let list = self.take_covering(x, radius).unwrap_or_else(|| {
            #[cfg(test)]
            self.searches.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            search(geometry, x, radius * (1.0 + Self::PADDING))
        });
        let pairs = list.within(geometry, x, radius);
        self.put_back(list);
        pairs
    }

    /// Takes out a list that covers the query. The lock is held only to take and to put
    /// back, never during a search (which runs on the rayon pool: a caller blocked on the
    /// lock inside the pool could otherwise hold up the search it waits for).
    fn take_covering(&self, x: &[Vector3<f64>], radius: f64) -> Option<VerletList> {
        // A poisoned lock (a panic elsewhere) only loses the reuse.
        let mut guard = self.lists.lock().ok()?;
        let (clock, lists) = &mut *guard;
        *clock += 1;
        let mut list = lists.iter_mut().find(|l| l.as_ref().is_some_and(|l| l.covers(x, radius)))?.take()?;
        list.last_use = *clock;
        Some(list)
    }

    /// Keeps `list` in an empty slot, or in place of the least recently used one.
    fn put_back(&self, mut list: VerletList) {
        let Ok(mut guard) = self.lists.lock() else { return };
        let (clock, lists) = &mut *guard;
        list.last_use = *clock;
        if let Some(slot) = lists.iter_mut().min_by_key(|l| l.as_ref().map_or(0, |l| l.last_use)) {
            *slot = Some(list);
        }
    }
}

impl Clone for VerletLists {
    /// A clone starts without lists (they are a cache of the original's searches).
    fn clone(&self) -> Self {
        VerletLists::default()
    }
}

impl std::fmt::Debug for VerletLists {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("VerletLists")
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use vt_phantom::{Age, Phantom, PhantomSpec, ValveType};

    /// Along the phantom's opening-to-closing path, in small moves (lists reused) and jumps
    /// (lists replaced), at the two radii the solver uses, the pairs from the Verlet lists are
    /// those of a fresh search, bit for bit.
    #[test]
    fn verlet_lists_give_the_pairs_of_a_fresh_search() {
        let spec = PhantomSpec { radial_intervals: 8, ..PhantomSpec::new(ValveType::Tav, Age::Adult) };
        let phantom = Phantom::build(&spec).unwrap();
        let (open, closed) = (&phantom.open_valve_mesh.vertices, &phantom.closed_valve_mesh.vertices);
        let reference: Vec<Vector3<f64>> = open.iter().map(|p| p.coords).collect();
        let settings = ContactSettings::for_thickness(phantom.thickness_mm);
        let geometry = ContactGeometry::new(
            &reference,
            phantom.open_valve_mesh.triangles.iter().map(|t| t.map(|v| v as usize)).collect(),
            phantom.open_valve_mesh.leaflet.clone(),
            &settings,
        );
        let mut fractions: Vec<f64> = (0..=40).map(|k| 0.6 + 0.01 * k as f64).collect();
        fractions.extend([0.2, 0.95, 0.951, 1.0]);
        let mut pairs_seen = 0;
        for s in fractions {
            let x: Vec<Vector3<f64>> =
                open.iter().zip(closed).map(|(a, b)| a.coords * (1.0 - s) + b.coords * s).collect();
            for radius in [settings.activation(), 2.0 * settings.activation()] {
                let cached = close_pairs(&geometry, &x, radius);
                let fresh = search(&geometry, &x, radius).within(&geometry, &x, radius);
                assert_eq!(cached.len(), fresh.len(), "s = {s}, radius {radius}");
                for (a, b) in cached.iter().zip(&fresh) {
                    assert_eq!((a.0, a.1, a.2.to_bits()), (b.0, b.1, b.2.to_bits()), "s = {s}, radius {radius}");
                }
                pairs_seen += cached.len();
            }
        }
        let searches = geometry.verlet.searches.load(std::sync::atomic::Ordering::Relaxed);
        assert!(pairs_seen > 1000, "the closing leaflets come into contact ({pairs_seen} pairs)");
        assert!(searches < 45, "{searches} searches for 90 queries: the lists are reused");
        assert!(searches > 4, "{searches} searches: the lists are replaced when the leaflets move far");
    }
}
