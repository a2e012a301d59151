//! Resampling a volume onto another grid (e.g. a segmentation onto its image,
//! a moving image onto the fixed grid).

use nalgebra::{Matrix3, Point3, Vector3};
use rayon::prelude::*;

use crate::{Geometry, GrayVolume, Volume};

/// Target voxel → source voxel coordinates, as a 3x3 matrix and offset.
fn target_to_source(src: &Geometry, target: &Geometry) -> (Matrix3<f64>, Vector3<f64>) {
    let inv_src = Matrix3::from_diagonal(&src.spacing.map(|s| 1.0 / s)) * src.direction.transpose();
    (inv_src * target.linear(), inv_src * (target.origin - src.origin))
}

/// Evaluates `sample(source voxel coordinates)` at every target voxel, one x-row per task.
fn resample_with<T: Copy + Send + Sync>(
    src: &Geometry,
    target: &Geometry,
    fill: T,
    sample: impl Fn(&Point3<f64>) -> T + Sync,
) -> Volume<T> {
    let (m, t) = target_to_source(src, target);
    let nx = target.dims[0];
    let mut data = vec![fill; target.len()];
    data.par_chunks_mut(nx).enumerate().for_each(|(row, out)| {
        let (j, k) = (row % target.dims[1], row / target.dims[1]);
        for (i, o) in out.iter_mut().enumerate() {
            let p = Point3::from(t + m * Vector3::new(i as f64, j as f64, k as f64));
            *o = sample(&p);
        }
    });
    Volume::from_sized(target.clone(), data)
}

/// Trilinear resampling of `src` onto `target`; `background` outside the source.
pub fn resample_linear(src: &GrayVolume, target: &Geometry, background: f32) -> GrayVolume {
    resample_with(src.geometry(), target, background, |p| src.sample_linear_voxel(p, background))
}

/// Nearest-neighbour resampling (labels, masks); `background` outside the source.
pub fn resample_nearest<T: Copy + Send + Sync>(src: &Volume<T>, target: &Geometry, background: T) -> Volume<T> {
    resample_with(src.geometry(), target, background, |p| src.sample_nearest_voxel(p, background))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::run_in_pools;
    use nalgebra::Rotation3;

    fn linear_field(g: &Geometry) -> GrayVolume {
        let data = (0..g.len())
            .map(|n| {
                let w = g.index_to_world(n);
                (w.x + 2.0 * w.y - w.z) as f32
            })
            .collect();
        GrayVolume::from_vec(g.clone(), data).unwrap()
    }

    #[test]
    fn linear_resampling_of_a_linear_field_is_exact_inside() {
        let src_g = Geometry::new([20, 18, 16], [1.0, 1.2, 0.8], [-10.0, -10.0, -6.0]).unwrap();
        let src = linear_field(&src_g);
        let r = Rotation3::from_euler_angles(0.1, -0.2, 0.3).into_inner();
        let target = Geometry::with_direction([12, 10, 9], [0.7, 0.9, 1.1], [-4.0, -3.0, -2.0], r).unwrap();
        let out = resample_linear(&src, &target, -1000.0);
        let mut inside = 0;
        for n in 0..target.len() {
            let w = target.index_to_world(n);
            let v = out.data()[n];
            if v != -1000.0 {
                inside += 1;
                assert!((v as f64 - (w.x + 2.0 * w.y - w.z)).abs() < 1e-4);
            } else {
                let s = src_g.world_to_voxel(&w);
                assert!((0..3).any(|a| s[a] < 0.0 || s[a] > (src_g.dims[a] - 1) as f64));
            }
        }
        assert!(inside > target.len() / 2, "{inside}");
    }

    #[test]
    fn nearest_resampling_to_a_shifted_grid_shifts_labels() {
        let g = Geometry::new([8, 8, 8], [1.0; 3], [0.0; 3]).unwrap();
        let labels = Volume::from_vec(g.clone(), (0..512u16).collect()).unwrap();
        // Target shifted by +2 voxels in x and a finer z grid.
        let target = Geometry::new([8, 8, 15], [1.0, 1.0, 0.5], [2.0, 0.0, 0.0]).unwrap();
        let out = resample_nearest(&labels, &target, 9999);
        assert_eq!(*out.get(0, 3, 4), *labels.get(2, 3, 2));
        assert_eq!(*out.get(6, 0, 0), 9999);
        let (a, b) = run_in_pools(|| resample_linear(&linear_field(&g), &target, 0.0));
        assert_eq!(
            a.data().iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            b.data().iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
}
