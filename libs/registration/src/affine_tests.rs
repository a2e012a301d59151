use super::*;
use crate::rigid::rotation;
use crate::testdata::{blobs, centred_grid, sample_image};
use crate::Dof;
use vt_observe::Silent;

const EXTENT: f64 = 24.0;

/// A pair related by `truth` (fixed RAS → moving RAS): M(truth(X)) = F(X) exactly. The
/// moving field of view must contain the mapped fixed one: fixed windows that map outside
/// the moving image see a step to the 0 background, which biases NCC (as in Greedy).
fn pair(truth: &Matrix4<f64>, fixed_dims: [usize; 3], moving_dims: [usize; 3]) -> (GrayVolume, GrayVolume) {
    let fixed = sample_image(&centred_grid(fixed_dims, [1.0, 1.2, 0.8]), |p| blobs(p, EXTENT));
    let inv = truth.try_inverse().unwrap();
    let moving = sample_image(&centred_grid(moving_dims, [1.1, 1.0, 0.9]), |p| blobs(&inv.transform_point(p), EXTENT));
    (fixed, moving)
}

fn affine_from(a: Matrix3<f64>, b: Vector3<f64>) -> Matrix4<f64> {
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(&b);
    m
}

fn errors(got: &Matrix4<f64>, want: &Matrix4<f64>) -> (f64, f64) {
    let lin = (got.fixed_view::<3, 3>(0, 0) - want.fixed_view::<3, 3>(0, 0)).abs().max();
    let t = (got.fixed_view::<3, 1>(0, 3) - want.fixed_view::<3, 1>(0, 3)).norm();
    (lin, t)
}

#[test]
fn parameter_gradient_matches_finite_differences() {
    let truth = affine_from(rotation(&Vector3::new(0.05, -0.03, 0.04)), Vector3::new(1.0, -0.5, 0.3));
    let (fixed, moving) = pair(&truth, [20, 18, 22], [22, 20, 20]);
    let f = Image::from_f32(fixed.geometry().dims, fixed.data());
    let m = Image::from_f32(moving.geometry().dims, moving.data());
    for (metric, dof) in [
        (Metric::Ssd, Dof::Affine12),
        (Metric::Ncc { radius: [2; 3] }, Dof::Affine12),
        (Metric::Ssd, Dof::Similarity7),
        (Metric::Mi, Dof::Affine12),
        (Metric::Nmi, Dof::Rigid6),
    ] {
        let bins = level_bins(&metric, &f, &m);
        let problem = AffineLevel {
            fixed: &f,
            fixed_geometry: fixed.geometry(),
            moving: &m,
            moving_geometry: moving.geometry(),
            mask: None,
            metric: &metric,
            bins: bins.as_ref().map(|(a, b)| (a.as_slice(), b.as_slice())),
            // NCC's noise regulariser is part of the cost the gradient must match.
            noise: [0.2, 0.5],
            scratch: Mutex::default(),
        };
        let params = AffineParams { dof, ..Default::default() };
        let model = level_model(&params, &Matrix4::identity(), fixed.geometry());
        let n = model.n_params();
        let p: Vec<f64> = (0..n).map(|i| 0.4 * ((i as f64) * 1.7 + 0.3).sin()).collect();
        let cost = |p: &[f64]| {
            let (a, b) = model.matrix(p);
            problem.cost_and_gradient(&a, &b, &model.c)
        };
        let (_, g_a, g_t) = cost(&p);
        let grad = model.chain(&p, &g_a, &g_t);
        let norm = grad.iter().map(|g| g * g).sum::<f64>().sqrt();
        for i in 0..n {
            let h = 1e-4;
            let mut pp = p.clone();
            pp[i] += h;
            let mut pm = p.clone();
            pm[i] -= h;
            let fd = (cost(&pp).0 - cost(&pm).0) / (2.0 * h);
            assert!((fd - grad[i]).abs() < 2e-3 * norm, "{metric:?} {dof:?} param {i}: {} vs {fd}", grad[i]);
        }
    }
}

#[test]
fn recovers_a_known_twelve_dof_affine_with_ncc() {
    let shear = Matrix3::new(1.04, 0.02, 0.0, 0.0, 0.97, -0.015, 0.01, 0.0, 1.02);
    let a = rotation(&Vector3::new(0.06, -0.04, 0.08)) * shear;
    let truth = affine_from(a, Vector3::new(2.0, -1.5, 1.0));
    let (fixed, moving) = pair(&truth, [48, 48, 48], [52, 64, 50]);
    let result = register_affine(&fixed, &moving, None, &AffineParams::default(), &Silent).unwrap();
    let (lin, t) = errors(&result.transform.matrix, &truth);
    assert!(lin < 0.005, "matrix error {lin}");
    assert!(t < 0.1, "translation error {t} mm");
    assert_eq!(result.levels.len(), 3);
    assert!(result.levels.iter().zip([100, 50, 10]).all(|(l, cap)| l.iterations <= cap));
    assert!(result.levels[2].final_cost < -0.9, "final NCC cost {}", result.levels[2].final_cost);
}

#[test]
fn rigid_recovers_a_rotation_and_translation() {
    let truth = affine_from(rotation(&Vector3::new(0.10, 0.05, -0.08)), Vector3::new(1.5, -2.0, 0.7));
    let (fixed, moving) = pair(&truth, [40, 36, 44], [44, 52, 46]);
    let params = AffineParams { dof: Dof::Rigid6, metric: Metric::Ssd, ..Default::default() };
    let result = register_affine(&fixed, &moving, None, &params, &Silent).unwrap();
    let (lin, t) = errors(&result.transform.matrix, &truth);
    assert!(lin < 0.005, "rotation error {lin}");
    assert!(t < 0.1, "translation error {t} mm");
    let r: Matrix3<f64> = result.transform.matrix.fixed_view::<3, 3>(0, 0).into_owned();
    assert!((r.transpose() * r - Matrix3::identity()).abs().max() < 1e-12, "not a rotation");
}

#[test]
fn image_centres_init_and_mask_errors() {
    let fg = centred_grid([10, 10, 10], [1.0; 3]);
    let mut mg = centred_grid([12, 10, 8], [1.0; 3]);
    mg.origin += Vector3::new(5.0, 0.0, 0.0);
    // Greedy's centres: index size/2 → (5 - 4.5) vs (6 - 5.5 + 5) etc.
    let m = initial_matrix(&AffineInit::ImageCenters, &fg, &mg);
    let expect = greedy_center(&mg) - greedy_center(&fg);
    assert!((m.fixed_view::<3, 1>(0, 3) - expect).norm() < 1e-12);
    assert!((expect - Vector3::new(5.0, 0.0, 0.0)).norm() < 1e-12);
    let fixed = GrayVolume::filled(fg.clone(), 1.0);
    let empty = GrayVolume::filled(fg, 0.0);
    let err = register_affine(&fixed, &fixed, Some(&empty), &AffineParams::default(), &Silent).unwrap_err();
    assert!(matches!(err, RegistrationError::EmptyMask { .. }), "{err}");
    let other = GrayVolume::filled(mg, 1.0);
    let err = register_affine(&fixed, &fixed, Some(&other), &AffineParams::default(), &Silent).unwrap_err();
    assert!(matches!(err, RegistrationError::Grid { .. }), "{err}");
}

#[test]
fn same_matrix_bits_with_one_and_two_threads() {
    let truth = affine_from(rotation(&Vector3::new(0.04, 0.0, -0.03)), Vector3::new(1.0, 0.5, -0.5));
    let (fixed, moving) = pair(&truth, [20, 18, 16], [24, 26, 22]);
    let params = AffineParams { iterations: vec![15, 8], ..Default::default() };
    let run = || register_affine(&fixed, &moving, None, &params, &Silent).unwrap().transform.matrix;
    let pool = |n| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
    let (a, b) = (pool(1).install(run), pool(2).install(run));
    assert_eq!(a.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), b.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    assert!((a - Matrix4::identity()).abs().max() > 0.01, "nothing moved");
}

/// The moving image's intensities are a non-monotonic function of the fixed image's
/// (`cos(2.2 v)`: bright becomes dark and back): only a statistical dependence is left.
fn remapped_pair(truth: &Matrix4<f64>, fixed_dims: [usize; 3], moving_dims: [usize; 3]) -> (GrayVolume, GrayVolume) {
    let fixed = sample_image(&centred_grid(fixed_dims, [1.0, 1.2, 0.8]), |p| blobs(p, EXTENT));
    let inv = truth.try_inverse().unwrap();
    let moving = sample_image(&centred_grid(moving_dims, [1.1, 1.0, 0.9]), |p| {
        100.0 * (2.2 * blobs(&inv.transform_point(p), EXTENT)).cos()
    });
    (fixed, moving)
}

#[test]
fn mutual_information_recovers_an_affine_under_a_non_monotonic_intensity_map() {
    let shear = Matrix3::new(1.04, 0.02, 0.0, 0.0, 0.97, -0.015, 0.01, 0.0, 1.02);
    let a = rotation(&Vector3::new(0.06, -0.04, 0.08)) * shear;
    let truth = affine_from(a, Vector3::new(2.0, -1.5, 1.0));
    let (fixed, moving) = remapped_pair(&truth, [48, 48, 48], [52, 64, 50]);
    // NMI's landscape is flatter near the optimum: it needs more full-resolution evaluations.
    let nmi_iterations = vec![100, 100, 50];
    for (metric, iterations) in [(Metric::Mi, vec![100, 50, 10]), (Metric::Nmi, nmi_iterations)] {
        let params = AffineParams { metric, iterations, ..Default::default() };
        let result = register_affine(&fixed, &moving, None, &params, &Silent).unwrap();
        let (lin, t) = errors(&result.transform.matrix, &truth);
        assert!(lin < 0.005, "{metric:?}: matrix error {lin}");
        assert!(t < 0.1, "{metric:?}: translation error {t} mm");
        let final_cost = result.levels[2].final_cost;
        assert!(final_cost < if metric == Metric::Mi { -1.0 } else { -1.1 }, "{metric:?}: cost {final_cost}");
    }
    // The same pair defeats the intensity-based metrics (NCC's signed correlation flips sign
    // with the map's slope, SSD compares intensities directly).
    for metric in [Metric::Ncc { radius: [2; 3] }, Metric::Ssd] {
        let params = AffineParams { metric, ..Default::default() };
        let result = register_affine(&fixed, &moving, None, &params, &Silent).unwrap();
        let (lin, t) = errors(&result.transform.matrix, &truth);
        assert!(lin > 0.05 && t > 1.0, "{metric:?} unexpectedly succeeded: {lin}, {t} mm");
    }
}
