use nalgebra::{Matrix3, Point3, Vector3};
use vt_volume::Geometry;

use super::{inside, oblique_grid, run_in_pools, smooth_field, test_affine};
use crate::{fold_count, Affine, DisplacementField, Outside};

/// u(x) = M x + c: trilinear interpolation reproduces it exactly inside the hull.
fn linear_u(x: &Point3<f64>) -> Vector3<f64> {
    let m = Matrix3::new(0.02, -0.01, 0.03, 0.0, 0.05, -0.02, 0.01, 0.01, -0.04);
    m * x.coords + Vector3::new(0.5, -1.0, 2.0)
}

#[test]
fn sampling_is_exact_for_a_linear_field_and_clamps_or_zeros_outside() {
    let g = oblique_grid([9, 8, 7]);
    let f = DisplacementField::from_fn(g.clone(), linear_u);
    for v in [[0.3, 0.7, 2.9], [8.0, 7.0, 6.0], [0.0, 0.0, 0.0], [4.5, 3.25, 1.125]] {
        let p = g.voxel_to_world(&Point3::from(v));
        assert!((f.displacement(&p) - linear_u(&p)).norm() < 1e-12, "{v:?}");
        assert!((f.apply(&p) - (p + linear_u(&p))).norm() < 1e-12);
    }
    // 2.5 voxels past the +x face at (x=10.5, y=3.2, z=1.7): clamped to the face point x = 8.
    let out = g.voxel_to_world(&Point3::new(10.5, 3.2, 1.7));
    let face = g.voxel_to_world(&Point3::new(8.0, 3.2, 1.7));
    assert!((f.displacement(&out) - linear_u(&face)).norm() < 1e-12);
    assert_eq!(f.displacement_with(&out, Outside::Zero), Vector3::zeros());
    assert_eq!(f.displacement(&Point3::new(f64::NAN, 0.0, 0.0)), Vector3::zeros());
}

#[test]
fn affine_field_and_composition_reproduce_matrix_products() {
    let g = oblique_grid([14, 12, 10]);
    let a = test_affine();
    let b = Affine::from_parts(
        &Matrix3::new(0.99, 0.02, 0.0, -0.02, 1.0, 0.01, 0.0, 0.0, 1.02),
        &Vector3::new(-0.4, 0.3, 0.2),
    );
    let fa = DisplacementField::from_affine(&a, &g);
    let fb = DisplacementField::from_affine(&b, &g);
    // a then b: x ↦ B(A x).
    let c = DisplacementField::compose(&fa, &fb, &g);
    let ab = Affine { matrix: b.matrix * a.matrix };
    let mut checked = 0;
    for n in 0..g.len() {
        let [i, j, k] = g.ijk(n);
        let x = g.voxel_to_world(&Point3::new(i as f64, j as f64, k as f64));
        if inside(&g, &a.apply(&x), 0.0) {
            checked += 1;
            assert!((c.apply(&x) - ab.apply(&x)).norm() < 1e-10, "voxel {:?}", [i, j, k]);
        }
    }
    assert!(checked > g.len() / 2, "{checked}");
}

#[test]
fn jacobian_of_an_affine_field_is_its_determinant_and_reflections_fold() {
    let g = oblique_grid([10, 9, 8]);
    let a = test_affine();
    let det = a.linear().determinant();
    let jac = DisplacementField::from_affine(&a, &g).jacobian_determinant();
    let worst = jac.data().iter().map(|d| (d - det).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-12, "det {det}, worst deviation {worst}");
    assert_eq!(fold_count(&jac), 0);
    let flip = Affine::from_parts(&Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0)), &Vector3::zeros());
    assert_eq!(DisplacementField::from_affine(&flip, &g).fold_count(), g.len());
}

#[test]
fn jacobian_of_a_sine_field_matches_the_analytic_value() {
    // u = (a sin(kx), 0, 0) on a 0.5 mm grid: det = 1 + a k cos(kx); central differences
    // err by a k cos(kx)(1 − sinc-like factor) ≈ a k³ h²/6.
    let g = Geometry::new([64, 4, 4], [0.5, 1.0, 1.0], [0.0; 3]).unwrap();
    let (a, k) = (2.0, 2.0 * std::f64::consts::PI / 16.0);
    let f = DisplacementField::from_fn(g.clone(), |x| Vector3::new(a * (k * x.x).sin(), 0.0, 0.0));
    let jac = f.jacobian_determinant();
    let mut worst = 0.0f64;
    for i in 1..63 {
        let x = i as f64 * 0.5;
        worst = worst.max((jac.get(i, 2, 2) - (1.0 + a * k * (k * x).cos())).abs());
    }
    let bound = a * k.powi(3) * 0.25 / 6.0 * 1.01;
    assert!(worst < bound, "worst {worst} vs bound {bound}");
    assert!(worst > bound * 0.5, "the error estimate should be tight: {worst}");
    // Amplitude large enough to fold: a k > 1 where cos(kx) ≈ −1.
    let big = DisplacementField::from_fn(g, |x| Vector3::new(3.0 * (k * x.x).sin(), 0.0, 0.0));
    let folds = big.fold_count();
    // det ≤ 0 where cos(kx) ≤ −1/(3k) = −0.849: |kx − π| ≤ 0.557 rad, per 16 mm period 2·0.557/k = 2.84 mm.
    assert!(folds > 0 && folds.is_multiple_of(16), "{folds}");
}

#[test]
fn field_operations_are_bit_identical_across_thread_counts() {
    let g = oblique_grid([17, 13, 11]);
    let (a, b) = run_in_pools(|| {
        let f = smooth_field(&g, 2.5);
        let c = DisplacementField::compose(&f, &f, &g);
        (c, f.jacobian_determinant())
    });
    assert_eq!(a.0, b.0);
    let bits = |v: &vt_volume::Volume<f64>| v.data().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.1), bits(&b.1));
}

#[test]
fn rounding_to_a_voxel_precision_is_greedys_wp() {
    // Oblique, anisotropic grid: the rounding is in voxel units, not mm.
    let g = oblique_grid([9, 8, 7]);
    let f = DisplacementField::from_fn(g.clone(), |x| 3.0 * linear_u(x));
    let p = 0.1;
    let r = f.rounded_in_voxels(p);
    let to_voxels = g.linear().try_inverse().unwrap();
    let mut changed = 0;
    for (a, b) in f.data().iter().zip(r.data()) {
        let (va, vb) = (to_voxels * a, to_voxels * b);
        for c in 0..3 {
            // A multiple of p voxels, the nearest one: |error| ≤ p/2.
            let k = vb[c] / p;
            assert!((k - k.round()).abs() < 1e-9, "component {} is {k} × p", vb[c]);
            assert!((vb[c] - va[c]).abs() <= p / 2.0 + 1e-12, "{} → {}", va[c], vb[c]);
            changed += usize::from(vb[c] != va[c]);
        }
    }
    assert!(changed > 0);
    // Greedy rounds half up: 0.05 voxel → 0.1, −0.05 → 0.
    let one = Geometry::new([1, 1, 1], [2.0; 3], [0.0; 3]).unwrap();
    let half = DisplacementField::from_vec(one, vec![Vector3::new(0.1, -0.1, 0.29)]).unwrap().rounded_in_voxels(0.1);
    let v = half.data()[0] / 2.0;
    assert!((v - Vector3::new(0.1, 0.0, 0.1)).norm() < 1e-12, "{v}");
    assert_eq!(f.rounded_in_voxels(0.0), f);
}
