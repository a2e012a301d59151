//! Surface distances and Dice on shapes with known answers.

use approx::assert_relative_eq;
use vt_metrics::{agreement_of_masks, dice, surface_distances};
use vt_volume::{BinaryVolume, Geometry, Volume};

/// A mask on `dims` × `spacing` (origin 0) with `inside(x, y, z)` in mm at voxel centres.
fn mask(dims: [usize; 3], spacing: [f64; 3], inside: impl Fn(f64, f64, f64) -> bool) -> BinaryVolume {
    let g = Geometry::new(dims, spacing, [0.0; 3]).unwrap();
    let mut data = Vec::with_capacity(g.len());
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let (x, y, z) = (i as f64 * spacing[0], j as f64 * spacing[1], k as f64 * spacing[2]);
                data.push(u8::from(inside(x, y, z)));
            }
        }
    }
    Volume::from_vec(g, data).unwrap()
}

fn ball(dims: [usize; 3], spacing: f64, centre: [f64; 3], radius: f64) -> BinaryVolume {
    mask(dims, [spacing; 3], |x, y, z| {
        let d2 = (x - centre[0]).powi(2) + (y - centre[1]).powi(2) + (z - centre[2]).powi(2);
        d2 <= radius * radius
    })
}

/// Boxes of voxels `[lo, hi]` (inclusive indices) on a unit grid.
fn voxel_box(dims: [usize; 3], spacing: [f64; 3], lo: [usize; 3], hi: [usize; 3]) -> BinaryVolume {
    let g = Geometry::new(dims, spacing, [0.0; 3]).unwrap();
    let mut v = Volume::filled(g, 0u8);
    for k in lo[2]..=hi[2] {
        for j in lo[1]..=hi[1] {
            for i in lo[0]..=hi[0] {
                *v.get_mut(i, j, k) = 1;
            }
        }
    }
    v
}

#[test]
fn concentric_spheres_are_two_mm_apart() {
    // Radii 10 and 12 mm at 0.5 mm; the centre is off the voxel lattice. The surfaces are
    // 2 mm apart, but the package's definition samples each surface at the voxel corners
    // whose 2×2×2 neighbourhood straddles it: a band about ±¼·|n|₁ voxel thick around each
    // sphere. The nearest corner of the other band is therefore closer than 2 mm, and the
    // package's MSD is 1.7486 mm here (reference values below were computed with
    // surface-distance itself; we match them to 1e-9).
    let dims = [56, 56, 56];
    let centre = [13.6, 13.85, 14.1];
    let inner = ball(dims, 0.5, centre, 10.0);
    let outer = ball(dims, 0.5, centre, 12.0);
    let a = agreement_of_masks(&inner, &outer).unwrap();
    eprintln!("spheres: {a:?}");
    assert_relative_eq!(a.mean_a_to_b_mm, 1.7347039829305804, epsilon = 1e-9);
    assert_relative_eq!(a.mean_b_to_a_mm, 1.762487205808944, epsilon = 1e-9);
    assert_relative_eq!(a.msd_mm, 1.7485955943697622, epsilon = 1e-9);
    assert_relative_eq!(a.hd95_mm, 2.0615528128088303, epsilon = 1e-12);
    assert_relative_eq!(a.hd_mm, 2.1213203435596424, epsilon = 1e-12);
    assert_eq!((a.voxels_a, a.voxels_b), (33517, 57904));
    // Within the corner-band bias of the true 2 mm: 2 − ¼·0.5·|n|₁ with |n|₁ ∈ [1, √3].
    assert!(a.msd_mm > 2.0 - 0.25 * 0.5 * 3f64.sqrt() - 0.05 && a.msd_mm < 2.0, "msd {}", a.msd_mm);
    assert!((a.hd95_mm - 2.0).abs() < 0.1, "hd95 {}", a.hd95_mm);
    // Dice of nested balls: 2 V_inner / (V_inner + V_outer) = 2·1000 / (1000 + 1728).
    assert!((a.dice - 2000.0 / 2728.0).abs() < 0.01, "dice {}", a.dice);
    // The surfel areas estimate the sphere areas 4π r² (marching cubes on a lattice: within 10 %).
    let d = surface_distances(&inner, &outer).unwrap();
    let area_ratio = d.surface_area_a_mm2() / (4.0 * std::f64::consts::PI * 100.0);
    eprintln!("inner area ratio {area_ratio}");
    assert!((area_ratio - 1.0).abs() < 0.1, "inner area ratio {area_ratio}");
}

#[test]
fn parallel_slabs_have_the_closed_form_distances() {
    // Slabs 1.2 mm thick, offset 1 mm along z: A = [z0, z0+1.2], B = [z0+1, z0+2.2].
    // Face distances: A's faces are 1.0 and 0.2 from B's surface, and B's are 0.2 and 1.0
    // from A's, so both directed means and the MSD are 0.6 mm (HD95 = HD = 1.0) on infinite
    // slabs. 0.2 mm z spacing samples both exactly; a 2 mm lateral spacing over 100 voxels
    // makes the side walls (where the package closes the slabs at the volume edge) small.
    let dims = [100, 100, 20];
    let spacing = [2.0, 2.0, 0.2];
    let a = voxel_box(dims, spacing, [0, 0, 3], [99, 99, 8]);
    let b = voxel_box(dims, spacing, [0, 0, 8], [99, 99, 13]);
    let d = surface_distances(&a, &b).unwrap();
    let agreement = agreement_of_masks(&a, &b).unwrap();
    eprintln!("slabs: {agreement:?}");
    assert!((agreement.msd_mm - 0.6).abs() < 0.01, "msd {}", agreement.msd_mm);
    // surface-distance itself gives 0.5960505065133148 (the side walls pull it below 0.6).
    assert_relative_eq!(agreement.msd_mm, 0.5960505065133148, epsilon = 1e-9);
    assert_relative_eq!(agreement.hd95_mm, 1.0, epsilon = 1e-9);
    // The face surfels (area 2 × 2 mm² each) sit exactly at 0.2 or 1.0 mm, half of the area each.
    for surfels in [d.a_to_b(), d.b_to_a()] {
        let face: Vec<_> = surfels.iter().filter(|s| (s.area_mm2 - 4.0).abs() < 1e-12).collect();
        let near = face.iter().filter(|s| (s.distance_mm - 0.2).abs() < 1e-9).count();
        let far = face.iter().filter(|s| (s.distance_mm - 1.0).abs() < 1e-9).count();
        assert_eq!(near + far, face.len());
        assert_eq!(near, far);
        assert_eq!(near, 99 * 99);
    }
    // Dice: one voxel layer (0.2 mm) in common out of 6 + 6.
    assert_relative_eq!(agreement.dice, 2.0 / 12.0, epsilon = 1e-15);
}

#[test]
fn identical_masks_agree_perfectly() {
    let dims = [30, 28, 26];
    let spacing = [0.4, 0.5, 0.6];
    let shape = mask(dims, spacing, |x, y, z| {
        ((x - 6.0).powi(2) + (y - 7.0).powi(2) + (z - 7.0).powi(2) < 16.0) || (x > 7.0 && x < 10.0 && y < 9.0)
    });
    let a = agreement_of_masks(&shape, &shape).unwrap();
    assert_eq!(a.msd_mm, 0.0);
    assert_eq!(a.hd95_mm, 0.0);
    assert_eq!(a.hd_mm, 0.0);
    assert_eq!(a.dice, 1.0);
}

#[test]
fn one_voxel_shift_along_anisotropic_z_is_half_a_millimetre() {
    // Spacing (0.4, 0.4, 0.5): a box moved by one voxel along z. The shifted caps are 0.5 mm
    // away; side walls coincide (0); corners of a cap one lateral step from the other box's
    // wall are 0.4 mm away. So every distance is 0, 0.4 or 0.5 mm, and HD = HD95 = 0.5 mm.
    let dims = [20, 20, 20];
    let spacing = [0.4, 0.4, 0.5];
    let a = voxel_box(dims, spacing, [4, 4, 4], [13, 13, 13]);
    let b = voxel_box(dims, spacing, [4, 4, 5], [13, 13, 14]);
    let d = surface_distances(&a, &b).unwrap();
    for s in d.a_to_b().iter().chain(d.b_to_a()) {
        let allowed = [0.0, 0.4, 0.5].iter().any(|v| (s.distance_mm - v).abs() < 1e-12);
        assert!(allowed, "distance {}", s.distance_mm);
    }
    assert_relative_eq!(d.hausdorff_mm(), 0.5, epsilon = 1e-12);
    assert_relative_eq!(d.robust_hausdorff_mm(95.0).unwrap(), 0.5, epsilon = 1e-12);
    // The shift is a mirror symmetry of the pair, so both directions agree exactly.
    assert_relative_eq!(d.mean_a_to_b_mm(), d.mean_b_to_a_mm(), epsilon = 1e-12);
    // surface-distance itself: both directed means 0.1408014399601115.
    assert_relative_eq!(d.mean_a_to_b_mm(), 0.1408014399601115, epsilon = 1e-9);
    // Each whole cap (10 × 10 voxels = 16 mm² projected) lies at 0.5 mm from the other box.
    let area_at_half: f64 = d.a_to_b().iter().filter(|s| s.distance_mm == 0.5).map(|s| s.area_mm2).sum();
    assert!(area_at_half > 16.0 - 1e-9, "area at 0.5 mm: {area_at_half}");
    // Dice: 9 of 10 layers shared.
    assert_relative_eq!(dice(&a, &b).unwrap(), 0.9, epsilon = 1e-15);
}

#[test]
fn dice_of_overlapping_boxes_is_exact() {
    // 8³ boxes overlapping in a 5³ box: Dice = 2·125 / (512 + 512).
    let dims = [16, 16, 16];
    let a = voxel_box(dims, [0.3, 0.5, 0.7], [2, 2, 2], [9, 9, 9]);
    let b = voxel_box(dims, [0.3, 0.5, 0.7], [5, 5, 5], [12, 12, 12]);
    assert_eq!(dice(&a, &b).unwrap(), 250.0 / 1024.0);
    let agreement = agreement_of_masks(&a, &b).unwrap();
    assert_eq!((agreement.voxels_a, agreement.voxels_b, agreement.voxels_both), (512, 512, 125));
}

#[test]
fn percentile_follows_the_area_weighted_cumulative_rule() {
    // A small cube inside a big one: every surfel of each has a known distance band;
    // the 0th percentile is the smallest distance and the 100th the largest.
    let dims = [24, 24, 24];
    let big = voxel_box(dims, [1.0; 3], [2, 2, 2], [21, 21, 21]);
    let small = voxel_box(dims, [1.0; 3], [10, 10, 10], [13, 13, 13]);
    let d = surface_distances(&small, &big).unwrap();
    let min_a = d.a_to_b()[0].distance_mm;
    let min_b = d.b_to_a()[0].distance_mm;
    assert_eq!(d.robust_hausdorff_mm(0.0).unwrap(), min_a.max(min_b));
    assert_eq!(d.robust_hausdorff_mm(100.0).unwrap(), d.hausdorff_mm());
    // The small cube's faces are 8 voxels from the big cube's faces.
    assert_relative_eq!(min_a, 8.0, epsilon = 1e-12);
    assert!(d.robust_hausdorff_mm(101.0).is_err());
}
