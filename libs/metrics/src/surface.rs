//! Surfel-based surface distances between two binary masks, as DeepMind's
//! `surface-distance` (`compute_surface_distances`) defines them.
//!
//! The surface of a mask is sampled at voxel corners (a grid shifted by half a voxel):
//! a corner is a surface point when the 8 voxels around it are neither all inside nor
//! all outside; voxels outside the volume count as outside. Each surface point carries
//! the marching-cubes area of its neighbourhood (see `surfel_table`). The distance
//! from a surface point of one mask to the other surface is the Euclidean distance
//! to the nearest surface corner of the other mask.
//!
//! Distances are measured in voxel-index space scaled by the spacing, as that package
//! does (it takes spacing only, no direction). For an orthonormal direction matrix,
//! which every `Geometry` has, this equals the distance in world millimetres.

use rayon::prelude::*;
use vt_volume::{distance_transform, BinaryVolume, Geometry, Volume, GRID_TOLERANCE_MM};

use crate::surfel_table::surfel_area_table;
use crate::{describe_grid, MetricsError, Side};

/// One surface element of a mask: its distance to the other mask's surface and its area.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Surfel {
    pub distance_mm: f64,
    pub area_mm2: f64,
}

/// The surfels of both masks with their distances to the other surface, each list
/// sorted by (distance, area) ascending, as `compute_surface_distances` returns them.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceDistances {
    a_to_b: Vec<Surfel>,
    b_to_a: Vec<Surfel>,
}

impl SurfaceDistances {
    /// Surfels of `a`, with their distances to the surface of `b`.
    pub fn a_to_b(&self) -> &[Surfel] {
        &self.a_to_b
    }

    /// Surfels of `b`, with their distances to the surface of `a`.
    pub fn b_to_a(&self) -> &[Surfel] {
        &self.b_to_a
    }

    pub fn surface_area_a_mm2(&self) -> f64 {
        total_area(&self.a_to_b)
    }

    pub fn surface_area_b_mm2(&self) -> f64 {
        total_area(&self.b_to_a)
    }

    /// Area-weighted mean distance from the surface of `a` to that of `b`.
    pub fn mean_a_to_b_mm(&self) -> f64 {
        weighted_mean(&self.a_to_b)
    }

    /// Area-weighted mean distance from the surface of `b` to that of `a`.
    pub fn mean_b_to_a_mm(&self) -> f64 {
        weighted_mean(&self.b_to_a)
    }

    /// valvetrack's MSD: the mean of the two directed means (PHANTOM.md §4).
    pub fn mean_surface_distance_mm(&self) -> f64 {
        0.5 * (self.mean_a_to_b_mm() + self.mean_b_to_a_mm())
    }

    /// `compute_robust_hausdorff(…, percent)`: the area-weighted `percent` percentile of
    /// each directed list, then the larger of the two. `percent` must lie in [0, 100].
    pub fn robust_hausdorff_mm(&self, percent: f64) -> Result<f64, MetricsError> {
        if !(0.0..=100.0).contains(&percent) {
            return Err(MetricsError::InvalidPercent(percent));
        }
        Ok(weighted_percentile(&self.a_to_b, percent).max(weighted_percentile(&self.b_to_a, percent)))
    }

    /// The Hausdorff distance: the largest distance in either direction.
    pub fn hausdorff_mm(&self) -> f64 {
        let max = |s: &[Surfel]| s.last().map_or(0.0, |x| x.distance_mm);
        max(&self.a_to_b).max(max(&self.b_to_a))
    }
}

/// Sequential sum in list order, so the result does not depend on threads.
fn total_area(surfels: &[Surfel]) -> f64 {
    surfels.iter().map(|s| s.area_mm2).sum()
}

fn weighted_mean(surfels: &[Surfel]) -> f64 {
    let weighted: f64 = surfels.iter().map(|s| s.distance_mm * s.area_mm2).sum();
    weighted / total_area(surfels)
}

/// The first distance (in sorted order) at which the normalised cumulative area
/// reaches `percent`/100 (numpy `searchsorted`, side left), or the last distance.
fn weighted_percentile(surfels: &[Surfel], percent: f64) -> f64 {
    let total = total_area(surfels);
    let target = percent / 100.0;
    let mut cumulative = 0.0;
    for s in surfels {
        cumulative += s.area_mm2;
        if cumulative / total >= target {
            return s.distance_mm;
        }
    }
    surfels.last().map_or(f64::NAN, |s| s.distance_mm)
}

/// Surface distances between masks `a` and `b` (non-zero = inside) on the same grid.
///
/// Errors: the grids differ (beyond `GRID_TOLERANCE_MM`), or a mask is empty (the
/// package would return infinite distances; we refuse instead).
pub fn surface_distances(a: &BinaryVolume, b: &BinaryVolume) -> Result<SurfaceDistances, MetricsError> {
    check_same_grid(a.geometry(), b.geometry())?;
    let empty_a = a.data().par_iter().all(|&v| v == 0);
    let empty_b = b.data().par_iter().all(|&v| v == 0);
    if let Some(side) = Side::from_flags(empty_a, empty_b) {
        return Err(MetricsError::EmptyMask(side));
    }
    let Some(bbox) = union_bounding_box(a, b) else {
        return Err(MetricsError::EmptyMask(Side::Both));
    };
    let corners = CornerGrid::new(a.geometry(), &bbox);
    let codes_a = corners.codes(a);
    let codes_b = corners.codes(b);
    let border_a = corners.border(&codes_a)?;
    let border_b = corners.border(&codes_b)?;
    let to_a = distance_transform(&border_a)?;
    let to_b = distance_transform(&border_b)?;
    let table = surfel_area_table(corners.spacing);
    Ok(SurfaceDistances {
        a_to_b: sorted_surfels(&codes_a, &to_b, &table),
        b_to_a: sorted_surfels(&codes_b, &to_a, &table),
    })
}

pub(crate) fn check_same_grid(a: &Geometry, b: &Geometry) -> Result<(), MetricsError> {
    if a.same_grid(b, GRID_TOLERANCE_MM) {
        Ok(())
    } else {
        Err(MetricsError::GridMismatch { a: describe_grid(a), b: describe_grid(b) })
    }
}

/// Inclusive voxel bounds `[min, max]` per axis.
struct BoundingBox {
    min: [usize; 3],
    max: [usize; 3],
}

/// Bounding box of the voxels that are non-zero in `a` or `b`; `None` when both are empty.
fn union_bounding_box(a: &BinaryVolume, b: &BinaryVolume) -> Option<BoundingBox> {
    let g = a.geometry();
    let [nx, ny, _] = g.dims;
    let slab = nx * ny;
    // Per z-slab bounds, combined with min/max (order-independent, so deterministic).
    let per_slab: Vec<Option<BoundingBox>> = a
        .data()
        .par_chunks(slab)
        .zip(b.data().par_chunks(slab))
        .enumerate()
        .map(|(k, (sa, sb))| {
            let mut bounds: Option<BoundingBox> = None;
            for (idx, (&va, &vb)) in sa.iter().zip(sb).enumerate() {
                if va == 0 && vb == 0 {
                    continue;
                }
                let (i, j) = (idx % nx, idx / nx);
                let bb = bounds.get_or_insert(BoundingBox { min: [i, j, k], max: [i, j, k] });
                bb.min = [bb.min[0].min(i), bb.min[1].min(j), k];
                bb.max = [bb.max[0].max(i), bb.max[1].max(j), k];
            }
            bounds
        })
        .collect();
    per_slab.into_iter().flatten().reduce(|x, y| BoundingBox {
        min: [x.min[0].min(y.min[0]), x.min[1].min(y.min[1]), x.min[2].min(y.min[2])],
        max: [x.max[0].max(y.max[0]), x.max[1].max(y.max[1]), x.max[2].max(y.max[2])],
    })
}

/// The voxel corners around a bounding box: corner `c` lies at voxel coordinate
/// `offset + c − ½`, so its 8 voxels are `offset + c − 1 + {0,1}³`. One more corner
/// than voxels per axis covers the whole surface of everything inside the box.
struct CornerGrid {
    offset: [usize; 3],
    dims: [usize; 3],
    volume_dims: [usize; 3],
    spacing: [f64; 3],
}

impl CornerGrid {
    fn new(volume: &Geometry, bbox: &BoundingBox) -> Self {
        CornerGrid {
            offset: bbox.min,
            dims: [0, 1, 2].map(|k| bbox.max[k] - bbox.min[k] + 2),
            volume_dims: volume.dims,
            spacing: [volume.spacing.x, volume.spacing.y, volume.spacing.z],
        }
    }

    fn len(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Neighbourhood code of every corner (bit `7 − (4a+2b+c)` = voxel at offset (a,b,c)).
    fn codes(&self, mask: &BinaryVolume) -> Vec<u8> {
        let [cx, cy, _] = self.dims;
        let mut codes = vec![0u8; self.len()];
        codes.par_chunks_mut(cx * cy).enumerate().for_each(|(ck, slab)| {
            for cj in 0..cy {
                for ci in 0..cx {
                    slab[ci + cx * cj] = self.code_at(mask, [ci, cj, ck]);
                }
            }
        });
        codes
    }

    fn code_at(&self, mask: &BinaryVolume, corner: [usize; 3]) -> u8 {
        let mut code = 0u8;
        for a in 0..2 {
            for b in 0..2 {
                for c in 0..2 {
                    if self.voxel_inside(mask, corner, [a, b, c]) {
                        code |= 1 << (7 - (4 * a + 2 * b + c));
                    }
                }
            }
        }
        code
    }

    /// Whether voxel `offset + corner − 1 + step` is inside the mask (outside the volume: no).
    fn voxel_inside(&self, mask: &BinaryVolume, corner: [usize; 3], step: [usize; 3]) -> bool {
        let mut v = [0usize; 3];
        for k in 0..3 {
            let shifted = self.offset[k] + corner[k] + step[k];
            if shifted == 0 || shifted > self.volume_dims[k] {
                return false;
            }
            v[k] = shifted - 1;
        }
        *mask.get(v[0], v[1], v[2]) != 0
    }

    /// Mask of the surface corners (code neither 0 nor 255) on the corner grid.
    /// Its geometry carries the spacing only: distances are index distances × spacing.
    fn border(&self, codes: &[u8]) -> Result<BinaryVolume, MetricsError> {
        let geometry = Geometry::new(self.dims, self.spacing, [0.0; 3])?;
        let data = codes.par_iter().map(|&c| u8::from(c != 0 && c != 255)).collect();
        Ok(Volume::from_vec(geometry, data)?)
    }
}

/// Surfels of one mask (its surface corners, in grid order), with their distance read
/// from the other mask's distance map, then sorted by (distance, area). Equal keys
/// are equal values, so an unstable parallel sort still gives the same bits.
fn sorted_surfels(codes: &[u8], distance_to_other: &Volume<f64>, table: &[f64; 256]) -> Vec<Surfel> {
    let distances = distance_to_other.data();
    let mut surfels: Vec<Surfel> = codes
        .par_iter()
        .zip(distances.par_iter())
        .filter(|(&c, _)| c != 0 && c != 255)
        .map(|(&c, &d)| Surfel { distance_mm: d, area_mm2: table[c as usize] })
        .collect();
    surfels
        .par_sort_unstable_by(|x, y| x.distance_mm.total_cmp(&y.distance_mm).then(x.area_mm2.total_cmp(&y.area_mm2)));
    surfels
}
