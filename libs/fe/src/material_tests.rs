use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn variants() -> Vec<(&'static str, LeeSacks)> {
    let quadratic = LeeSacks {
        compressibility: Compressibility::Compressible { bulk_modulus: 5.0, volumetric: VolumetricModel::Quadratic },
        ..LeeSacks::default()
    };
    vec![
        ("ln2J", LeeSacks::default()),
        ("J-1", quadratic),
        ("incompressible", LeeSacks::incompressible()),
        ("neo-Hookean", LeeSacks::neo_hookean(0.1, Compressibility::Incompressible)),
    ]
}

/// C from the Voigt strain e = (E11, E22, 2 E12).
fn metric(e: &Vector3<f64>) -> Matrix2<f64> {
    Matrix2::new(1.0 + 2.0 * e[0], e[2], e[2], 1.0 + 2.0 * e[1])
}

#[test]
fn stress_free_at_identity() {
    for (name, m) in variants() {
        let r = m.membrane_response(&Matrix2::identity(), None).unwrap();
        assert!(r.stress.norm() < 1e-14, "{name}: S(I) = {:?}", r.stress);
        assert!(r.energy.abs() < 1e-15, "{name}: Ψ(I) = {}", r.energy);
        assert!((r.c33 - 1.0).abs() < 1e-12, "{name}: C33(I) = {}", r.c33);
    }
}

#[test]
fn stress_and_tangent_match_finite_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for (name, m) in variants() {
        for _ in 0..20 {
            let e = Vector3::new(rng.gen_range(-0.08..0.1), rng.gen_range(-0.08..0.1), rng.gen_range(-0.1..0.1));
            let r = m.membrane_response(&metric(&e), None).unwrap();
            let h = 1e-6;
            for k in 0..3 {
                let mut ep = e;
                ep[k] += h;
                let mut em = e;
                em[k] -= h;
                let rp = m.membrane_response(&metric(&ep), None).unwrap();
                let rm = m.membrane_response(&metric(&em), None).unwrap();
                let ds = (rp.energy - rm.energy) / (2.0 * h);
                let scale = r.stress.norm().max(1e-3);
                assert!((ds - r.stress[k]).abs() < 1e-7 * scale, "{name}: S[{k}] {} vs FD {ds}", r.stress[k]);
                let dt = (rp.stress - rm.stress) / (2.0 * h);
                let tscale = r.tangent.norm();
                for i in 0..3 {
                    assert!(
                        (dt[i] - r.tangent[(i, k)]).abs() < 1e-6 * tscale,
                        "{name}: C[{i}{k}] {} vs FD {}",
                        r.tangent[(i, k)],
                        dt[i]
                    );
                }
            }
        }
    }
}

#[test]
fn plane_stress_condition_holds() {
    // C33 satisfies S33 = 0: a perturbed C33 raises the 3D energy (it is the minimiser).
    let m = LeeSacks::default();
    let c = metric(&Vector3::new(0.07, 0.02, 0.03));
    let r = m.membrane_response(&c, None).unwrap();
    let Compressibility::Compressible { bulk_modulus: k, volumetric } = m.compressibility else { unreachable!() };
    let energy3d =
        |c33: f64| m.invariant_derivatives(m.c0, k, volumetric, c.trace() + c33, (c.determinant() * c33).sqrt()).psi;
    let h = 1e-6;
    let slope = (energy3d(r.c33 + h) - energy3d(r.c33 - h)) / (2.0 * h);
    assert!(slope.abs() < 1e-9, "∂Ψ/∂C33 = {slope}");
    assert!((r.energy - energy3d(r.c33)).abs() < 1e-15);
}

/// Cauchy σ11 = σ22 [kPa] and λ3 under equibiaxial stretch λ.
fn equibiaxial(m: &LeeSacks, lambda: f64) -> (f64, f64) {
    let c = Matrix2::identity() * (lambda * lambda);
    let r = m.membrane_response(&c, None).unwrap();
    let l3 = r.c33.sqrt();
    (lambda * lambda * r.stress[0] / (lambda * lambda * l3) * 1000.0, l3)
}

/// Nominal P11 [kPa] and λ2 under uniaxial membrane tension λ1 (S22 = 0 by bisection).
fn uniaxial(m: &LeeSacks, l1: f64) -> (f64, f64) {
    let s22 = |l2: f64| m.membrane_response(&Matrix2::new(l1 * l1, 0.0, 0.0, l2 * l2), None).unwrap().stress[1];
    let (mut lo, mut hi) = (0.5, 1.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if s22(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let l2 = 0.5 * (lo + hi);
    let r = m.membrane_response(&Matrix2::new(l1 * l1, 0.0, 0.0, l2 * l2), None).unwrap();
    (l1 * r.stress[0] * 1000.0, l2)
}

#[test]
fn membrane_tables_of_fe_notes() {
    let quadratic = LeeSacks {
        compressibility: Compressibility::Compressible { bulk_modulus: 5.0, volumetric: VolumetricModel::Quadratic },
        ..LeeSacks::default()
    };
    let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol * b.abs();
    // Equibiaxial (FE_NOTES §4.1).
    let (s, l3) = equibiaxial(&LeeSacks::default(), 1.10);
    assert!(close(s, 92.1043, 1e-5) && close(l3, 0.83679, 1e-5), "ln2J 1.10: {s} {l3}");
    let (s, _) = equibiaxial(&LeeSacks::default(), 1.02);
    assert!(close(s, 8.1272, 1e-4), "ln2J 1.02: {s}");
    let (s, l3) = equibiaxial(&LeeSacks::default(), 1.20);
    assert!(close(s, 811.1770, 1e-5) && close(l3, 0.78472, 1e-4), "ln2J 1.20: {s} {l3}");
    let (s, _) = equibiaxial(&quadratic, 1.15);
    assert!(close(s, 341.3292, 1e-5), "J-1 1.15: {s}");
    let (s, _) = equibiaxial(&LeeSacks::incompressible(), 1.10);
    assert!(close(s, 106.9286, 1e-5), "incompressible 1.10: {s}");
    // Uniaxial.
    let (p, l2) = uniaxial(&LeeSacks::default(), 1.10);
    assert!(close(p, 25.2675, 1e-5) && close(l2, 0.95435, 1e-5), "ln2J uniaxial 1.10: {p} {l2}");
    let (p, _) = uniaxial(&LeeSacks::default(), 1.30);
    assert!(close(p, 538.3216, 1e-5), "ln2J uniaxial 1.30: {p}");
    let (p, _) = uniaxial(&quadratic, 1.30);
    assert!(close(p, 550.9647, 1e-5), "J-1 uniaxial 1.30: {p}");
    let (p, l2) = uniaxial(&LeeSacks::incompressible(), 1.05);
    assert!(close(p, 10.5256, 1e-5) && close(l2, 0.97590, 1e-5), "incompressible uniaxial 1.05: {p} {l2}");
}

#[test]
fn tangent_scale_changes_only_the_tangent() {
    let m = LeeSacks::default();
    let scaled = LeeSacks { tangent_scale: 20.0, ..m };
    let c = metric(&Vector3::new(0.05, 0.01, 0.02));
    let a = m.membrane_response(&c, None).unwrap();
    let b = scaled.membrane_response(&c, None).unwrap();
    assert_eq!(a.energy, b.energy);
    assert_eq!(a.stress, b.stress);
    assert!(b.tangent[(2, 2)] > 5.0 * a.tangent[(2, 2)]);
}

#[test]
fn small_strain_moduli() {
    // μ = c0; plane-stress λ_ps = 2μ ν/(1−ν) with ν = (3k−2μ)/(2(3k+μ)).
    let m = LeeSacks::default();
    let (lam, mu) = m.plane_stress_lame().unwrap();
    let nu = (3.0 * 5.0 - 2.0 * 0.067) / (2.0 * (3.0 * 5.0 + 0.067));
    assert!((mu - 0.067).abs() < 1e-12);
    assert!((lam - 2.0 * mu * nu / (1.0 - nu)).abs() < 1e-9 * lam, "λ_ps = {lam}");
    let (lam, mu) = LeeSacks::incompressible().plane_stress_lame().unwrap();
    assert!((lam - 2.0 * 0.067).abs() < 1e-12 && (mu - 0.067).abs() < 1e-12);
}

#[test]
fn rejects_inverted_metric_and_bad_parameters() {
    let m = LeeSacks::default();
    assert!(matches!(
        m.membrane_response(&Matrix2::new(1.0, 2.0, 2.0, 1.0), None),
        Err(MaterialError::NotPositiveDefinite { .. })
    ));
    assert!(LeeSacks { c0: -1.0, ..m }.validate().is_err());
    assert!(m.validate().is_ok());
}
