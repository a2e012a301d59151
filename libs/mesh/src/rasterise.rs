//! Rasterisation of a shell — a mid-surface plus a thickness — onto a voxel grid.
//!
//! A voxel centre belongs to the shell when its distance to the nearest triangle is at
//! most t/2 (unsigned distance, so open edges get rounded caps of radius t/2).
//! Slices along z run in parallel; each voxel is computed from the inputs alone.

use nalgebra::{Matrix3, Point3, Vector3};
use rayon::prelude::*;
use vt_volume::{Geometry, GrayVolume, LabelVolume, Volume};

use crate::{MeshError, TriMesh, TriangleLocator};

/// What a shell voxel holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShellFill {
    /// 1 where the centre's distance d ≤ t/2, else 0.
    Binary,
    /// The fraction of the voxel inside the shell, by a box filter along the distance
    /// direction: the overlap of the shell's extent [−t/2, t/2] with a segment of length w
    /// centred at the centre's distance d, divided by w, where w is the voxel's width
    /// along the direction to the closest surface point (Σ_i |u·axis_i|·spacing_i).
    /// Exact for a plane normal to a grid axis; the volume sum ∫ = area·t holds for any
    /// plane (the lattice sum approximates that integral).
    PartialVolume,
}

/// The shell of `mesh` with thickness `thickness_mm` on `grid`, as 0/1 or fractions.
pub fn rasterise_shell(
    mesh: &TriMesh,
    thickness_mm: f64,
    grid: &Geometry,
    fill: ShellFill,
) -> Result<GrayVolume, MeshError> {
    check_thickness(thickness_mm)?;
    let half = thickness_mm / 2.0;
    let sampler = VoxelSampler::new(grid);
    let reach = match fill {
        ShellFill::Binary => half,
        ShellFill::PartialVolume => half + 0.5 * grid.spacing.sum(),
    };
    let locator = TriangleLocator::new(mesh, reach)?;
    let data = rasterise_with(mesh, grid, reach, |p| match locator.nearest(p, reach) {
        None => 0.0f32,
        Some((t, d, q)) => match fill {
            ShellFill::Binary => (d <= half) as u8 as f32,
            ShellFill::PartialVolume => {
                let w = sampler.width_along(&direction_to_surface(&locator, t, p, &q, d));
                box_overlap(d, half, w) as f32
            }
        },
    });
    Ok(Volume::from_vec(grid.clone(), data)?)
}

/// Labels of the shell: each voxel whose centre lies within t/2 of the mesh gets the
/// leaflet id of its nearest triangle (ties: lowest triangle index); others 0.
pub fn rasterise_shell_labels(mesh: &TriMesh, thickness_mm: f64, grid: &Geometry) -> Result<LabelVolume, MeshError> {
    check_thickness(thickness_mm)?;
    let half = thickness_mm / 2.0;
    let locator = TriangleLocator::new(mesh, half)?;
    let data =
        rasterise_with(mesh, grid, half, |p| locator.nearest(p, half).map_or(0u16, |(t, _, _)| locator.leaflet(t)));
    Ok(Volume::from_vec(grid.clone(), data)?)
}

fn check_thickness(t: f64) -> Result<(), MeshError> {
    if t.is_finite() && t > 0.0 {
        Ok(())
    } else {
        Err(MeshError::Invalid(format!("shell thickness is {t} mm, expected a finite positive value")))
    }
}

/// Unit direction from the closest surface point to `p`; the triangle normal when `p`
/// lies on the surface.
fn direction_to_surface(loc: &TriangleLocator, t: usize, p: &Point3<f64>, q: &Point3<f64>, d: f64) -> Vector3<f64> {
    if d > 1e-12 {
        return (p - q) / d;
    }
    let [a, b, c] = loc.corners(t);
    (b - a).cross(&(c - a)).try_normalize(0.0).unwrap_or_else(Vector3::z)
}

/// |[−half, half] ∩ [d − w/2, d + w/2]| / w.
fn box_overlap(d: f64, half: f64, w: f64) -> f64 {
    let overlap = (half.min(d + 0.5 * w) - (-half).max(d - 0.5 * w)).max(0.0);
    (overlap / w).min(1.0)
}

/// Voxel → world without re-forming the linear map per voxel.
struct VoxelSampler {
    origin: Vector3<f64>,
    linear: Matrix3<f64>,
    axes: Matrix3<f64>,
    spacing: Vector3<f64>,
}

impl VoxelSampler {
    fn new(grid: &Geometry) -> Self {
        VoxelSampler { origin: grid.origin, linear: grid.linear(), axes: grid.direction, spacing: grid.spacing }
    }

    #[inline]
    fn world(&self, i: usize, j: usize, k: usize) -> Point3<f64> {
        Point3::from(self.origin + self.linear * Vector3::new(i as f64, j as f64, k as f64))
    }

    /// Width of a voxel along unit direction `u`.
    fn width_along(&self, u: &Vector3<f64>) -> f64 {
        (0..3).map(|a| u.dot(&self.axes.column(a)).abs() * self.spacing[a]).sum()
    }
}

/// Evaluates `value` at every voxel centre within `reach` of the mesh's bounding box
/// (zero elsewhere), one z-slice per task.
fn rasterise_with<T, F>(mesh: &TriMesh, grid: &Geometry, reach: f64, value: F) -> Vec<T>
where
    T: Copy + Default + Send,
    F: Fn(&Point3<f64>) -> T + Sync,
{
    let [nx, ny, _] = grid.dims;
    let mut data = vec![T::default(); grid.len()];
    let Some(range) = voxel_range(mesh, grid, reach) else {
        return data;
    };
    let sampler = VoxelSampler::new(grid);
    data.par_chunks_mut(nx * ny).enumerate().for_each(|(k, slice)| {
        if k < range[2][0] || k > range[2][1] {
            return;
        }
        for j in range[1][0]..=range[1][1] {
            for i in range[0][0]..=range[0][1] {
                slice[i + nx * j] = value(&sampler.world(i, j, k));
            }
        }
    });
    data
}

/// Inclusive voxel index ranges covering the mesh's bounding box grown by `reach`.
fn voxel_range(mesh: &TriMesh, grid: &Geometry, reach: f64) -> Option<[[usize; 2]; 3]> {
    let (lo, hi) = mesh.bounding_box()?;
    let pad = Vector3::repeat(reach);
    let (lo, hi) = (lo - pad, hi + pad);
    let mut vlo = Vector3::repeat(f64::INFINITY);
    let mut vhi = Vector3::repeat(f64::NEG_INFINITY);
    for c in 0..8 {
        let corner = Point3::new(
            if c & 1 == 0 { lo.x } else { hi.x },
            if c & 2 == 0 { lo.y } else { hi.y },
            if c & 4 == 0 { lo.z } else { hi.z },
        );
        let v = grid.world_to_voxel(&corner).coords;
        vlo = vlo.inf(&v);
        vhi = vhi.sup(&v);
    }
    let mut range = [[0usize; 2]; 3];
    for a in 0..3 {
        let top = (grid.dims[a] - 1) as f64;
        let (l, h) = (vlo[a].floor(), vhi[a].ceil());
        if h < 0.0 || l > top {
            return None;
        }
        range[a] = [l.max(0.0) as usize, h.min(top) as usize];
    }
    Some(range)
}

#[cfg(test)]
#[path = "rasterise_tests.rs"]
mod tests;
