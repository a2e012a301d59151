//! Steps 5–7: the FE closure as a dense map from the synthetic closed state back to the
//! open state, and the synthetic closed image.
//!
//! Two ways (`FePrior`): the paper's — rasterise the kept FE frames as binary shells on
//! the image grid and register consecutive frames (φ_k: B_k → B_{k−1}, SSD), composed as
//! φ1 ∘ φ2 ∘ … (application order `[φ_{N−1}, …, φ1]`) — or the FE mesh displacement
//! extended smoothly into the volume ([`extension_field`]).

use std::sync::Arc;

use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use vt_mesh::{ShellFill, TriMesh, TriangleLocator};
use vt_observe::Observer;
use vt_transform::{Chain, DisplacementField, Transform};
use vt_volume::{Geometry, GrayVolume};

use crate::{FeClosure, PipelineError, Registration, RegistrationSettings};

/// The FE prior: synthetic closed space → open space.
#[derive(Debug, Clone)]
pub enum PriorMap {
    /// φ_k registered from binary frame k−1 (moving) to frame k (fixed), k = 1…N−1.
    Registration { binaries: Vec<GrayVolume>, steps: Vec<Registration> },
    /// u on the closed grid: x + u(x) is the open position of the FE material point at x.
    Extension(Arc<DisplacementField>),
}

impl PriorMap {
    /// The pull-back synthetic → open in application order.
    pub fn pull_back(&self) -> Vec<Transform> {
        match self {
            PriorMap::Registration { steps, .. } => steps.iter().rev().flat_map(|r| r.pull_back()).collect(),
            PriorMap::Extension(field) => vec![Transform::Field(field.clone())],
        }
    }
}

/// Step 5: each frame's shell (mid-surface ± thickness/2) as a 0/1 image on `grid`.
pub fn rasterise_frames(
    frames: &FeClosure,
    thickness_mm: f64,
    grid: &Geometry,
) -> Result<Vec<GrayVolume>, PipelineError> {
    frames
        .frames
        .iter()
        .map(|f| {
            vt_mesh::rasterise_shell(&f.mesh, thickness_mm, grid, ShellFill::Binary)
                .map_err(PipelineError::mesh("rasterising the FE frames"))
        })
        .collect()
}

/// Step 6: φ_k for consecutive binary frames (fixed = frame k, moving = frame k − 1).
pub fn register_frames(
    binaries: &[GrayVolume],
    settings: &RegistrationSettings,
    observer: &dyn Observer,
) -> Result<Vec<Registration>, PipelineError> {
    binaries.windows(2).map(|w| crate::register_pair(&w[1], &w[0], settings, "FE prior (φ_k)", observer)).collect()
}

/// Step 7: the open image through the prior, on the closed grid (one resampling).
pub fn synthetic_image(open: &GrayVolume, prior: &PriorMap, grid: &Geometry) -> Result<GrayVolume, PipelineError> {
    let chain = Chain::new(prior.pull_back()).map_err(PipelineError::transform("synthetic image"))?;
    Ok(vt_transform::reslice_linear(open, &chain, grid, 0.0))
}

/// The alternative prior: on `grid`, the displacement from the FE's last frame back to the
/// open mesh, extended into the volume. At a voxel x, the nearest triangle of the last frame
/// (within R = 3σ) names the leaflet; the vertices of that leaflet within R give a
/// Gaussian-weighted (σ) average of their displacements X_open − x_last, faded to zero by
/// (1 − (d/R)²)² with d the distance to the mesh. Using one leaflet per voxel keeps coapted
/// leaflets (closer than the thickness) from averaging each other's open positions.
/// Deterministic: each voxel sums its vertices in a fixed order.
pub fn extension_field(
    open: &TriMesh,
    last: &TriMesh,
    grid: &Geometry,
    sigma_mm: f64,
) -> Result<DisplacementField, PipelineError> {
    if open.vertices.len() != last.vertices.len() {
        return Err(PipelineError::Parameter {
            name: "prior",
            message: format!("open mesh {} vertices, FE frame {}", open.vertices.len(), last.vertices.len()),
        });
    }
    let reach = 3.0 * sigma_mm;
    let locator = TriangleLocator::new(last, reach).map_err(PipelineError::mesh("FE prior (extension)"))?;
    let leaflet_of_vertex = vertex_leaflets(last);
    let bins = VertexBins::new(&last.vertices, reach);
    let displacement: Vec<Vector3<f64>> = open.vertices.iter().zip(&last.vertices).map(|(o, l)| o - l).collect();
    let inv_two_sigma2 = 1.0 / (2.0 * sigma_mm * sigma_mm);
    let data = (0..grid.len())
        .into_par_iter()
        .with_min_len(256)
        .map(|n| {
            let x = grid.index_to_world(n);
            let Some((t, d, _)) = locator.nearest(&x, reach) else { return Vector3::zeros() };
            let leaflet = locator.leaflet(t);
            let (mut sum, mut weight) = (Vector3::zeros(), 0.0);
            bins.for_each_near(&x, |v| {
                if leaflet_of_vertex[v] == leaflet {
                    let r2 = (last.vertices[v] - x).norm_squared();
                    if r2 <= reach * reach {
                        let w = (-r2 * inv_two_sigma2).exp();
                        sum += displacement[v] * w;
                        weight += w;
                    }
                }
            });
            if weight <= 0.0 {
                return Vector3::zeros();
            }
            let fade = (1.0 - (d / reach).powi(2)).max(0.0).powi(2);
            sum * (fade / weight)
        })
        .collect();
    DisplacementField::from_vec(grid.clone(), data).map_err(PipelineError::transform("FE prior (extension)"))
}

/// The leaflet of each vertex: that of the first triangle using it.
fn vertex_leaflets(mesh: &TriMesh) -> Vec<u16> {
    let mut out = vec![u16::MAX; mesh.vertices.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for &v in tri {
            if out[v as usize] == u16::MAX {
                out[v as usize] = mesh.leaflet[t];
            }
        }
    }
    out
}

/// Vertices binned on a uniform grid of cell `cell` mm, each bin in index order.
struct VertexBins {
    origin: Point3<f64>,
    cell: f64,
    dims: [usize; 3],
    start: Vec<usize>,
    members: Vec<usize>,
}

impl VertexBins {
    fn new(points: &[Point3<f64>], cell: f64) -> Self {
        let lo = points.iter().fold(Point3::from(Vector3::repeat(f64::INFINITY)), |a, p| a.inf(p));
        let hi = points.iter().fold(Point3::from(Vector3::repeat(f64::NEG_INFINITY)), |a, p| a.sup(p));
        let (origin, cell, dims) = if points.is_empty() {
            (Point3::origin(), cell, [1, 1, 1])
        } else {
            // At most 1024 cells per axis: a larger extent gets larger cells (still correct).
            let cell = cell.max((hi - lo).max() / 1000.0);
            (lo, cell, std::array::from_fn(|a| ((hi[a] - lo[a]) / cell).floor() as usize + 1))
        };
        let mut bins = VertexBins { origin, cell, dims, start: Vec::new(), members: Vec::new() };
        let ncell = dims[0] * dims[1] * dims[2];
        let mut count = vec![0usize; ncell + 1];
        let keys: Vec<usize> = points.iter().map(|p| bins.key(bins.cell_of(p))).collect();
        for &k in &keys {
            count[k + 1] += 1;
        }
        for c in 0..ncell {
            count[c + 1] += count[c];
        }
        let mut fill = count.clone();
        let mut members = vec![0; points.len()];
        for (v, &k) in keys.iter().enumerate() {
            members[fill[k]] = v;
            fill[k] += 1;
        }
        bins.start = count;
        bins.members = members;
        bins
    }

    fn cell_of(&self, p: &Point3<f64>) -> [i64; 3] {
        std::array::from_fn(|a| ((p[a] - self.origin[a]) / self.cell).floor() as i64)
    }

    fn key(&self, c: [i64; 3]) -> usize {
        let clamp = |a: usize| c[a].clamp(0, self.dims[a] as i64 - 1) as usize;
        clamp(0) + self.dims[0] * (clamp(1) + self.dims[1] * clamp(2))
    }

    /// Calls `f` for every vertex in the 27 cells around `p` (cells in a fixed order).
    fn for_each_near(&self, p: &Point3<f64>, mut f: impl FnMut(usize)) {
        let c = self.cell_of(p);
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let q = [c[0] + dx, c[1] + dy, c[2] + dz];
                    if (0..3).any(|a| q[a] < 0 || q[a] >= self.dims[a] as i64) {
                        continue;
                    }
                    let k = self.key(q);
                    for &v in &self.members[self.start[k]..self.start[k + 1]] {
                        f(v);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat square patch in z = 0 of (n+1)² vertices at 0.5 mm, one leaflet.
    fn patch(n: usize, leaflet: u16) -> TriMesh {
        let mut vertices = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                vertices.push(Point3::new(0.5 * i as f64, 0.5 * j as f64, 0.0));
            }
        }
        let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
        let mut triangles = Vec::new();
        for j in 0..n {
            for i in 0..n {
                triangles.push([id(i, j), id(i + 1, j), id(i, j + 1)]);
                triangles.push([id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        TriMesh::new(vertices, triangles, leaflet).unwrap()
    }

    #[test]
    fn a_translated_patch_gives_its_translation_on_the_surface_fading_to_zero() {
        let last = patch(16, 1);
        let shift = Vector3::new(0.7, -0.4, 1.1);
        let mut open = last.clone();
        for p in &mut open.vertices {
            *p += shift;
        }
        // Voxel centres at z = 0 (on the surface), 0.9 and 5 mm above it, over the patch centre.
        let grid = Geometry::new([5, 5, 12], [0.5, 0.5, 0.1], [3.0, 3.0, 0.0]).unwrap();
        let sigma = 0.5;
        let field = extension_field(&open, &last, &grid, sigma).unwrap();
        let reach = 3.0 * sigma;
        for (n, u) in field.data().iter().enumerate() {
            let [_, _, k] = grid.ijk(n);
            let d = 0.1 * k as f64;
            let expected = shift * (1.0 - (d / reach).powi(2)).max(0.0).powi(2);
            assert!((u - expected).norm() < 1e-12, "voxel {n} at height {d}: {u} vs {expected}");
        }
        let far = Geometry::new([2, 2, 2], [1.0; 3], [3.0, 3.0, 5.0]).unwrap();
        let zero = extension_field(&open, &last, &far, sigma).unwrap();
        assert!(zero.data().iter().all(|u| *u == Vector3::zeros()));
    }

    #[test]
    fn coapted_leaflets_keep_their_own_displacement() {
        // Two parallel leaflets 0.6 mm apart (closer than a thickness) moving apart when opening.
        let lower = patch(16, 1);
        let mut upper = patch(16, 2);
        for p in &mut upper.vertices {
            p.z += 0.6;
        }
        let mut last = lower.clone();
        let offset = last.vertices.len() as u32;
        last.vertices.extend(upper.vertices.iter().copied());
        last.triangles.extend(upper.triangles.iter().map(|t| t.map(|v| v + offset)));
        last.leaflet.extend(upper.leaflet.iter().copied());
        last.boundary.extend(upper.boundary.iter().copied());
        let mut open = last.clone();
        let half = lower.vertices.len();
        for (v, p) in open.vertices.iter_mut().enumerate() {
            p.z += if v < half { -3.0 } else { 3.0 };
        }
        let grid = Geometry::new([1, 1, 2], [1.0, 1.0, 0.2], [4.0, 4.0, 0.1]).unwrap();
        let field = extension_field(&open, &last, &grid, 1.0).unwrap();
        let (below, above) = (field.data()[0], field.data()[1]);
        assert!(below.z < -2.9 && above.z > 2.9, "{below} {above}");
    }
}
