//! Sampling volumes at continuous positions: trilinear for intensities,
//! nearest neighbour for anything (labels are never interpolated otherwise).
//!
//! A position is inside when its voxel coordinates lie within
//! [0, dim − 1] on every axis (the hull of the voxel centres, with 1e-6 voxel
//! slack for rounding); elsewhere the given background value is returned.

use nalgebra::Point3;

use crate::{GrayVolume, Volume};

/// Slack (in voxels) that keeps points on the outer voxel centres inside.
const EDGE_SLACK: f64 = 1e-6;

/// Lower corner index and fraction along one axis, or None outside.
#[inline]
fn axis_cell(x: f64, dim: usize) -> Option<(usize, f64)> {
    let last = (dim - 1) as f64;
    if !(x >= -EDGE_SLACK && x <= last + EDGE_SLACK) {
        return None;
    }
    let x = x.clamp(0.0, last);
    if dim == 1 {
        return Some((0, 0.0));
    }
    let i0 = (x.floor() as usize).min(dim - 2);
    Some((i0, x - i0 as f64))
}

impl<T: Copy> Volume<T> {
    /// Value of the voxel nearest to continuous voxel coordinates `p`
    /// (halves round away from zero), or `background` outside.
    pub fn sample_nearest_voxel(&self, p: &Point3<f64>, background: T) -> T {
        let dims = self.dims();
        let mut ijk = [0usize; 3];
        for axis in 0..3 {
            let r = p[axis].round();
            if !(r >= 0.0 && r <= (dims[axis] - 1) as f64) {
                return background;
            }
            ijk[axis] = r as usize;
        }
        *self.get(ijk[0], ijk[1], ijk[2])
    }

    /// Nearest-neighbour value at a world point (RAS mm).
    pub fn sample_nearest(&self, world: &Point3<f64>, background: T) -> T {
        self.sample_nearest_voxel(&self.geometry().world_to_voxel(world), background)
    }
}

impl GrayVolume {
    /// Trilinear interpolation at continuous voxel coordinates, `background` outside.
    pub fn sample_linear_voxel(&self, p: &Point3<f64>, background: f32) -> f32 {
        let dims = self.dims();
        let (Some((i, fx)), Some((j, fy)), Some((k, fz))) =
            (axis_cell(p.x, dims[0]), axis_cell(p.y, dims[1]), axis_cell(p.z, dims[2]))
        else {
            return background;
        };
        let step = |axis: usize, at: usize| usize::from(dims[axis] > 1 && at + 1 < dims[axis]);
        let (di, dj, dk) = (step(0, i), step(1, j), step(2, k));
        let v = |a: usize, b: usize, c: usize| *self.get(i + a * di, j + b * dj, k + c * dk) as f64;
        let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
        let x00 = lerp(v(0, 0, 0), v(1, 0, 0), fx);
        let x10 = lerp(v(0, 1, 0), v(1, 1, 0), fx);
        let x01 = lerp(v(0, 0, 1), v(1, 0, 1), fx);
        let x11 = lerp(v(0, 1, 1), v(1, 1, 1), fx);
        lerp(lerp(x00, x10, fy), lerp(x01, x11, fy), fz) as f32
    }

    /// Trilinear interpolation at a world point (RAS mm).
    pub fn sample_linear(&self, world: &Point3<f64>, background: f32) -> f32 {
        self.sample_linear_voxel(&self.geometry().world_to_voxel(world), background)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Geometry;
    use nalgebra::Rotation3;

    /// A volume holding the affine function 2x − 3y + 0.5z + 7 of world position:
    /// trilinear interpolation reproduces it exactly inside.
    fn affine_volume() -> GrayVolume {
        let r = Rotation3::from_euler_angles(0.2, 0.4, -0.7).into_inner();
        let g = Geometry::with_direction([6, 5, 4], [0.5, 1.0, 1.5], [3.0, -2.0, 1.0], r).unwrap();
        let data = (0..g.len())
            .map(|n| {
                let w = g.index_to_world(n);
                (2.0 * w.x - 3.0 * w.y + 0.5 * w.z + 7.0) as f32
            })
            .collect();
        GrayVolume::from_vec(g, data).unwrap()
    }

    #[test]
    fn linear_reproduces_an_affine_function() {
        let v = affine_volume();
        for p in [[0.3, 0.7, 2.9], [5.0, 4.0, 3.0], [0.0, 0.0, 0.0], [2.5, 1.25, 0.125]] {
            let w = v.geometry().voxel_to_world(&Point3::from(p));
            let expect = 2.0 * w.x - 3.0 * w.y + 0.5 * w.z + 7.0;
            let got = v.sample_linear(&w, f32::NAN) as f64;
            assert!((got - expect).abs() < 1e-4, "{p:?}: {got} vs {expect}");
        }
        assert_eq!(v.sample_linear_voxel(&Point3::new(5.01, 1.0, 1.0), -1.0), -1.0);
        assert_eq!(v.sample_linear_voxel(&Point3::new(1.0, -0.01, 1.0), -1.0), -1.0);
        assert_eq!(v.sample_linear_voxel(&Point3::new(f64::NAN, 1.0, 1.0), -1.0), -1.0);
    }

    #[test]
    fn nearest_picks_the_closest_voxel() {
        let g = Geometry::new([3, 3, 3], [2.0, 1.0, 1.0], [10.0, 0.0, 0.0]).unwrap();
        let v = Volume::from_vec(g, (0..27u16).collect()).unwrap();
        assert_eq!(v.sample_nearest(&Point3::new(12.9, 1.4, 0.6), 999), 1 + 3 + 9);
        assert_eq!(v.sample_nearest(&Point3::new(14.9, 0.0, 0.0), 999), 2);
        assert_eq!(v.sample_nearest(&Point3::new(15.01, 0.0, 0.0), 999), 999);
        assert_eq!(v.sample_nearest_voxel(&Point3::new(-0.6, 0.0, 0.0), 999), 999);
    }

    #[test]
    fn flat_axis_samples_its_only_slice() {
        let g = Geometry::new([2, 2, 1], [1.0; 3], [0.0; 3]).unwrap();
        let v = GrayVolume::from_vec(g, vec![0.0, 1.0, 2.0, 3.0]).unwrap();
        assert_eq!(v.sample_linear_voxel(&Point3::new(0.5, 0.5, 0.0), -1.0), 1.5);
        assert_eq!(v.sample_linear_voxel(&Point3::new(0.5, 0.5, 0.5), -1.0), -1.0);
    }
}
