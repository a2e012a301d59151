//! Closed-form checks of the strain module (PHANTOM §2.4).

use std::collections::BTreeMap;

use nalgebra::{Matrix2, Point3, Rotation3, Vector3};

use super::*;

/// A structured grid mesh of `n`×`n` quads over (a, b) ∈ [0, a_len]×[0, b_len], mapped by `map`.
type GridMesh = (Vec<Point3<f64>>, Vec<[u32; 3]>, Vec<(f64, f64)>);

fn grid(n: usize, map: &dyn Fn(f64, f64) -> Point3<f64>, a_len: f64, b_len: f64) -> GridMesh {
    let mut vertices = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            vertices.push(map(a_len * i as f64 / n as f64, b_len * j as f64 / n as f64));
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut triangles = Vec::new();
    let mut centroids = Vec::new();
    for j in 0..n {
        for i in 0..n {
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            centroids.push(((i as f64 + 2.0 / 3.0) / n as f64 * a_len, (j as f64 + 1.0 / 3.0) / n as f64 * b_len));
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            centroids.push(((i as f64 + 1.0 / 3.0) / n as f64 * a_len, (j as f64 + 2.0 / 3.0) / n as f64 * b_len));
        }
    }
    (vertices, triangles, centroids)
}

#[test]
fn flat_patch_biaxial_stretch_is_exact() {
    let (lt, lz) = (1.07, 1.31);
    let (reference, triangles, _) = grid(6, &|a, b| Point3::new(a, b, 0.0), 3.0, 2.0);
    let current: Vec<_> = reference.iter().map(|p| Point3::new(lt * p.x, lz * p.y, 0.0)).collect();
    let circ = vec![Vector3::x(); triangles.len()];
    for s in triangle_strains(&reference, &current, &triangles, &circ).unwrap() {
        let e = s.measures.green_lagrange_2d;
        assert!((e[(0, 0)] - 0.5 * (lt * lt - 1.0)).abs() < 1e-12);
        assert!((e[(1, 1)] - 0.5 * (lz * lz - 1.0)).abs() < 1e-12);
        assert!(e[(0, 1)].abs() < 1e-12);
        assert!((s.measures.areal_stretch - lt * lz).abs() < 1e-12);
        let j = lt * lz;
        assert!((s.measures.green_lagrange[(2, 2)] - 0.5 * (1.0 / (j * j) - 1.0)).abs() < 1e-12);
        assert!((s.measures.stretch_e1 - lt).abs() < 1e-12 && (s.measures.stretch_e2 - lz).abs() < 1e-12);
    }
}

#[test]
fn cylinder_patch_stretch_matches_closed_form() {
    // r = R, (θ, z) → (λθ R, θ, λz z): each triangle of this grid spans a chord and an axial
    // edge, so the discrete value equals the continuum one exactly.
    let (radius, lt, lz) = (12.0, 1.05, 1.2);
    let cyl = |r: f64, th: f64, z: f64| Point3::new(r * th.cos(), r * th.sin(), z);
    let (reference, triangles, centroids) = grid(8, &|th, z| cyl(radius, th, z), 1.0, 6.0);
    let current: Vec<_> = reference.iter().map(|p| Point3::new(lt * p.x, lt * p.y, lz * p.z)).collect();
    let circ: Vec<_> = centroids.iter().map(|(th, _)| Vector3::new(-th.sin(), th.cos(), 0.0)).collect();
    for s in triangle_strains(&reference, &current, &triangles, &circ).unwrap() {
        let e = s.measures.green_lagrange_2d;
        assert!((e[(0, 0)] - 0.5 * (lt * lt - 1.0)).abs() < 1e-12, "{e}");
        assert!((e[(1, 1)] - 0.5 * (lz * lz - 1.0)).abs() < 1e-12, "{e}");
        assert!(e[(0, 1)].abs() < 1e-12);
        assert!((s.measures.areal_stretch - lt * lz).abs() < 1e-12);
    }
    // The continuum form from the metrics of (θ, z): G = diag(R², 1), g = diag(λθ²R², λz²).
    let m = strain_from_metrics(
        &Matrix2::new(radius * radius, 0.0, 0.0, 1.0),
        &Matrix2::new(lt * lt * radius * radius, 0.0, 0.0, lz * lz),
    )
    .unwrap();
    assert!((m.green_lagrange_2d[(0, 0)] - 0.5 * (lt * lt - 1.0)).abs() < 1e-12);
    assert!((m.green_lagrange_2d[(1, 1)] - 0.5 * (lz * lz - 1.0)).abs() < 1e-12);
    assert!((m.areal_stretch - lt * lz).abs() < 1e-12);
}

#[test]
fn rigid_motion_gives_zero_strain() {
    let (reference, triangles, centroids) =
        grid(7, &|a, b| Point3::new(a, b, 0.3 * (a * 1.3).sin() + 0.2 * b * b), 4.0, 3.0);
    let rotation = Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(Vector3::new(0.3, -1.0, 0.5)), 1.1);
    let shift = Vector3::new(12.0, -3.5, 7.25);
    let current: Vec<_> = reference.iter().map(|p| rotation * p + shift).collect();
    let circ: Vec<_> = centroids.iter().map(|_| Vector3::new(1.0, 0.2, 0.0)).collect();
    for s in triangle_strains(&reference, &current, &triangles, &circ).unwrap() {
        assert!(s.measures.green_lagrange.iter().all(|x| x.abs() < 1e-12), "{}", s.measures.green_lagrange);
        assert!((s.measures.areal_stretch - 1.0).abs() < 1e-12);
        assert!(s.measures.magnitude < 1e-12 && s.measures.effective < 1e-12);
    }
}

#[test]
fn simple_shear_closed_form() {
    let gamma = 0.3;
    let reference = [Point3::new(0.0, 0.0, 0.0), Point3::new(2.0, 0.0, 0.0), Point3::new(0.5, 1.5, 0.0)];
    let current = reference.map(|p| Point3::new(p.x + gamma * p.y, p.y, p.z));
    let s = triangle_strain(&reference, &current, &Vector3::x(), 0).unwrap();
    let e = s.measures.green_lagrange;
    assert!(e[(0, 0)].abs() < 1e-12);
    assert!((e[(0, 1)] - gamma / 2.0).abs() < 1e-12 && (e[(1, 0)] - gamma / 2.0).abs() < 1e-12);
    assert!((e[(1, 1)] - gamma * gamma / 2.0).abs() < 1e-12);
    assert!(e[(2, 2)].abs() < 1e-12, "J = 1 so E33 = 0");
    assert!((s.measures.areal_stretch - 1.0).abs() < 1e-12);
    // sqrt(E:E) = sqrt(2 (γ/2)² + (γ²/2)²); deviator by hand: 0.2152905014161098 for γ = 0.3.
    let magnitude = (2.0 * (gamma / 2.0f64).powi(2) + (gamma * gamma / 2.0).powi(2)).sqrt();
    assert!((s.measures.magnitude - magnitude).abs() < 1e-12);
    assert!((s.measures.effective - 0.215_290_501_416_109_84).abs() < 1e-12);
    // Principal stretches of simple shear: λ1,2 = sqrt(1 + γ²/4) ± γ/2.
    let root = (1.0 + gamma * gamma / 4.0).sqrt();
    assert!((s.measures.principal_stretches[0] - (root + gamma / 2.0)).abs() < 1e-12);
    assert!((s.measures.principal_stretches[1] - (root - gamma / 2.0)).abs() < 1e-12);
}

#[test]
fn isochoric_uniaxial_stretch_effective_strain() {
    // In-plane stretch λ along e1 and none along e2: J = λ, λ3 = 1/λ, a volume-preserving
    // 3D state. E = diag(0.22, 0, −0.152777…) for λ = 1.2; by hand sqrt(E':E') = 0.26501844023114960.
    let l: f64 = 1.2;
    let reference = [Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0)];
    let current = reference.map(|p| Point3::new(l * p.x, p.y, 0.0));
    let s = triangle_strain(&reference, &current, &Vector3::x(), 0).unwrap();
    let p = s.measures.principal_stretches;
    assert!((p[0] * p[1] * p[2] - 1.0).abs() < 1e-12);
    assert!((s.measures.effective - 0.265_018_440_231_149_6).abs() < 1e-12);
    assert!((s.measures.magnitude - 0.267_845_196_676_580_4).abs() < 1e-12);
    assert!((s.measures.areal - 0.2).abs() < 1e-12);
}

#[test]
fn frame_follows_the_given_circumferential_direction() {
    // A shear-free stretch along x seen in a frame whose e1 is rotated by 30° in the plane.
    let reference = [Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0)];
    let current = reference.map(|p| Point3::new(1.5 * p.x, p.y, 0.0));
    let angle = 30f64.to_radians();
    let circ = Vector3::new(angle.cos(), angle.sin(), 0.7); // out-of-plane part is projected away
    let s = triangle_strain(&reference, &current, &circ, 0).unwrap();
    let exx = 0.5 * (1.5f64 * 1.5 - 1.0);
    let e = s.measures.green_lagrange_2d;
    assert!((e[(0, 0)] - exx * angle.cos().powi(2)).abs() < 1e-12);
    assert!((e[(1, 1)] - exx * angle.sin().powi(2)).abs() < 1e-12);
    assert!((e[(0, 1)] + exx * angle.sin() * angle.cos()).abs() < 1e-12);
    assert!((s.frame[2] - Vector3::z()).norm() < 1e-12);
}

/// A smooth non-homogeneous map of the unit square and its exact derivatives.
fn warped(a: f64, b: f64) -> Point3<f64> {
    Point3::new(a + 0.15 * (2.0 * b).sin(), b + 0.2 * a * a, 0.3 * a * b)
}
fn warped_derivatives(a: f64, b: f64) -> (Vector3<f64>, Vector3<f64>) {
    (Vector3::new(1.0, 0.4 * a, 0.3 * b), Vector3::new(0.3 * (2.0 * b).cos(), 1.0, 0.3 * a))
}

#[test]
fn mesh_strain_converges_to_the_continuum_value() {
    let mut errors = Vec::new();
    for n in [4, 8, 16, 32] {
        let (reference, triangles, centroids) = grid(n, &|a, b| Point3::new(a, b, 0.0), 1.0, 1.0);
        let current: Vec<_> = reference.iter().map(|p| warped(p.x, p.y)).collect();
        let circ = vec![Vector3::x(); triangles.len()];
        let strains = triangle_strains(&reference, &current, &triangles, &circ).unwrap();
        let mut worst: f64 = 0.0;
        for (s, &(a, b)) in strains.iter().zip(&centroids) {
            let (xa, xb) = warped_derivatives(a, b);
            let g = Matrix2::new(xa.dot(&xa), xa.dot(&xb), xb.dot(&xa), xb.dot(&xb));
            let exact = strain_from_metrics(&Matrix2::identity(), &g).unwrap();
            worst = worst.max((s.measures.green_lagrange_2d - exact.green_lagrange_2d).norm());
        }
        errors.push(worst);
    }
    for w in errors.windows(2) {
        assert!(w[1] < 0.6 * w[0], "no convergence: {errors:?}");
    }
    assert!(errors[3] < 5e-3, "{errors:?}");
}

#[test]
fn metric_strain_matches_finite_differences_of_the_map() {
    // Central differences of a closed-form map, as the phantom's ground truth uses them.
    let (a, b, h) = (0.37, 0.61, 1e-5);
    let d_a = (warped(a + h, b) - warped(a - h, b)) / (2.0 * h);
    let d_b = (warped(a, b + h) - warped(a, b - h)) / (2.0 * h);
    let g_fd = Matrix2::new(d_a.dot(&d_a), d_a.dot(&d_b), d_b.dot(&d_a), d_b.dot(&d_b));
    let (xa, xb) = warped_derivatives(a, b);
    let g = Matrix2::new(xa.dot(&xa), xa.dot(&xb), xb.dot(&xa), xb.dot(&xb));
    // A sheared, stretched reference parametrisation: G ≠ I.
    let big_g = Matrix2::new(2.0, 0.3, 0.3, 0.5);
    let fd = strain_from_metrics(&big_g, &g_fd).unwrap();
    let exact = strain_from_metrics(&big_g, &g).unwrap();
    assert!((fd.green_lagrange - exact.green_lagrange).norm() < 1e-8);
    // Invariants agree with the mixed tensor G⁻¹g of PHANTOM §2.4.
    let mixed = big_g.try_inverse().unwrap() * g;
    assert!((exact.cauchy_green.trace() - mixed.trace()).abs() < 1e-12);
    assert!((exact.areal_stretch - (g.determinant() / big_g.determinant()).sqrt()).abs() < 1e-12);
}

#[test]
fn degenerate_reference_triangle_is_named() {
    let reference = vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(0.0, 1.0, 0.0),
        Point3::new(2.0, 0.0, 0.0),
    ];
    let triangles = vec![[0, 1, 2], [0, 1, 3]];
    let circ = vec![Vector3::x(); 2];
    let err = triangle_strains(&reference, &reference, &triangles, &circ).unwrap_err();
    assert!(matches!(err, StrainError::DegenerateReference { triangle: 1, .. }), "{err}");
    assert!(err.to_string().contains("triangle 1"));
    let err = triangle_strains(&reference, &reference, &triangles[..1], &[Vector3::z()]).unwrap_err();
    assert!(matches!(err, StrainError::DegenerateDirection { triangle: 0, .. }), "{err}");
    let err = triangle_strains(&reference, &reference[..3], &triangles, &circ).unwrap_err();
    assert!(matches!(err, StrainError::Length { .. }));
}

#[test]
fn area_weighted_statistics_per_group() {
    let reference = [Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0)];
    let stretched = |l: f64| {
        triangle_strain(&reference, &reference.map(|p| Point3::new(l * p.x, p.y, 0.0)), &Vector3::x(), 0)
            .unwrap()
            .measures
    };
    let measures = [stretched(1.1), stretched(1.3), stretched(0.9)];
    let weights = [1.0, 3.0, 2.0];
    let stats = area_weighted_statistics(&measures, &weights, &[1, 1, 3], None).unwrap();
    let group1 = stats.groups[&1];
    assert!((group1.areal.mean - (0.1 + 3.0 * 0.3) / 4.0).abs() < 1e-12);
    assert!((group1.areal.min - 0.1).abs() < 1e-12 && (group1.areal.max - 0.3).abs() < 1e-12);
    assert!((stats.all.areal.mean - (0.1 + 0.9 - 0.2) / 6.0).abs() < 1e-12);
    assert!((stats.all.areal.min + 0.1).abs() < 1e-12);
    let masked = area_weighted_statistics(&measures, &weights, &[1, 1, 3], Some(&[true, false, true])).unwrap();
    assert!((masked.groups[&1].areal.mean - 0.1).abs() < 1e-12);
    let names = BTreeMap::from([(1u16, "LR".to_string()), (3u16, "N".to_string())]);
    let json = serde_json::to_value(stats.by_name(&names)).unwrap();
    for key in ["all", "LR", "N"] {
        for measure in ["areal", "gl_magnitude", "effective"] {
            for field in ["mean", "min", "max"] {
                assert!(json[key][measure][field].is_number(), "{key}.{measure}.{field}");
            }
        }
    }
    let by_label = serde_json::to_value(&stats).unwrap();
    assert!(
        by_label["all"]["areal"]["mean"].is_number() && by_label["3"]["effective"]["min"].is_number(),
        "{by_label}"
    );
    assert!(area_weighted_statistics(&measures, &weights, &[1, 1, 3], Some(&[false; 3])).is_err());
}

#[test]
fn paper_mode_adds_the_steps_and_differs_from_the_composition() {
    // Two successive uniaxial stretches 1.1 then 1.2 along e1: the paper adds the areal
    // strains (0.1 + 0.2 = 0.3) and the tensors (E11 = 0.105 + 0.22); the composition is a
    // stretch of 1.32: areal 0.32, E11 = ½(1.32² − 1) = 0.3712.
    let reference = [Point3::new(0.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0)];
    let stretch = |l: f64, from: &[Point3<f64>; 3]| from.map(|p| Point3::new(l * p.x, p.y, 0.0));
    let middle = stretch(1.1, &reference);
    let last = stretch(1.2, &middle);
    let step1 = triangle_strain(&reference, &middle, &Vector3::x(), 0).unwrap().measures;
    let step2 = triangle_strain(&middle, &last, &Vector3::x(), 0).unwrap().measures;
    let paper = PaperStrain::sum(&step1, &step2);
    assert!((paper.areal - 0.3).abs() < 1e-12);
    assert!((paper.green_lagrange[(0, 0)] - (0.105 + 0.22)).abs() < 1e-12);
    let e33 = 0.5 * (1.0 / (1.1f64 * 1.1) - 1.0) + 0.5 * (1.0 / (1.2f64 * 1.2) - 1.0);
    assert!((paper.green_lagrange[(2, 2)] - e33).abs() < 1e-12);
    let exact = triangle_strain(&reference, &last, &Vector3::x(), 0).unwrap().measures;
    assert!((exact.areal - 0.32).abs() < 1e-12);
    assert!((exact.green_lagrange[(0, 0)] - 0.3712).abs() < 1e-12);
}
