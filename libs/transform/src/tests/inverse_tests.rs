use nalgebra::{Point3, Vector3};
use vt_volume::Geometry;

use super::{inside, run_in_pools, smooth_field};
use crate::{DisplacementField, InverseOptions, TransformError};

/// mean and max of |φ(ψ(x)) − x| over voxel centres of `g` at least `margin` voxels inside.
fn consistency(phi: &DisplacementField, psi: &DisplacementField, margin: f64) -> (f64, f64, usize) {
    let g = phi.geometry();
    let (mut sum, mut max, mut count) = (0.0, 0.0f64, 0);
    for n in 0..g.len() {
        let x = g.index_to_world(n);
        if !inside(g, &x, margin) {
            continue;
        }
        let e = (phi.apply(&psi.apply(&x)) - x).norm();
        sum += e;
        max = max.max(e);
        count += 1;
    }
    (sum / count as f64, max, count)
}

#[test]
fn inverse_of_a_smooth_3mm_field_is_consistent_both_ways() {
    let g = Geometry::new([40, 40, 40], [1.0; 3], [-20.0, -20.0, -20.0]).unwrap();
    let phi = smooth_field(&g, 3.0);
    let (psi, report) = phi.inverse(&g, &InverseOptions::default()).unwrap();
    assert!(report.max_residual_mm < 1e-4, "{report:?}");
    let (mean, max, count) = consistency(&phi, &psi, 0.0);
    let (mean_back, max_back, _) = consistency(&psi, &phi, 4.0);
    eprintln!(
        "inverse 40³, |u| ≤ 3 mm: {} iterations, residual {:.2e}; φ∘φ⁻¹ mean {mean:.2e} max {max:.2e} mm ({count} voxels); \
         φ⁻¹∘φ (4-voxel margin) mean {mean_back:.2e} max {max_back:.2e} mm",
        report.max_iterations_used, report.max_residual_mm
    );
    assert!(mean < 0.01, "φ∘φ⁻¹ mean {mean}");
    // ψ is only sampled trilinearly between its voxels: the reverse error is interpolation, not iteration.
    assert!(mean_back < 0.05, "φ⁻¹∘φ mean {mean_back}");
    // The iteration itself is exact to the tolerance at voxel centres.
    let y = Point3::new(1.0, -2.0, 3.0);
    let x = phi.inverse_apply(&y, &InverseOptions::default()).unwrap();
    assert!((phi.apply(&x) - y).norm() < 1e-4);
}

#[test]
fn inverse_is_deterministic_across_thread_counts() {
    let g = Geometry::new([16, 14, 12], [1.2, 1.0, 0.8], [-8.0, -7.0, -5.0]).unwrap();
    let phi = smooth_field(&g, 2.0);
    let (a, b) = run_in_pools(|| phi.inverse(&g, &InverseOptions::default()).unwrap().0);
    assert_eq!(a, b);
}

#[test]
fn folding_field_does_not_converge_and_the_error_names_the_residual() {
    // u = (3 sin(kx), 0, 0), k = 2π/16 mm: a k = 1.18 > 1, so φ folds where cos(kx) < −0.85
    // and the iteration v ← −u(y + v) is expanding there.
    let g = Geometry::new([64, 4, 4], [0.5, 1.0, 1.0], [0.0; 3]).unwrap();
    let k = 2.0 * std::f64::consts::PI / 16.0;
    let phi = DisplacementField::from_fn(g.clone(), |x| Vector3::new(3.0 * (k * x.x).sin(), 0.0, 0.0));
    let options = InverseOptions { tolerance_mm: 1e-4, max_iterations: 50 };
    match phi.inverse(&g, &options) {
        Err(TransformError::NotConverged { residual_mm, iterations, .. }) => {
            assert_eq!(iterations, 50);
            assert!(residual_mm > 1e-4, "{residual_mm}");
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
    let bad = InverseOptions { tolerance_mm: 0.0, max_iterations: 10 };
    assert!(matches!(phi.inverse(&g, &bad), Err(TransformError::Invalid(_))));
}
