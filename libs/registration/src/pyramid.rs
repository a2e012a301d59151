//! The multi-resolution pyramid with Greedy's semantics (GREEDY_NOTES §1.4).
//!
//! With L levels the factors are 2^(L-1), …, 2, 1 (level 0 coarsest). Every level is
//! computed directly from the full-resolution image: Gaussian pre-smoothing with
//! σ = 0.5 × factor voxels, then trilinear resampling onto a grid of `ceil(n/f)` voxels
//! whose voxel-edge bounding box equals the full grid's exactly (spacing `s·n/ceil(n/f)`).

use nalgebra::Vector3;
use vt_volume::{gaussian_smooth, resample_linear, Geometry, GrayVolume, Sigma};

use crate::RegistrationError;

/// Downsampling factors of `levels` levels, coarsest first: 2^(levels-1), …, 1.
pub fn pyramid_factors(levels: usize) -> Vec<usize> {
    (0..levels).rev().map(|l| 1usize << l).collect()
}

/// The factor actually used on one axis: reduced so that no axis gets fewer voxels than 1.
fn axis_factor(factor: usize, n: usize) -> usize {
    factor.min(n).max(1)
}

/// The grid of a pyramid level with downsampling `factor` (Greedy's
/// `create_reference_space_for_downsample`): same voxel-edge box, `ceil(n/f)` voxels.
pub fn level_geometry(full: &Geometry, factor: usize) -> Result<Geometry, RegistrationError> {
    let mut dims = [0usize; 3];
    let mut spacing = [0.0; 3];
    let mut centre0 = Vector3::zeros();
    for a in 0..3 {
        let n = full.dims[a];
        let f = axis_factor(factor, n);
        let m = n.div_ceil(f);
        let ratio = n as f64 / m as f64;
        dims[a] = m;
        spacing[a] = full.spacing[a] * ratio;
        // New voxel 0 is centred ratio/2 old voxels after the old first voxel edge (-0.5).
        centre0[a] = -0.5 + 0.5 * ratio;
    }
    let origin = full.origin + full.linear() * centre0;
    Geometry::with_direction(dims, spacing, [origin.x, origin.y, origin.z], full.direction)
        .map_err(RegistrationError::from)
}

/// One level of the pyramid of `image`: smoothed with σ = 0.5·factor voxels (of the full
/// grid) and resampled trilinearly. Factor 1 returns the image unchanged.
pub fn downsample(image: &GrayVolume, factor: usize) -> Result<GrayVolume, RegistrationError> {
    if factor <= 1 {
        return Ok(image.clone());
    }
    let g = image.geometry();
    let sigma = [0, 1, 2].map(|a| 0.5 * axis_factor(factor, g.dims[a]) as f64);
    let smooth = gaussian_smooth(image, Sigma::Voxels(sigma));
    let target = level_geometry(g, factor)?;
    Ok(resample_linear(&smooth, &target, 0.0))
}

/// A mask level: downsampled like an image, then thresholded at 0.5 (values 0 or 1).
pub fn downsample_mask(mask: &GrayVolume, factor: usize) -> Result<GrayVolume, RegistrationError> {
    let d = downsample(mask, factor)?;
    Ok(d.map(|&v| if v >= 0.5 { 1.0 } else { 0.0 }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Point3, Rotation3};

    #[test]
    fn factors_are_powers_of_two_coarsest_first() {
        assert_eq!(pyramid_factors(3), vec![4, 2, 1]);
        assert_eq!(pyramid_factors(1), vec![1]);
    }

    #[test]
    fn level_grid_keeps_the_voxel_edge_box() {
        let dir = *Rotation3::from_euler_angles(0.3, -0.2, 0.5).matrix();
        let full = Geometry::with_direction([33, 20, 3], [0.7, 1.1, 2.0], [4.0, -3.0, 9.0], dir).unwrap();
        let g = level_geometry(&full, 4).unwrap();
        // ceil(33/4) = 9, ceil(20/4) = 5, axis of 3 voxels: factor reduced to 3 → 1 voxel.
        assert_eq!(g.dims, [9, 5, 1]);
        assert!((g.spacing.x - 0.7 * 33.0 / 9.0).abs() < 1e-12);
        assert!((g.spacing.z - 6.0).abs() < 1e-12);
        // The first and last voxel edges coincide in world space.
        for corner in [[-0.5, -0.5, -0.5], [8.5, 4.5, 0.5]] {
            let c = Point3::from(corner);
            let full_c =
                Point3::new((c.x + 0.5) * 33.0 / 9.0 - 0.5, (c.y + 0.5) * 20.0 / 5.0 - 0.5, (c.z + 0.5) * 3.0 - 0.5);
            let d = (g.voxel_to_world(&c) - full.voxel_to_world(&full_c)).norm();
            assert!(d < 1e-9, "corner {corner:?} off by {d}");
        }
        let last_edge = full.voxel_to_world(&Point3::new(32.5, 19.5, 2.5));
        assert!((g.voxel_to_world(&Point3::new(8.5, 4.5, 0.5)) - last_edge).norm() < 1e-9);
    }

    #[test]
    fn downsampling_keeps_a_linear_ramp_and_a_constant() {
        let full = Geometry::new([32, 24, 16], [1.0, 0.5, 2.0], [0.0; 3]).unwrap();
        let data: Vec<f32> = (0..full.len())
            .map(|n| {
                let p =
                    full.voxel_to_world(&Point3::new((n % 32) as f64, ((n / 32) % 24) as f64, (n / (32 * 24)) as f64));
                (2.0 * p.x - p.y + 0.5 * p.z) as f32
            })
            .collect();
        let ramp = GrayVolume::from_vec(full, data).unwrap();
        let low = downsample(&ramp, 2).unwrap();
        let g = low.geometry().clone();
        assert_eq!(g.dims, [16, 12, 8]);
        // Away from the replicated border the smoothed, resampled ramp is the ramp itself.
        let p = g.voxel_to_world(&Point3::new(8.0, 6.0, 4.0));
        let expect = 2.0 * p.x - p.y + 0.5 * p.z;
        assert!((*low.get(8, 6, 4) as f64 - expect).abs() < 1e-4, "{} vs {expect}", low.get(8, 6, 4));
        let c = GrayVolume::filled(Geometry::new([9, 9, 9], [1.0; 3], [0.0; 3]).unwrap(), 3.0);
        let cl = downsample(&c, 4).unwrap();
        assert_eq!(cl.geometry().dims, [3, 3, 3]);
        assert!(cl.data().iter().all(|v| (v - 3.0).abs() < 1e-6));
    }
}
