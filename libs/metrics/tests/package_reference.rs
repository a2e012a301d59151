//! Cases with results published by DeepMind's surface-distance (its own test suite,
//! `surface_distance_test.py`), and one irregular anisotropic case evaluated with that
//! package (numpy/scipy) when this test was written.

use approx::assert_relative_eq;
use vt_metrics::{agreement_of_masks, surface_distances};
use vt_volume::{BinaryVolume, Geometry, Volume};

mod common;
use common::blob;

fn empty(dims: [usize; 3], spacing: [f64; 3]) -> BinaryVolume {
    Volume::filled(Geometry::new(dims, spacing, [0.0; 3]).unwrap(), 0u8)
}

#[test]
fn two_single_voxels_two_mm_apart() {
    // Package test `test_on_2_pixels_2mm_away` (3D): voxels [50,60,70] and [50,60,72] at
    // spacing (3, 2, 1) → average distances (1.5, 1.5), HD = HD95 = 2. The result does not
    // depend on the grid size, so a smaller grid holds the same voxels.
    let mut a = empty([64, 64, 80], [3.0, 2.0, 1.0]);
    let mut b = a.clone();
    *a.get_mut(50, 60, 70) = 1;
    *b.get_mut(50, 60, 72) = 1;
    let r = agreement_of_masks(&a, &b).unwrap();
    assert_relative_eq!(r.mean_a_to_b_mm, 1.5, epsilon = 1e-12);
    assert_relative_eq!(r.mean_b_to_a_mm, 1.5, epsilon = 1e-12);
    assert_relative_eq!(r.hd_mm, 2.0, epsilon = 1e-12);
    assert_relative_eq!(r.hd95_mm, 2.0, epsilon = 1e-12);
    assert_eq!(r.dice, 0.0);
}

#[test]
fn two_half_volumes_shifted_by_one_voxel() {
    // Package test `test_two_cubes_shifted_by_one_pixel`: gt[0:50, :, :], pred[0:51, :, :]
    // on 100³ at spacing (2, 1, 1) → averages (0.322, 0.339) to 3 places, HD = HD95 = 2,
    // Dice 0.990. Full-precision package values: 0.32244707267666795, 0.3393962930605405.
    let mut a = empty([100, 100, 100], [2.0, 1.0, 1.0]);
    let mut b = a.clone();
    for k in 0..100 {
        for j in 0..100 {
            for i in 0..51 {
                if i < 50 {
                    *a.get_mut(i, j, k) = 1;
                }
                *b.get_mut(i, j, k) = 1;
            }
        }
    }
    let r = agreement_of_masks(&a, &b).unwrap();
    assert_relative_eq!(r.mean_a_to_b_mm, 0.32244707267666795, epsilon = 1e-9);
    assert_relative_eq!(r.mean_b_to_a_mm, 0.3393962930605405, epsilon = 1e-9);
    assert_relative_eq!(r.hd_mm, 2.0, epsilon = 1e-12);
    assert_relative_eq!(r.hd95_mm, 2.0, epsilon = 1e-12);
    assert_relative_eq!(r.dice, 0.9900990099009901, epsilon = 1e-15);
}

#[test]
fn irregular_anisotropic_blobs_match_the_package() {
    let dims = [40, 36, 32];
    let spacing = [0.4, 0.4, 0.5];
    let a = blob(dims, spacing, [8.0, 7.0, 8.0], [5.0, 5.5, 6.0]);
    let b = blob(dims, spacing, [8.5, 7.2, 7.6], [5.3, 5.0, 6.2]);
    let r = agreement_of_masks(&a, &b).unwrap();
    assert_eq!((r.voxels_a, r.voxels_b), (8677, 8618));
    assert_relative_eq!(r.mean_a_to_b_mm, 0.24877127277000896, epsilon = 1e-9);
    assert_relative_eq!(r.mean_b_to_a_mm, 0.25251339537536277, epsilon = 1e-9);
    assert_relative_eq!(r.hd95_mm, 0.8, epsilon = 1e-12);
    assert_relative_eq!(r.hd_mm, 1.5, epsilon = 1e-12);
    assert_relative_eq!(r.dice, 0.8905464006938422, epsilon = 1e-12);
    assert!(surface_distances(&a, &b).unwrap().a_to_b().len() > 1000);
}
