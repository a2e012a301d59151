//! Finite-difference and rigid-motion checks of every element kernel.

use nalgebra::{Rotation3, SMatrix, SVector, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::bending::{BendingReference, EdgeKind};
use crate::material::{Compressibility, LeeSacks};
use crate::membrane::MembraneReference;
use crate::pressure::{pressure_force, pressure_stiffness};

fn random_vec(rng: &mut ChaCha8Rng, s: f64) -> Vector3<f64> {
    Vector3::new(rng.gen_range(-s..s), rng.gen_range(-s..s), rng.gen_range(-s..s))
}

/// Central-difference gradient and Hessian check of f: R^n → (energy, gradient, Hessian).
fn check_derivatives<const N: usize>(
    x0: &SVector<f64, N>,
    f: impl Fn(&SVector<f64, N>) -> (f64, SVector<f64, N>, SMatrix<f64, N, N>),
    h: f64,
    tol: f64,
    what: &str,
) {
    let (_, g0, k0) = f(x0);
    let gscale = g0.norm().max(1e-12);
    let kscale = k0.norm().max(1e-12);
    for i in 0..N {
        let mut xp = *x0;
        xp[i] += h;
        let mut xm = *x0;
        xm[i] -= h;
        let (ep, gp, _) = f(&xp);
        let (em, gm, _) = f(&xm);
        let dg = (ep - em) / (2.0 * h);
        assert!((dg - g0[i]).abs() < tol * gscale, "{what}: gradient[{i}] {} vs FD {dg}", g0[i]);
        let dk = (gp - gm) / (2.0 * h);
        for j in 0..N {
            assert!((dk[j] - k0[(j, i)]).abs() < tol * kscale, "{what}: K[{j},{i}] {} vs FD {}", k0[(j, i)], dk[j]);
        }
    }
}

fn unpack<const M: usize, const N: usize>(x: &SVector<f64, N>) -> [Vector3<f64>; M] {
    std::array::from_fn(|a| Vector3::new(x[3 * a], x[3 * a + 1], x[3 * a + 2]))
}

fn pack<const M: usize, const N: usize>(x: &[Vector3<f64>; M]) -> SVector<f64, N> {
    SVector::from_fn(|i, _| x[i / 3][i % 3])
}

#[test]
fn membrane_gradient_and_tangent_are_exact() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let materials = [
        LeeSacks::default(),
        LeeSacks::incompressible(),
        LeeSacks::neo_hookean(0.5, Compressibility::Compressible { bulk_modulus: 3.0, volumetric: Default::default() }),
    ];
    for m in materials {
        for trial in 0..10 {
            let reference: [Vector3<f64>; 3] =
                [random_vec(&mut rng, 1.0), random_vec(&mut rng, 1.0), random_vec(&mut rng, 1.0)];
            let el = MembraneReference::new(reference).unwrap();
            // Deformed state: rotation + ~8 % random strain of the reference.
            let rot = Rotation3::new(random_vec(&mut rng, 1.5));
            let scale = (reference[1] - reference[0]).norm();
            let current: [Vector3<f64>; 3] =
                std::array::from_fn(|a| rot * reference[a] + random_vec(&mut rng, 0.04 * scale));
            let f = |x: &SVector<f64, 9>| {
                let e = el.evaluate(&m, 1.2, &unpack(x), true).unwrap();
                (e.energy, e.gradient, e.hessian.unwrap())
            };
            check_derivatives(&pack(&current), f, 1e-6 * scale, 2e-6, &format!("membrane {trial}"));
        }
    }
}

#[test]
fn membrane_rigid_motion_is_free() {
    let reference = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.3, 0.1, 0.2), Vector3::new(0.2, 0.9, -0.3)];
    let el = MembraneReference::new(reference).unwrap();
    let rot = Rotation3::new(Vector3::new(0.4, -1.1, 0.7));
    let moved = reference.map(|x| rot * x + Vector3::new(3.0, -2.0, 1.0));
    let e = el.evaluate(&LeeSacks::default(), 1.0, &moved, false).unwrap();
    assert!(e.energy.abs() < 1e-14 && e.gradient.norm() < 1e-12, "{} {}", e.energy, e.gradient.norm());
}

fn random_stencil(rng: &mut ChaCha8Rng) -> [Vector3<f64>; 6] {
    // A gently curved patch: face (q0, q1, q2) and the three vertices across its edges.
    let flat = [[0.0, 0.0], [1.0, 0.0], [0.1, 0.9], [1.1, 1.0], [-0.8, 0.5], [0.6, -0.8]];
    std::array::from_fn(|a| {
        let (u, v) = (flat[a][0] + rng.gen_range(-0.1..0.1), flat[a][1] + rng.gen_range(-0.1..0.1));
        Vector3::new(u, v, 0.15 * u * u - 0.1 * v * v + 0.05 * u * v + rng.gen_range(-0.05..0.05))
    })
}

#[test]
fn bending_gradient_and_hessian_are_exact() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let kinds = [
        [EdgeKind::Interior; 3],
        [EdgeKind::Interior, EdgeKind::Free, EdgeKind::Interior],
        [EdgeKind::Free, EdgeKind::Interior, EdgeKind::Clamped { ghost: Vector3::new(0.1, -0.2, 1.0) }],
        [EdgeKind::Clamped { ghost: Vector3::z() }, EdgeKind::Free, EdgeKind::Free],
        [EdgeKind::Mirror { plane_normal: Vector3::new(0.3, 1.0, 0.1) }, EdgeKind::Interior, EdgeKind::Free],
    ];
    for (case, edges) in kinds.into_iter().enumerate() {
        for _ in 0..5 {
            let reference = random_stencil(&mut rng);
            let el = BendingReference::new(&reference, edges, 1.2, 0.13, 0.067).unwrap();
            let rot = Rotation3::new(random_vec(&mut rng, 1.0));
            let current: [Vector3<f64>; 6] = std::array::from_fn(|a| rot * reference[a] + random_vec(&mut rng, 0.15));
            let f = |x: &SVector<f64, 18>| {
                let e = el.evaluate(&unpack(x), true);
                (e.energy, e.gradient, e.hessian.unwrap())
            };
            check_derivatives(&pack(&current), f, 1e-6, 1e-6, &format!("bending case {case}"));
        }
    }
}

#[test]
fn bending_rigid_motion_is_free_and_reference_is_stress_free() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let reference = random_stencil(&mut rng);
    let el = BendingReference::new(&reference, [EdgeKind::Interior; 3], 1.0, 0.1, 0.05).unwrap();
    let at_rest = el.evaluate(&reference, false);
    assert!(at_rest.energy.abs() < 1e-16 && at_rest.gradient.norm() < 1e-14);
    let rot = Rotation3::new(Vector3::new(-0.3, 0.8, 2.0));
    let moved = reference.map(|x| rot * x + Vector3::new(1.0, 2.0, 3.0));
    let e = el.evaluate(&moved, false);
    assert!(e.energy.abs() < 1e-14 && e.gradient.norm() < 1e-12, "{} {}", e.energy, e.gradient.norm());
}

#[test]
fn pressure_stiffness_is_the_derivative_of_the_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let x: [Vector3<f64>; 3] = std::array::from_fn(|_| random_vec(&mut rng, 2.0));
    let k = pressure_stiffness(0.01, &x);
    let h = 1e-6;
    for i in 0..9 {
        let mut xp = pack::<3, 9>(&x);
        xp[i] += h;
        let mut xm = pack::<3, 9>(&x);
        xm[i] -= h;
        let d = (pressure_force(0.01, &unpack(&xp)) - pressure_force(0.01, &unpack(&xm))) / (2.0 * h);
        for j in 0..9 {
            assert!((d[j] - k[(j, i)]).abs() < 1e-10, "K[{j},{i}]");
        }
    }
    // Total force = −p × area × unit normal.
    let f = pressure_force(0.01, &x);
    let n = (x[1] - x[0]).cross(&(x[2] - x[0]));
    let total = Vector3::new(f[0] + f[3] + f[6], f[1] + f[4] + f[7], f[2] + f[5] + f[8]);
    assert!((total + n * 0.005).norm() < 1e-15);
}
