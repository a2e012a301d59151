//! Reslicing a moving image onto any reference grid through a chain (Greedy `-rf -rm -r`).
//!
//! Each reference voxel centre x is mapped to ψ(x) = chain(x) in moving space and the
//! moving image is sampled there: trilinear for intensities, nearest neighbour or label
//! interpolation for labels.
//!
//! Trilinear sampling treats the moving image as padded with the background value
//! outside its grid, as Greedy's `FastLinearInterpolator` does: within one voxel outside
//! the voxel-centre hull the value blends from the border voxels to the background, and
//! beyond that it is the background. Measured against Greedy 1.4.0.3 this matches its
//! reslicing to float precision everywhere (not only inside the hull).

use nalgebra::Point3;
use rayon::prelude::*;
use vt_volume::{gaussian_smooth, Geometry, GrayVolume, LabelVolume, Sigma, Volume};

use crate::chain::Chain;
use crate::types::voxel_centre;

/// Continuous voxel coordinates in `moving` of every reference voxel's image under the chain.
fn mapped_voxels(chain: &Chain, reference: &Geometry, moving: &Geometry) -> Vec<Point3<f64>> {
    (0..reference.len())
        .into_par_iter()
        .map(|n| moving.world_to_voxel(&chain.apply(&voxel_centre(reference, n))))
        .collect()
}

/// Lower corner and fraction along one axis for background-padded trilinear sampling,
/// or None when the point is a full voxel or more outside the grid.
#[inline]
fn padded_cell(x: f64, dim: usize) -> Option<(isize, f64)> {
    if !(x > -1.0 && x < dim as f64) {
        return None;
    }
    let i0 = x.floor();
    Some((i0 as isize, x - i0))
}

/// Trilinear interpolation at continuous voxel coordinates of an image padded with `pad`.
pub(crate) fn sample_padded(volume: &GrayVolume, p: &Point3<f64>, pad: f32) -> f32 {
    let dims = volume.dims();
    let (Some((i, fx)), Some((j, fy)), Some((k, fz))) =
        (padded_cell(p.x, dims[0]), padded_cell(p.y, dims[1]), padded_cell(p.z, dims[2]))
    else {
        return pad;
    };
    let valid = |q: isize, axis: usize| q >= 0 && (q as usize) < dims[axis];
    let at = |a: isize, b: isize, c: isize| -> f64 {
        if valid(a, 0) && valid(b, 1) && valid(c, 2) {
            *volume.get(a as usize, b as usize, c as usize) as f64
        } else {
            pad as f64
        }
    };
    let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
    let y0 = lerp(lerp(at(i, j, k), at(i + 1, j, k), fx), lerp(at(i, j + 1, k), at(i + 1, j + 1, k), fx), fy);
    let y1 = lerp(
        lerp(at(i, j, k + 1), at(i + 1, j, k + 1), fx),
        lerp(at(i, j + 1, k + 1), at(i + 1, j + 1, k + 1), fx),
        fy,
    );
    lerp(y0, y1, fz) as f32
}

/// Trilinear reslicing of a grayscale image: out(x) = moving(chain(x)), the moving image
/// padded with `background` outside its grid.
pub fn reslice_linear(moving: &GrayVolume, chain: &Chain, reference: &Geometry, background: f32) -> GrayVolume {
    let g = moving.geometry();
    let data = (0..reference.len())
        .into_par_iter()
        .map(|n| sample_padded(moving, &g.world_to_voxel(&chain.apply(&voxel_centre(reference, n))), background))
        .collect();
    Volume::from_vec(reference.clone(), data).unwrap_or_else(|_| Volume::filled(reference.clone(), background))
}

/// Nearest-neighbour reslicing (labels, masks), `background` outside.
pub fn reslice_nearest<T: Copy + Send + Sync>(
    moving: &Volume<T>,
    chain: &Chain,
    reference: &Geometry,
    background: T,
) -> Volume<T> {
    let g = moving.geometry();
    let data = (0..reference.len())
        .into_par_iter()
        .map(|n| moving.sample_nearest_voxel(&g.world_to_voxel(&chain.apply(&voxel_centre(reference, n))), background))
        .collect();
    Volume::from_vec(reference.clone(), data).unwrap_or_else(|_| Volume::filled(reference.clone(), background))
}

/// Label interpolation (Greedy `-ri LABEL σ`): for every label value present (0 included),
/// its 0/1 indicator is Gaussian-smoothed with `sigma` (`Sigma::Voxels` = Greedy's `vox`,
/// `Sigma::Mm` = `mm`), resampled trilinearly through the chain, and each output voxel
/// takes the label with the largest smoothed value; ties go to the lowest label.
/// The indicators are sampled like [`reslice_linear`], padded with 1 for the background
/// label and 0 for the others, so the result outside the moving image is 0.
/// Smoother boundaries than nearest neighbour and no label is lost to a sampling gap;
/// cost ∝ number of labels × image size.
pub fn reslice_labels(moving: &LabelVolume, chain: &Chain, reference: &Geometry, sigma: Sigma) -> LabelVolume {
    let coords = mapped_voxels(chain, reference, moving.geometry());
    let mut labels = vec![0u16];
    labels.extend(moving.labels());
    let mut best_value = vec![f32::NEG_INFINITY; reference.len()];
    let mut best_label = vec![0u16; reference.len()];
    for &label in &labels {
        let indicator: GrayVolume = moving.map(|&v| (v == label) as u8 as f32);
        let smooth = gaussian_smooth(&indicator, sigma);
        let outside = if label == 0 { 1.0 } else { 0.0 };
        best_value.par_iter_mut().zip(best_label.par_iter_mut()).zip(coords.par_iter()).for_each(|((bv, bl), p)| {
            let v = sample_padded(&smooth, p, outside);
            // Strictly greater: labels come in increasing order, so ties keep the lowest.
            if v > *bv {
                *bv = v;
                *bl = label;
            }
        });
    }
    Volume::from_vec(reference.clone(), best_label).unwrap_or_else(|_| Volume::filled(reference.clone(), 0))
}
