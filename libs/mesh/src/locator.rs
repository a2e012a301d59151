//! Nearest-triangle queries on a mesh, accelerated by a uniform grid of cells.
//!
//! Each triangle is listed in every cell that its bounding box, inflated by the locator's
//! `reach`, overlaps. A query within `reach` therefore only looks at the one cell holding
//! the query point; a longer query scans the cells of its box. Lists are in triangle
//! order and ties go to the lowest triangle index, so answers do not depend on threads.

use nalgebra::{Point3, Vector3};

use crate::closest::closest_point_on_triangle;
use crate::{MeshError, TriMesh};

/// Built once from a mesh (it copies the corners it needs), then queried from any number
/// of threads (`Sync`).
#[derive(Debug, Clone)]
pub struct TriangleLocator {
    corners: Vec<[Point3<f64>; 3]>,
    boxes: Vec<(Point3<f64>, Point3<f64>)>,
    leaflet: Vec<u16>,
    reach: f64,
    origin: Point3<f64>,
    cell: f64,
    dims: [usize; 3],
    cell_start: Vec<u32>,
    cell_tris: Vec<u32>,
}

/// Most cells per triangle (plus a floor), so the grid stays small for tiny meshes.
const CELLS_PER_TRIANGLE: usize = 8;
const MAX_CELLS: usize = 1 << 24;

impl TriangleLocator {
    /// `reach_mm` is the query distance the structure is tuned for (e.g. half the shell
    /// thickness plus a voxel); any `max_dist` works, longer ones scan more cells.
    pub fn new(mesh: &TriMesh, reach_mm: f64) -> Result<Self, MeshError> {
        mesh.validate()?;
        if !reach_mm.is_finite() || reach_mm < 0.0 {
            return Err(MeshError::Invalid(format!("locator reach is {reach_mm} mm, expected a finite value ≥ 0")));
        }
        let corners: Vec<[Point3<f64>; 3]> = (0..mesh.triangles.len()).map(|t| mesh.corners(t)).collect();
        let boxes: Vec<(Point3<f64>, Point3<f64>)> =
            corners.iter().map(|c| (c[0].inf(&c[1]).inf(&c[2]), c[0].sup(&c[1]).sup(&c[2]))).collect();
        let pad = Vector3::repeat(reach_mm);
        let (lo, hi) = match boxes.first() {
            Some(&first) => boxes.iter().fold(first, |(lo, hi), b| (lo.inf(&b.0), hi.sup(&b.1))),
            None => (Point3::origin(), Point3::origin()),
        };
        let (origin, extent) = (lo - pad, (hi + pad) - (lo - pad));
        if !extent.iter().all(|e| e.is_finite()) {
            return Err(MeshError::Invalid(format!("mesh extent {extent:?} mm is too large for a locator")));
        }
        let mean_size = if boxes.is_empty() {
            1.0
        } else {
            boxes.iter().map(|b| (b.1 - b.0).max()).sum::<f64>() / boxes.len() as f64
        };
        let limit = (CELLS_PER_TRIANGLE * corners.len() + 1024).min(MAX_CELLS);
        let mut cell = reach_mm.max(mean_size).max(extent.max() * 1e-6).max(1e-9);
        let dims = loop {
            let d = [0, 1, 2].map(|a| ((extent[a] / cell).floor() as usize + 1).max(1));
            if d[0].saturating_mul(d[1]).saturating_mul(d[2]) <= limit {
                break d;
            }
            cell *= 1.5;
        };
        let mut loc = TriangleLocator {
            corners,
            boxes,
            leaflet: mesh.leaflet.clone(),
            reach: reach_mm,
            origin,
            cell,
            dims,
            cell_start: Vec::new(),
            cell_tris: Vec::new(),
        };
        loc.fill_cells();
        Ok(loc)
    }

    /// Two passes (count, then place) so each cell's list is in triangle order.
    fn fill_cells(&mut self) {
        let ncells = self.dims[0] * self.dims[1] * self.dims[2];
        let pad = Vector3::repeat(self.reach);
        let ranges: Vec<[[usize; 2]; 3]> =
            self.boxes.iter().map(|b| self.cell_range(&(b.0 - pad), &(b.1 + pad))).collect();
        let mut counts = vec![0u32; ncells + 1];
        for r in &ranges {
            self.for_cells(r, |c| counts[c + 1] += 1);
        }
        for c in 0..ncells {
            counts[c + 1] += counts[c];
        }
        let mut next = counts.clone();
        let mut tris = vec![0u32; counts[ncells] as usize];
        for (t, r) in ranges.iter().enumerate() {
            self.for_cells(r, |c| {
                tris[next[c] as usize] = t as u32;
                next[c] += 1;
            });
        }
        self.cell_start = counts;
        self.cell_tris = tris;
    }

    fn for_cells(&self, r: &[[usize; 2]; 3], mut f: impl FnMut(usize)) {
        for k in r[2][0]..=r[2][1] {
            for j in r[1][0]..=r[1][1] {
                for i in r[0][0]..=r[0][1] {
                    f(i + self.dims[0] * (j + self.dims[1] * k));
                }
            }
        }
    }

    /// Cells overlapping the box, clamped to the grid.
    fn cell_range(&self, lo: &Point3<f64>, hi: &Point3<f64>) -> [[usize; 2]; 3] {
        [0, 1, 2].map(|a| {
            let top = (self.dims[a] - 1) as f64;
            let l = ((lo[a] - self.origin[a]) / self.cell).floor().clamp(0.0, top);
            let h = ((hi[a] - self.origin[a]) / self.cell).floor().clamp(0.0, top);
            [l as usize, h as usize]
        })
    }

    fn cell_of(&self, p: &Point3<f64>) -> Option<usize> {
        let mut idx = [0usize; 3];
        for a in 0..3 {
            let f = ((p[a] - self.origin[a]) / self.cell).floor();
            if !(f >= 0.0 && f < self.dims[a] as f64) {
                return None;
            }
            idx[a] = f as usize;
        }
        Some(idx[0] + self.dims[0] * (idx[1] + self.dims[1] * idx[2]))
    }

    fn cell_list(&self, c: usize) -> &[u32] {
        &self.cell_tris[self.cell_start[c] as usize..self.cell_start[c + 1] as usize]
    }

    pub fn reach(&self) -> f64 {
        self.reach
    }

    pub fn triangle_count(&self) -> usize {
        self.corners.len()
    }

    /// Leaflet id of triangle `t` (as in the mesh it was built from).
    pub fn leaflet(&self, t: usize) -> u16 {
        self.leaflet[t]
    }

    /// Corners of triangle `t`.
    pub fn corners(&self, t: usize) -> &[Point3<f64>; 3] {
        &self.corners[t]
    }

    /// Unit normal of triangle `t` (right-hand order; zero if degenerate).
    pub fn normal(&self, t: usize) -> Vector3<f64> {
        let [a, b, c] = &self.corners[t];
        (b - a).cross(&(c - a)).try_normalize(0.0).unwrap_or_else(Vector3::zeros)
    }

    /// Barycentric weights of point `q` (e.g. the closest point from [`Self::nearest`])
    /// in triangle `t`, for interpolating per-vertex data.
    pub fn barycentric(&self, t: usize, q: &Point3<f64>) -> [f64; 3] {
        let [a, b, c] = &self.corners[t];
        crate::closest::barycentric(q, a, b, c)
    }

    /// The triangle nearest to `p` among those within `max_dist` (inclusive): its index,
    /// the distance and the closest point on it. Ties go to the lowest index. None when
    /// no triangle is that close (or `max_dist` is negative or NaN).
    pub fn nearest(&self, p: &Point3<f64>, max_dist: f64) -> Option<(usize, f64, Point3<f64>)> {
        if max_dist.is_nan() || max_dist < 0.0 || !p.coords.iter().all(|c| c.is_finite()) {
            return None;
        }
        let mut best: Option<(usize, f64, Point3<f64>)> = None;
        let mut best_d2 = max_dist * max_dist;
        let mut consider = |t: usize, best: &mut Option<(usize, f64, Point3<f64>)>| {
            if box_distance2(p, &self.boxes[t]) > best_d2 {
                return;
            }
            let [a, b, c] = &self.corners[t];
            let q = closest_point_on_triangle(p, a, b, c);
            let d2 = (p - q).norm_squared();
            let better = match best {
                None => d2 <= best_d2,
                Some((bt, _, _)) => d2 < best_d2 || (d2 == best_d2 && t < *bt),
            };
            if better {
                best_d2 = d2;
                *best = Some((t, d2, q));
            }
        };
        self.for_candidates(p, max_dist, |t| consider(t, &mut best));
        best.map(|(t, d2, q)| (t, d2.sqrt(), q))
    }

    /// Every triangle within `max_dist` of `p` with its distance, by triangle index.
    pub fn within(&self, p: &Point3<f64>, max_dist: f64) -> Vec<(usize, f64)> {
        if max_dist.is_nan() || max_dist < 0.0 || !p.coords.iter().all(|c| c.is_finite()) {
            return Vec::new();
        }
        let mut found = Vec::new();
        self.for_candidates(p, max_dist, |t| {
            if box_distance2(p, &self.boxes[t]) <= max_dist * max_dist {
                let [a, b, c] = &self.corners[t];
                let d = (p - closest_point_on_triangle(p, a, b, c)).norm();
                if d <= max_dist {
                    found.push((t, d));
                }
            }
        });
        found.sort_by_key(|x| x.0);
        found.dedup_by_key(|x| x.0);
        found
    }

    /// Calls `f` on every triangle that may lie within `max_dist` of `p` (maybe twice).
    fn for_candidates(&self, p: &Point3<f64>, max_dist: f64, mut f: impl FnMut(usize)) {
        if self.corners.is_empty() {
            return;
        }
        if max_dist <= self.reach {
            if let Some(c) = self.cell_of(p) {
                self.cell_list(c).iter().for_each(|&t| f(t as usize));
            }
            return;
        }
        let pad = Vector3::repeat(max_dist);
        let (lo, hi) = (p - pad, p + pad);
        let grid_hi = self.origin + Vector3::from([0, 1, 2].map(|a| self.dims[a] as f64 * self.cell));
        if (0..3).any(|a| hi[a] < self.origin[a] || lo[a] > grid_hi[a]) {
            return;
        }
        let r = self.cell_range(&lo, &hi);
        let cells: usize = r.iter().map(|[l, h]| h - l + 1).product();
        if cells >= self.corners.len() {
            (0..self.corners.len()).for_each(&mut f);
        } else {
            self.for_cells(&r, |c| self.cell_list(c).iter().for_each(|&t| f(t as usize)));
        }
    }
}

#[inline]
fn box_distance2(p: &Point3<f64>, b: &(Point3<f64>, Point3<f64>)) -> f64 {
    let mut d2 = 0.0;
    for a in 0..3 {
        let d = (b.0[a] - p[a]).max(p[a] - b.1[a]).max(0.0);
        d2 += d * d;
    }
    d2
}
