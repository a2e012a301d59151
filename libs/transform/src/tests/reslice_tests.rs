use nalgebra::{Point3, Vector3};
use vt_volume::{Geometry, GrayVolume, LabelVolume, Sigma, Volume};

use super::{oblique_grid, run_in_pools, smooth_u, test_affine};
use crate::{reslice_labels, reslice_linear, reslice_nearest, Affine, Chain, DisplacementField, Transform};

fn centre(g: &Geometry, n: usize) -> Point3<f64> {
    let [i, j, k] = g.ijk(n);
    g.voxel_to_world(&Point3::new(i as f64, j as f64, k as f64))
}

/// Label of four balls of radii 6, 5, 4 and 2 mm (labels 1, 2, 5, 7) at world point p.
fn balls(p: &Point3<f64>) -> u16 {
    let balls = [
        ([-6.0, -5.0, 0.0], 6.0, 1u16),
        ([6.0, 4.0, 2.0], 5.0, 2),
        ([-3.0, 8.0, -6.0], 4.0, 5),
        ([7.0, -7.0, -5.0], 2.0, 7),
    ];
    balls.iter().find(|(c, r, _)| (p - Point3::from(*c)).norm() <= *r).map_or(0, |b| b.2)
}

#[test]
fn linear_reslicing_through_a_chain_samples_the_mapped_point() {
    let mg = Geometry::new([40, 40, 40], [1.0; 3], [-20.0; 3]).unwrap();
    // A linear intensity function of world position: trilinear sampling reproduces it exactly.
    let f = |p: &Point3<f64>| 2.0 * p.x - p.y + 0.5 * p.z + 10.0;
    let moving = GrayVolume::from_vec(mg.clone(), (0..mg.len()).map(|n| f(&centre(&mg, n)) as f32).collect()).unwrap();
    let reference = oblique_grid([16, 15, 14]);
    let u = DisplacementField::from_fn(reference.clone(), |x| smooth_u(x, 2.0));
    let chain = Chain::new(vec![Transform::field(u), Transform::Affine(test_affine())]).unwrap();
    let out = reslice_linear(&moving, &chain, &reference, -1000.0);
    let mut worst = 0.0f64;
    for n in 0..reference.len() {
        let q = chain.apply(&centre(&reference, n));
        assert!(super::inside(&mg, &q, 0.0), "test grid must map inside");
        worst = worst.max((out.data()[n] as f64 - f(&q)).abs());
    }
    assert!(worst < 1e-4, "{worst}");
    // Outside the moving image: background.
    let far = Chain::new(vec![Transform::Affine(Affine::from_parts(
        &nalgebra::Matrix3::identity(),
        &Vector3::new(100.0, 0.0, 0.0),
    ))])
    .unwrap();
    assert!(reslice_linear(&moving, &far, &reference, -7.0).data().iter().all(|&v| v == -7.0));
}

#[test]
fn nearest_reslicing_by_whole_voxel_translation_shifts_labels() {
    let g = Geometry::new([8, 7, 6], [1.0, 2.0, 1.5], [0.0; 3]).unwrap();
    let labels = Volume::from_vec(g.clone(), (0..g.len() as u16).collect()).unwrap();
    let shift = Affine::from_parts(&nalgebra::Matrix3::identity(), &Vector3::new(2.0, 2.0, 0.0));
    let out = reslice_nearest(&labels, &Chain::new(vec![Transform::Affine(shift)]).unwrap(), &g, 9999);
    assert_eq!(*out.get(1, 3, 2), *labels.get(3, 4, 2));
    assert_eq!(*out.get(6, 0, 0), 9999);
}

#[test]
fn label_reslicing_through_identity_preserves_every_voxel() {
    // Random labels (isolated single voxels included) with Greedy's paper setting 0.2 vox.
    let g = oblique_grid([20, 18, 16]);
    let mut state = 12345u64;
    let data = (0..g.len())
        .map(|_| {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            [0u16, 1, 2, 3, 40][(state >> 33) as usize % 5]
        })
        .collect();
    let labels = LabelVolume::from_vec(g.clone(), data).unwrap();
    let out = reslice_labels(&labels, &Chain::identity(), &g, Sigma::Voxels([0.2; 3]));
    assert_eq!(out, labels);
}

#[test]
fn label_reslicing_through_a_smooth_warp_keeps_every_label_and_the_shapes() {
    let g = Geometry::new([36, 36, 36], [0.7; 3], [-12.25; 3]).unwrap();
    let labels = LabelVolume::from_vec(g.clone(), (0..g.len()).map(|n| balls(&centre(&g, n))).collect()).unwrap();
    let u = DisplacementField::from_fn(g.clone(), |x| smooth_u(x, 2.5));
    let chain = Chain::new(vec![Transform::field(u)]).unwrap();
    let out = reslice_labels(&labels, &chain, &g, Sigma::Voxels([0.2; 3]));
    // Truth: the analytic label at the mapped point.
    let truth: Vec<u16> = (0..g.len()).map(|n| balls(&chain.apply(&centre(&g, n)))).collect();
    assert_eq!(out.labels(), vec![1, 2, 5, 7], "every label survives");
    for label in [1u16, 2, 5, 7] {
        let a = out.data().iter().filter(|&&v| v == label).count();
        let b = truth.iter().filter(|&&v| v == label).count();
        let both = out.data().iter().zip(&truth).filter(|(x, y)| **x == label && **y == label).count();
        let dice = 2.0 * both as f64 / (a + b) as f64;
        eprintln!("label {label}: {a} voxels, truth {b}, Dice {dice:.3}");
        assert!(dice > if label == 7 { 0.85 } else { 0.95 }, "label {label} Dice {dice}");
    }
    let (x, y) = run_in_pools(|| reslice_labels(&labels, &chain, &g, Sigma::Mm([0.5; 3])));
    assert_eq!(x, y);
}

#[test]
fn points_moved_with_the_inverse_chain_land_where_the_resliced_image_puts_the_structure() {
    // Moving image: one ball (label 3, radius 4 mm) at c. Reslice it into fixed space through
    // ψ = [warp, affine]; its centroid there must be where ψ⁻¹ = [A⁻¹, u⁻¹] sends c.
    let mg = Geometry::new([48, 48, 48], [0.6; 3], [-14.1; 3]).unwrap();
    let c = Point3::new(1.5, -2.0, 1.0);
    let ball = |p: &Point3<f64>| if (p - c).norm() <= 4.0 { 3u16 } else { 0 };
    let moving = LabelVolume::from_vec(mg.clone(), (0..mg.len()).map(|n| ball(&centre(&mg, n))).collect()).unwrap();
    let fixed = Geometry::new([48, 48, 48], [0.6; 3], [-14.1; 3]).unwrap();
    let u = DisplacementField::from_fn(fixed.clone(), |x| smooth_u(x, 1.5));
    let chain = Chain::new(vec![Transform::field(u), Transform::Affine(test_affine())]).unwrap();
    let out = reslice_labels(&moving, &chain, &fixed, Sigma::Voxels([0.2; 3]));
    let centroid = |labels: &[u16]| {
        let (mut sum, mut count) = (Vector3::zeros(), 0.0);
        for (n, _) in labels.iter().enumerate().filter(|(_, &l)| l == 3) {
            sum += centre(&fixed, n).coords;
            count += 1.0;
        }
        Point3::from(sum / count)
    };
    let resliced = centroid(out.data());
    let truth: Vec<u16> = (0..fixed.len()).map(|n| ball(&chain.apply(&centre(&fixed, n)))).collect();
    let analytic = centroid(&truth);
    let back = chain.inverse(&crate::InverseOptions::default()).unwrap().apply(&c);
    let (e_reslice, e_point) = ((resliced - analytic).norm(), (back - analytic).norm());
    eprintln!("fixed-space ball centroid: resliced vs analytic {e_reslice:.3} mm; inverse-mapped centre vs analytic {e_point:.3} mm");
    assert!(e_reslice < 0.08, "{e_reslice}");
    // The warp bends the ball (centroid ≠ image of the centre by ~r²|u''|/5 ≈ 0.1 mm);
    // a wrong chain order or direction errs by millimetres.
    assert!(e_point < 0.25, "{e_point}");
    // Forward check: ψ maps the fixed-space position back onto the moving centre.
    assert!((chain.apply(&back) - c).norm() < 0.02);
}

#[test]
fn linear_reslicing_blends_to_the_background_within_one_voxel_of_the_grid_like_greedy() {
    let g = Geometry::new([4, 3, 3], [1.0; 3], [0.0; 3]).unwrap();
    let moving = GrayVolume::filled(g, 10.0);
    // Reference voxels at x = −1.25, −0.25, 0.75, …, 3.75, 4.75 (moving voxel coordinates).
    let reference = Geometry::new([7, 1, 1], [1.0; 3], [-1.25, 1.0, 1.0]).unwrap();
    let out = reslice_linear(&moving, &Chain::identity(), &reference, 2.0);
    // −0.25: 0.75·10 + 0.25·2 = 8; 3.75: 0.25·10 + 0.75·2 = 4; a full voxel out: 2.
    assert_eq!(out.data(), &[2.0, 8.0, 10.0, 10.0, 10.0, 4.0, 2.0]);
}
