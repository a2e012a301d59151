use super::*;
use crate::testdata::{blobs, centred_grid, sample_image};
use crate::{Convergence, Metric};
use vt_observe::Silent;

const EXTENT: f64 = 24.0;

/// The true fixed → moving displacement (mm): smooth, at most `amplitude` per component.
fn true_warp(x: &Point3<f64>, amplitude: f64) -> Vector3<f64> {
    let t = std::f64::consts::TAU;
    let q = x.coords / 30.0;
    amplitude
        * Vector3::new(
            (t * (q.y + 0.3 * q.z) + 0.4).sin(),
            (t * (q.z - 0.2 * q.x) + 1.1).sin(),
            (t * (q.x + 0.25 * q.y) - 0.7).sin(),
        )
}

/// Fixed = phantom, moving = phantom pushed through ψ(x) = x + w(x): M(ψ(x)) = F(x).
fn warped_pair(dims: [usize; 3], spacing: [f64; 3], amplitude: f64) -> (GrayVolume, GrayVolume) {
    let g = centred_grid(dims, spacing);
    let fixed = sample_image(&g, |p| blobs(p, EXTENT));
    let moving = sample_image(&g, |y| {
        // ψ⁻¹(y): fixed point of x = y − w(x) (a contraction: |Dw| ≤ 0.6 here).
        let mut x = *y;
        for _ in 0..60 {
            x = y - true_warp(&x, amplitude);
        }
        blobs(&x, EXTENT)
    });
    (fixed, moving)
}

/// Inside the phantom's structure, away from the border.
fn inside(p: &Point3<f64>) -> bool {
    let q = p.coords / EXTENT;
    (q.x / 0.85).powi(2) + (q.y / 0.9).powi(2) + (q.z / 0.75).powi(2) < 0.8
}

/// Mean |u − w| in voxels over the structure.
fn mean_error_voxels(warp: &DisplacementField, amplitude: f64) -> f64 {
    let g = warp.geometry();
    let (mut sum, mut count) = (0.0, 0.0);
    for n in 0..g.len() {
        let x = g.index_to_world(n);
        if inside(&x) {
            let e = warp.data()[n] - true_warp(&x, amplitude);
            sum += Vector3::new(e.x / g.spacing.x, e.y / g.spacing.y, e.z / g.spacing.z).norm();
            count += 1.0;
        }
    }
    sum / count
}

fn mean_error_identity(g: &Geometry, amplitude: f64) -> f64 {
    mean_error_voxels(&DisplacementField::zeros(g.clone()), amplitude)
}

fn inputs<'a>(fixed: &'a GrayVolume, moving: &'a GrayVolume) -> DeformableInputs<'a> {
    DeformableInputs { fixed, moving, affine: None, fixed_mask: None, moving_mask: None }
}

#[test]
fn greedy_ncc_recovers_a_known_smooth_warp() {
    let (fixed, moving) = warped_pair([48, 48, 48], [1.0; 3], 2.5);
    let params = DeformableParams { mode: DeformableMode::Greedy, ..Default::default() };
    let r = register_deformable(&inputs(&fixed, &moving), &params, &Silent).unwrap();
    let before = mean_error_identity(fixed.geometry(), 2.5);
    let after = mean_error_voxels(&r.warp, 2.5);
    assert!(before > 2.0, "initial error {before}");
    assert!(after < 0.3, "mean error {after} voxels (from {before})");
    assert_eq!(r.levels.iter().map(|l| l.iterations).collect::<Vec<_>>(), vec![100, 50, 10]);
    assert!(r.inverse.is_none());
}

#[test]
fn svf_with_lie_bracket_recovers_the_warp_and_its_inverse_is_consistent() {
    let (fixed, moving) = warped_pair([48, 48, 48], [1.0; 3], 2.5);
    let r = register_deformable(&inputs(&fixed, &moving), &DeformableParams::default(), &Silent).unwrap();
    let after = mean_error_voxels(&r.warp, 2.5);
    assert!(after < 0.3, "mean error {after} voxels");
    // φ⁻¹(φ(x)) = x: |u(x) + u_inv(x + u(x))| in mm.
    let inv = r.inverse.as_ref().unwrap();
    let g = r.warp.geometry();
    let inv_vox: Vec<Vector3<f64>> = inv.data().iter().map(|v| v.component_div(&g.spacing)).collect();
    let mut sum = 0.0;
    for n in 0..g.len() {
        let [i, j, k] = g.ijk(n);
        let u = r.warp.data()[n];
        let p = Vector3::new(i as f64, j as f64, k as f64) + u.component_div(&g.spacing);
        let back = sample_field(&inv_vox, g.dims, &p).component_mul(&g.spacing);
        sum += (u + back).norm();
    }
    let mean = sum / g.len() as f64;
    assert!(mean < 0.05, "inverse consistency {mean} mm");
    assert!(r.root.is_some());
}

#[test]
fn svf_without_bracket_and_ssd_also_recover_the_warp() {
    let (fixed, moving) = warped_pair([40, 40, 40], [1.2; 3], 2.5);
    for (mode, metric) in [(DeformableMode::Svf, Metric::Ncc { radius: [2; 3] }), (DeformableMode::Greedy, Metric::Ssd)]
    {
        let params = DeformableParams { mode, metric, ..Default::default() };
        let r = register_deformable(&inputs(&fixed, &moving), &params, &Silent).unwrap();
        let after = mean_error_voxels(&r.warp, 2.5);
        assert!(after < 0.3, "{mode:?} {metric:?}: mean error {after} voxels");
    }
}

#[test]
fn same_bits_with_one_and_two_threads_with_a_fixed_mask() {
    let (fixed, moving) = warped_pair([24, 20, 22], [1.5; 3], 2.0);
    let mask = fixed.map(|_| 1.0f32);
    let run = || {
        let mut inp = inputs(&fixed, &moving);
        inp.fixed_mask = Some(&mask);
        let params = DeformableParams { iterations: vec![20, 10], ..Default::default() };
        register_deformable(&inp, &params, &Silent).unwrap()
    };
    let pool = |n| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
    let a = pool(1).install(run);
    let b = pool(2).install(run);
    let bits = |f: &DisplacementField| f.data().iter().flat_map(|v| v.iter().map(|x| x.to_bits())).collect::<Vec<_>>();
    assert_eq!(bits(&a.warp), bits(&b.warp));
    assert_eq!(bits(a.inverse.as_ref().unwrap()), bits(b.inverse.as_ref().unwrap()));
    assert!(a.warp.data().iter().any(|v| v.norm() > 0.5), "the registration moved nothing");
}

#[test]
fn convergence_criterion_stops_levels_early_only_when_enabled() {
    let (fixed, moving) = warped_pair([24, 24, 24], [2.0; 3], 2.0);
    let base = DeformableParams { iterations: vec![200, 200], mode: DeformableMode::Greedy, ..Default::default() };
    let full = register_deformable(&inputs(&fixed, &moving), &base, &Silent).unwrap();
    assert!(full.levels.iter().all(|l| l.iterations == 200 && !l.converged_early));
    let early = DeformableParams { convergence: Some(Convergence { window: 10, tolerance: 1e-3 }), ..base };
    let r = register_deformable(&inputs(&fixed, &moving), &early, &Silent).unwrap();
    assert!(r.levels.iter().all(|l| l.iterations < 200 && l.converged_early), "{:?}", r.levels);
    assert!(r.levels[1].final_cost < r.levels[0].final_cost.min(0.0) * 0.5, "{:?}", r.levels);
}

#[test]
fn bad_inputs_give_named_errors() {
    let g = centred_grid([10, 10, 10], [1.0; 3]);
    let img = GrayVolume::filled(g.clone(), 1.0);
    let other = GrayVolume::filled(centred_grid([10, 10, 9], [1.0; 3]), 1.0);
    let empty = GrayVolume::filled(g, 0.0);
    let mut inp = inputs(&img, &img);
    inp.fixed_mask = Some(&other);
    let err = register_deformable(&inp, &DeformableParams::default(), &Silent).unwrap_err();
    assert!(matches!(err, RegistrationError::Grid { what: "fixed mask", .. }), "{err}");
    let mut inp = inputs(&img, &img);
    inp.moving_mask = Some(&empty);
    let err = register_deformable(&inp, &DeformableParams::default(), &Silent).unwrap_err();
    assert!(matches!(err, RegistrationError::EmptyMask { what: "moving mask", .. }), "{err}");
    let bad = DeformableParams { exp_steps: 40, ..Default::default() };
    let err = register_deformable(&inputs(&img, &img), &bad, &Silent).unwrap_err();
    assert!(matches!(err, RegistrationError::Parameter { name: "exp_steps", .. }), "{err}");
}

#[test]
fn initial_affine_is_applied_before_the_warp() {
    let g = centred_grid([28, 28, 28], [1.5; 3]);
    let shift = Vector3::new(2.0, -1.5, 1.0);
    let fixed = sample_image(&g, |p| blobs(p, EXTENT));
    // M(x + shift) = F(x): the affine x ↦ x + shift is the whole answer.
    let moving = sample_image(&g, |y| blobs(&(y - shift), EXTENT));
    let affine = Affine { matrix: nalgebra::Matrix4::new_translation(&shift) };
    let params = DeformableParams { iterations: vec![30, 10], mode: DeformableMode::Greedy, ..Default::default() };
    let mut inp = inputs(&fixed, &moving);
    inp.affine = Some(&affine);
    let r = register_deformable(&inp, &params, &Silent).unwrap();
    let mean = mean_error_voxels(&r.warp, 0.0);
    assert!(mean < 0.1, "residual warp {mean} voxels");
}

#[test]
fn initial_affine_resamples_the_moving_image_as_greedys_reslicing_does() {
    // Greedy resamples the moving image into the fixed space through `-it` first, with its
    // reslicer's border rule (the image fades to 0 within one voxel outside its grid). A run
    // with the affine must equal a run on the image resliced that way; an affine that maps
    // the fixed grid's border 0.6 voxel past the moving grid's tells the rules apart.
    let g = centred_grid([20, 20, 20], [1.5; 3]);
    let value = |p: &Point3<f64>| blobs(p, EXTENT) + 1.0;
    let fixed = sample_image(&g, value);
    let moving = sample_image(&g, value);
    let affine = Affine { matrix: nalgebra::Matrix4::new_translation(&Vector3::new(0.9, -0.3, 0.0)) };
    let chain = Chain::new(vec![Transform::Affine(affine.clone())]).unwrap();
    let resliced = reslice_linear(&moving, &chain, &g, 0.0);
    let params = DeformableParams { iterations: vec![4, 3], ..Default::default() };
    let mut with_affine = inputs(&fixed, &moving);
    with_affine.affine = Some(&affine);
    let a = register_deformable(&with_affine, &params, &Silent).unwrap();
    let b = register_deformable(&inputs(&fixed, &resliced), &params, &Silent).unwrap();
    let largest = a.warp.data().iter().zip(b.warp.data()).map(|(x, y)| (x - y).norm()).fold(0.0, f64::max);
    assert!(largest < 1e-9, "warps differ by up to {largest} mm");
    assert!(a.warp.max_norm() > 1e-3, "the border band moved nothing");
}

#[test]
fn moving_mask_removes_the_cost_and_force_of_voxels_mapped_outside_it() {
    let dims = [8, 6, 5];
    let g = centred_grid(dims, [1.0; 3]);
    let n = g.len();
    let fixed: Vec<f64> = (0..n).map(|m| ((m * 7) % 5) as f64).collect();
    let moving: Vec<f64> = (0..n).map(|m| ((m * 3) % 4) as f64).collect();
    let keep = |m: usize| ijk(dims, m)[0] >= 4;
    let level = DeformLevel {
        geometry: g,
        fixed: Image { dims, data: fixed.clone() },
        moving: Image { dims, data: moving.clone() },
        fixed_mask: None,
        moving_mask: Some(Image { dims, data: (0..n).map(|m| if keep(m) { 1.0 } else { 0.0 }).collect() }),
        bins: None,
        noise: [0.0; 2],
    };
    let params = DeformableParams { metric: Metric::Ssd, ..Default::default() };
    let mut scratch = Scratch::default();
    let cost = cost_and_force(&level, Displacement::Field(&vec![Vector3::zeros(); n]), &params, &mut scratch);
    let force = &scratch.force;
    let kept: Vec<usize> = (0..n).filter(|&m| keep(m)).collect();
    let want = kept.iter().map(|&m| (fixed[m] - moving[m]).powi(2)).sum::<f64>() / kept.len() as f64;
    assert!((cost - want).abs() < 1e-12, "{cost} vs {want}");
    assert!((0..n).filter(|&m| !keep(m)).all(|m| force[m] == Vector3::zeros()));
    assert!(kept.iter().any(|&m| force[m].norm() > 0.0));
}

#[test]
fn mutual_information_recovers_the_warp_under_a_non_monotonic_intensity_map() {
    let (fixed, moving) = warped_pair([48, 48, 48], [1.0; 3], 2.5);
    // Moving intensities: a non-monotonic map of the fixed ones (bright ↔ dark and back).
    let moving = moving.map(|&v| (100.0 * (2.2 * v as f64).cos()) as f32);
    let before = mean_error_identity(fixed.geometry(), 2.5);
    // The velocity modes take half the greedy mode's step (the 1/2^(N+1) scaling of the root
    // update); the global MI force needs the larger step (-e 2) to converge in 100x50x10.
    for (metric, mode, epsilon) in [
        (Metric::Mi, DeformableMode::Greedy, 1.0),
        (Metric::Nmi, DeformableMode::Greedy, 1.0),
        (Metric::Mi, DeformableMode::SvfLieBracket, 2.0),
    ] {
        let params = DeformableParams { metric, mode, epsilon: vec![epsilon], ..Default::default() };
        let r = register_deformable(&inputs(&fixed, &moving), &params, &Silent).unwrap();
        let after = mean_error_voxels(&r.warp, 2.5);
        assert!(after < 0.6, "{metric:?} {mode:?}: mean error {after} voxels (from {before})");
    }
    // NCC's signed local correlation follows the map's slope and is led astray.
    let params = DeformableParams { mode: DeformableMode::Greedy, ..Default::default() };
    let ncc = mean_error_voxels(&register_deformable(&inputs(&fixed, &moving), &params, &Silent).unwrap().warp, 2.5);
    assert!(ncc > before, "NCC: mean error {ncc} voxels (from {before})");
}
