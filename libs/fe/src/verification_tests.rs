//! Verification problems of FE_NOTES §4 solved with the static solver.

use std::f64::consts::PI;

use nalgebra::Vector3;
use vt_mesh::BoundaryTag;

use crate::material::{Compressibility, LeeSacks, VolumetricModel, MMHG_IN_MPA};
use crate::test_meshes::{disc, rectangle, sphere_octant};
use crate::{solve_static, Constraints, Loads, ShellModel, ShellSettings, StaticSettings};

#[test]
fn membrane_patch_test_gives_uniform_strain() {
    let mesh = rectangle(6, 5, 3.0, 2.5, 0.2, true);
    let model = ShellModel::new(&mesh, ShellSettings::default()).unwrap();
    let lambda = 1.1;
    let on_edge = |p: &Vector3<f64>| {
        p.x.abs() < 1e-12 || p.y.abs() < 1e-12 || (p.x - 3.0).abs() < 1e-12 || (p.y - 2.5).abs() < 1e-12
    };
    let reference = model.reference_positions().to_vec();
    let fixed = reference.iter().map(|p| if on_edge(p) { [true; 3] } else { [false, false, true] }).collect();
    let refs = reference.clone();
    let constraints = Constraints {
        fixed,
        displacement: Box::new(move |t, v| Vector3::new(refs[v].x, refs[v].y, 0.0) * ((lambda - 1.0) * t)),
    };
    let sol = solve_static(
        &model,
        &Loads::default(),
        &constraints,
        None,
        &StaticSettings { initial_steps: 2, ..Default::default() },
        &vt_observe::Silent,
    )
    .unwrap();
    let max_err = sol
        .positions
        .iter()
        .zip(&reference)
        .map(|(x, p)| (x - Vector3::new(p.x, p.y, 0.0) * lambda).norm())
        .fold(0.0, f64::max);
    assert!(max_err < 1e-9, "interior vertices off the affine map by {max_err}");
    let c33 =
        LeeSacks::default().membrane_response(&(nalgebra::Matrix2::identity() * (lambda * lambda)), None).unwrap().c33;
    let e = (lambda * lambda - 1.0) / 2.0;
    for s in model.face_states(&sol.positions).unwrap() {
        let g = s.green_lagrange;
        assert!((g[(0, 0)] - e).abs() < 1e-9 && (g[(1, 1)] - e).abs() < 1e-9 && g[(0, 1)].abs() < 1e-9);
        assert!((g[(2, 2)] - (c33 - 1.0) / 2.0).abs() < 1e-9);
        assert!((s.areal_stretch - lambda * lambda).abs() < 1e-9);
    }
}

/// Bending energy of the interior faces (all three edges shared) when the flat unit square
/// is mapped by `map`, and their reference area.
fn interior_bending_energy(
    map: impl Fn(f64, f64) -> Vector3<f64>,
    thickness: f64,
    jitter: f64,
    alternating: bool,
) -> (f64, f64) {
    let mesh = rectangle(12, 12, 1.0, 1.0, jitter, alternating);
    let material = LeeSacks::neo_hookean(1.0, Compressibility::Incompressible);
    let settings = ShellSettings { thickness, material, ..Default::default() };
    let bent = ShellModel::new(&mesh, settings).unwrap();
    let flat = ShellModel::new(&mesh, ShellSettings { bending: false, ..settings }).unwrap();
    let x: Vec<Vector3<f64>> = bent.reference.iter().map(|p| map(p.x, p.y)).collect();
    let tb = bent.face_terms(&x, 0.0, None).unwrap();
    let tm = flat.face_terms(&x, 0.0, None).unwrap();
    let (mut energy, mut area) = (0.0, 0.0);
    for (f, face) in bent.faces.iter().enumerate() {
        if face.stencil.iter().all(|s| s.is_some()) {
            energy += tb[f].energy - tm[f].energy;
            area += face.membrane.area;
        }
    }
    (energy, area)
}

fn cylinder_map(r: f64) -> impl Fn(f64, f64) -> Vector3<f64> {
    move |x, y| Vector3::new(r * (x / r).sin(), y, r * (1.0 - (x / r).cos()))
}

/// Azimuthal-equidistant map of the unit square (centred) onto a sphere of radius r.
fn sphere_map(r: f64) -> impl Fn(f64, f64) -> Vector3<f64> {
    move |x, y| {
        let p = nalgebra::Vector2::new(x - 0.5, y - 0.5);
        let rho = p.norm().max(1e-300);
        let phi = rho / r;
        Vector3::new(r * phi.sin() * p.x / rho, r * phi.sin() * p.y / rho, r * (1.0 - phi.cos()))
    }
}

#[test]
fn bending_energy_of_cylinder_and_sphere() {
    // Incompressible neo-Hookean, μ = 1: D = μ h³ / 3, ν = 1/2. Regular mesh.
    let (h, r) = (0.1, 10.0);
    let d = h * h * h / 3.0;
    let (e, a) = interior_bending_energy(cylinder_map(r), h, 0.0, true);
    let exact = 0.5 * d / (r * r) * a;
    println!("cylinder R = {r}: bending energy {e:.6e}, exact D/2 κ² A = {exact:.6e}, ratio {:.5}", e / exact);
    assert!((e / exact - 1.0).abs() < 1e-3);
    let (e, a) = interior_bending_energy(sphere_map(r), h, 0.0, true);
    let exact = d * 1.5 / (r * r) * a;
    println!("sphere R = {r}: bending energy {e:.6e}, exact D(1+ν)κ² A = {exact:.6e}, ratio {:.5}", e / exact);
    assert!((e / exact - 1.0).abs() < 2e-3);
}

#[test]
fn bending_energy_on_an_irregular_mesh_is_biased() {
    // Known limitation of the averaged mid-edge normal: on a jittered mesh (vertices moved by
    // up to 25 % of the cell) the bending energy of a cylinder is overestimated. This guards the
    // measured bias (about +19 % cylinder) so that a change of the scheme is noticed.
    let (h, r) = (0.1, 10.0);
    let d = h * h * h / 3.0;
    let (e, a) = interior_bending_energy(cylinder_map(r), h, 0.25, true);
    let ratio = e / (0.5 * d / (r * r) * a);
    let (e, a) = interior_bending_energy(sphere_map(r), h, 0.25, true);
    let ratio_sphere = e / (d * 1.5 / (r * r) * a);
    println!("jittered mesh: cylinder energy ratio {ratio:.4}, sphere {ratio_sphere:.4}");
    assert!(ratio > 1.0 && ratio < 1.3, "cylinder ratio {ratio}");
    assert!(ratio_sphere > 0.8 && ratio_sphere < 1.3, "sphere ratio {ratio_sphere}");
}

fn roll_strip(lambda: f64) {
    // Sze et al.: L = 12, b = 1, t = 0.1, E = 1.2e6, ν = 0 (D b = 100). Both ends are held on
    // the circle of curvature κ = 2πλ/L (two vertex columns each: clamped root, prescribed end
    // rotation); the free strip in between must follow the circle.
    let (l, b, t) = (12.0, 1.0, 0.1);
    let (nx, ny) = (48, 4);
    let mesh = rectangle(nx, ny, l, b, 0.0, false);
    let mu = 0.6e6;
    let material = LeeSacks::neo_hookean(
        mu,
        Compressibility::Compressible { bulk_modulus: 2.0 * mu / 3.0, volumetric: VolumetricModel::LogSquared },
    );
    let model = ShellModel::new(&mesh, ShellSettings { thickness: t, material, ..Default::default() }).unwrap();
    let dx = l / nx as f64;
    let circle = move |s: f64, y: f64, kappa: f64| {
        if kappa.abs() < 1e-14 {
            Vector3::new(s, y, 0.0)
        } else {
            Vector3::new((kappa * s).sin() / kappa, y, (1.0 - (kappa * s).cos()) / kappa)
        }
    };
    let reference = model.reference_positions().to_vec();
    let refs = reference.clone();
    let fixed = reference.iter().map(|p| [p.x < 1.5 * dx || p.x > l - 1.5 * dx; 3]).collect();
    let constraints = Constraints {
        fixed,
        displacement: Box::new(move |tl, v| circle(refs[v].x, refs[v].y, 2.0 * PI * lambda * tl / l) - refs[v]),
    };
    let sol = solve_static(
        &model,
        &Loads::default(),
        &constraints,
        None,
        &StaticSettings { initial_steps: 8, ..Default::default() },
        &vt_observe::Silent,
    )
    .unwrap();
    let kappa = 2.0 * PI * lambda / l;
    let radius = 1.0 / kappa;
    let centre = |y: f64| Vector3::new(0.0, y, radius);
    let dev = sol.positions.iter().map(|x| ((x - centre(x.y)).xz().norm() - radius).abs()).fold(0.0, f64::max);
    let mid: Vec<_> = reference.iter().zip(&sol.positions).filter(|(p, _)| (p.x - l / 2.0).abs() < 1e-9).collect();
    let exact_mid = circle(l / 2.0, 0.0, kappa);
    let mid_err = mid.iter().map(|(_, x)| (x.xz() - exact_mid.xz()).norm()).fold(0.0, f64::max);
    let energy = sol.steps.last().unwrap().energy;
    let exact_energy = 0.5 * 100.0 * kappa * kappa * l;
    println!(
        "cantilever λ = {lambda}: max radial deviation {dev:.3e} (R = {radius:.4}), midpoint error {mid_err:.3e} \
         (exact u_x = {:.4}, u_z = {:.4}), energy {energy:.5} vs EIκ²L/2 = {exact_energy:.5}, steps {}",
        exact_mid.x - l / 2.0,
        exact_mid.z,
        sol.steps.len()
    );
    assert!(dev < 2e-3 * radius, "radial deviation {dev}");
    assert!(mid_err < 5e-3 * radius, "midpoint error {mid_err}");
    // Free long edges are moment free by condensation, which relaxes some boundary faces.
    assert!((energy / exact_energy - 1.0).abs() < 0.03, "energy {energy} vs {exact_energy}");
}

#[test]
fn cantilever_strip_rolls_into_the_exact_circle() {
    roll_strip(0.5);
    roll_strip(1.0);
}

/// Centre deflection of the clamped flat disc (A = 10 mm) under follower pressure.
fn disc_deflection(rings: usize, thickness: f64, p_mmhg: f64, material: LeeSacks, bending: bool) -> (f64, f64) {
    let mesh = disc(rings, 10.0);
    let annulus =
        if std::env::var("HINGE").is_ok() { crate::AnnulusSupport::Hinged } else { crate::AnnulusSupport::Clamped };
    let settings = ShellSettings { thickness, material, bending, annulus, contact: None };
    let model = ShellModel::new(&mesh, settings).unwrap();
    let constraints = Constraints::attached_ramped(&model, vec![Vector3::zeros(); mesh.vertices.len()]).unwrap();
    // Start from a shallow paraboloid: a flat membrane has no transverse stiffness.
    let guess: Vec<Vector3<f64>> = model
        .reference_positions()
        .iter()
        .map(|p| Vector3::new(0.0, 0.0, -2.0 * (1.0 - p.xy().norm_squared() / 100.0)))
        .collect();
    let sol = solve_static(
        &model,
        &Loads { pressure: p_mmhg * MMHG_IN_MPA, ..Default::default() },
        &constraints,
        Some(&guess),
        &StaticSettings { initial_steps: 4, ..Default::default() },
        &vt_observe::Silent,
    )
    .unwrap();
    let w0 = -sol.positions[0].z;
    // Pole stretch from the faces around the centre (areal stretch = λ0²).
    let states = model.face_states(&sol.positions).unwrap();
    let centre_faces: Vec<f64> = mesh
        .triangles
        .iter()
        .zip(&states)
        .filter(|(t, _)| t.contains(&0))
        .map(|(_, s)| s.areal_stretch.sqrt())
        .collect();
    (w0, centre_faces.iter().sum::<f64>() / centre_faces.len() as f64)
}

#[test]
fn pressurised_flat_membrane_matches_the_axisymmetric_solution() {
    // FE_NOTES §4.3: FEBio-uncoupled Lee–Sacks (½k ln²J), A = 10, H = 1.2, 75 mmHg, membrane:
    // w0 = 3.9575 mm, λ0 = 1.09547.
    let mut results = Vec::new();
    for rings in [8, 16] {
        let (w0, l0) = disc_deflection(rings, 1.2, 75.0, LeeSacks::default(), false);
        println!(
            "disc membrane, {rings} rings ({} triangles): w0 = {w0:.4} mm (ref 3.9575), λ0 ≈ {l0:.5} (ref 1.09547)",
            6 * rings * rings
        );
        results.push(w0);
    }
    let fine = results[1];
    assert!((fine / 3.9575 - 1.0).abs() < 0.005, "w0 = {fine}");
    // Converges toward the reference under refinement.
    assert!((results[1] - 3.9575).abs() < (results[0] - 3.9575).abs());
}

#[test]
fn neo_hookean_balloon_follows_the_analytical_curve() {
    // FE_NOTES §4.2: incompressible neo-Hookean thin sphere, P R/(μ H) = 2 (λ⁻¹ − λ⁻⁷).
    let (r, h, mu) = (10.0, 0.05, 1.0);
    let mesh = sphere_octant(20, r);
    let material = LeeSacks::neo_hookean(mu, Compressibility::Incompressible);
    let model =
        ShellModel::new(&mesh, ShellSettings { thickness: h, material, bending: false, ..Default::default() }).unwrap();
    let fixed: Vec<[bool; 3]> =
        model.reference_positions().iter().map(|p| [p.x.abs() < 1e-9, p.y.abs() < 1e-9, p.z.abs() < 1e-9]).collect();
    let constraints = Constraints { fixed, displacement: Box::new(|_, _| Vector3::zeros()) };
    for lambda in [1.1f64, 1.3] {
        let p = mu * h / r * 2.0 * (1.0 / lambda - lambda.powi(-7));
        let sol = solve_static(
            &model,
            &Loads { pressure: p, ..Default::default() },
            &constraints,
            None,
            &StaticSettings { initial_steps: 5, ..Default::default() },
            &vt_observe::Silent,
        )
        .unwrap();
        let radii: Vec<f64> = sol.positions.iter().map(|x| x.norm() / r).collect();
        let mean = radii.iter().sum::<f64>() / radii.len() as f64;
        let spread = radii.iter().fold(0.0f64, |m, v| m.max((v - mean).abs()));
        println!("balloon P = {p:.6}: mean r/R = {mean:.5} (exact {lambda}), spread {spread:.2e}");
        let tol = if lambda < 1.2 { 1e-3 } else { 5e-3 };
        assert!((mean / lambda - 1.0).abs() < tol, "λ = {mean} vs {lambda}");
    }
}

#[test]
fn rejects_bad_input() {
    let mut mesh = disc(2, 1.0);
    assert!(ShellModel::new(&mesh, ShellSettings { thickness: 0.0, ..Default::default() }).is_err());
    mesh.triangles[0].swap(1, 2);
    assert!(matches!(ShellModel::new(&mesh, ShellSettings::default()), Err(crate::FeError::Mesh(_))));
    let mesh = disc(2, 1.0);
    let model = ShellModel::new(&mesh, ShellSettings::default()).unwrap();
    assert!(Constraints::attached_ramped(&model, vec![]).is_err());
    assert_eq!(model.boundary().iter().filter(|&&b| b == BoundaryTag::Attached).count(), 12);
}

/// The linear benchmark is run with a small fraction of its load (w ≈ 0.01 t), then scaled.
const LINEAR_SCALE: f64 = 1e-2;

/// Scordelis–Lo roof (quarter model, n × n): vertical deflection at the midpoint of the free edge.
fn scordelis_lo(n: usize) -> f64 {
    let (r, half_length, half_angle, t) = (25.0, 25.0, 40f64.to_radians(), 0.25);
    // Parameter grid (φ along the arc from the crown, y along the axis from mid-span).
    let mut mesh = rectangle(n, n, half_angle, half_length, 0.0, false);
    mesh.boundary.fill(BoundaryTag::Interior);
    for p in mesh.vertices.iter_mut() {
        let (phi, y) = (p.x, p.y);
        *p = nalgebra::Point3::new(r * phi.sin(), y, r * phi.cos());
    }
    // Normals: the parameter rectangle's +z maps to −radial; the roof is loaded by dead weight only.
    let mu = 4.32e8 / 2.0;
    let material = LeeSacks::neo_hookean(
        mu,
        Compressibility::Compressible { bulk_modulus: 2.0 * mu / 3.0, volumetric: VolumetricModel::LogSquared },
    );
    // Symmetry lines: mirrored ghost neighbours; diaphragm hinged (moment free).
    let settings = ShellSettings { thickness: t, material, ..Default::default() };
    let planes = [
        crate::SymmetryPlane { point: Vector3::zeros(), normal: Vector3::x() },
        crate::SymmetryPlane { point: Vector3::zeros(), normal: Vector3::y() },
    ];
    let model = ShellModel::with_symmetry(&mesh, settings, &planes).unwrap();
    let fixed: Vec<[bool; 3]> = mesh
        .vertices
        .iter()
        .map(|p| {
            let diaphragm = (p.y - half_length).abs() < 1e-9;
            [p.x.abs() < 1e-9 || diaphragm, p.y.abs() < 1e-9, diaphragm]
        })
        .collect();
    let constraints = Constraints { fixed, displacement: Box::new(|_, _| Vector3::zeros()) };
    // Self-weight 90 per unit area, lumped a third of each triangle's area per vertex.
    let mut nodal = vec![Vector3::zeros(); mesh.vertices.len()];
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|v| mesh.vertices[v as usize].coords);
        let area = 0.5 * (b - a).cross(&(c - a)).norm();
        for &v in t {
            nodal[v as usize].z -= LINEAR_SCALE * 90.0 * area / 3.0;
        }
    }
    let loads = Loads { pressure: 0.0, nodal_forces: nodal };
    let sol = solve_static(
        &model,
        &loads,
        &constraints,
        None,
        &StaticSettings { initial_steps: 1, ..Default::default() },
        &vt_observe::Silent,
    )
    .unwrap();
    let corner =
        mesh.vertices.iter().position(|p| (p.x - r * half_angle.sin()).abs() < 1e-9 && p.y.abs() < 1e-9).unwrap();
    -(sol.positions[corner].z - mesh.vertices[corner].z) / LINEAR_SCALE
}

#[test]
fn scordelis_lo_roof_converges_to_the_reference() {
    let w: Vec<f64> = [8, 16, 32].iter().map(|&n| scordelis_lo(n)).collect();
    println!(
        "Scordelis–Lo free-edge midpoint deflection: n = 8: {:.4}, 16: {:.4}, 32: {:.4} (reference 0.3024)",
        w[0], w[1], w[2]
    );
    assert!((w[2] / 0.3024 - 1.0).abs() < 0.03);
    assert!((w[2] - 0.3024).abs() < (w[0] - 0.3024).abs());
}

#[test]
fn simply_supported_plate_matches_navier() {
    // Square plate a = 1, uniform load q, hinged edges: w_centre = 0.00406 q a⁴ / D.
    let mut w = Vec::new();
    for n in [8, 16] {
        let mesh = rectangle(n, n, 1.0, 1.0, 0.0, false);
        let mu = 0.5e6;
        let material = LeeSacks::neo_hookean(
            mu,
            Compressibility::Compressible { bulk_modulus: 2.0 * mu / 3.0, volumetric: VolumetricModel::LogSquared },
        );
        let t = 0.01;
        let model = ShellModel::new(&mesh, ShellSettings { thickness: t, material, ..Default::default() }).unwrap();
        let on_edge = |p: &nalgebra::Point3<f64>| {
            p.x.abs() < 1e-9 || p.y.abs() < 1e-9 || (p.x - 1.0).abs() < 1e-9 || (p.y - 1.0).abs() < 1e-9
        };
        let fixed = mesh.vertices.iter().map(|p| [on_edge(p); 3]).collect();
        let constraints = Constraints { fixed, displacement: Box::new(|_, _| Vector3::zeros()) };
        let q = 1e-6;
        let settings = StaticSettings { initial_steps: 1, absolute_residual: 1e-9, ..Default::default() };
        let sol = solve_static(
            &model,
            &Loads { pressure: q, ..Default::default() },
            &constraints,
            None,
            &settings,
            &vt_observe::Silent,
        )
        .unwrap();
        let c = mesh.vertices.iter().position(|p| (p.x - 0.5).abs() < 1e-9 && (p.y - 0.5).abs() < 1e-9).unwrap();
        w.push(-sol.positions[c].z);
    }
    let exact = 0.00406 * 1e-6 / (1e6 * 1e-6 / 12.0);
    println!("SS plate centre deflection: n = 8: {:.5e}, n = 16: {:.5e}, Navier {exact:.5e}", w[0], w[1]);
    assert!((w[1] / exact - 1.0).abs() < 0.02);
    assert!((w[1] - exact).abs() < (w[0] - exact).abs());
}

#[test]
fn twist_needs_parallelogram_meshes() {
    let (h, r) = (0.1, 10.0);
    let d = h * h * h / 3.0;
    let rotated_cylinder = |deg: f64| {
        let (c, s) = (deg.to_radians().cos(), deg.to_radians().sin());
        move |x: f64, y: f64| {
            let (u, w) = (c * x + s * y, -s * x + c * y);
            let p = Vector3::new(r * (u / r).sin(), w, r * (1.0 - (u / r).cos()));
            Vector3::new(c * p.x - s * p.y, s * p.x + c * p.y, p.z)
        }
    };
    for deg in [30.0, 45.0] {
        let (e, a) = interior_bending_energy(rotated_cylinder(deg), h, 0.0, false);
        let uniform = e / (0.5 * d / (r * r) * a);
        let (e, a) = interior_bending_energy(rotated_cylinder(deg), h, 0.0, true);
        let union_jack = e / (0.5 * d / (r * r) * a);
        println!(
            "cylinder at {deg}° to the grid: energy ratio uniform diagonals {uniform:.5}, alternating {union_jack:.5}"
        );
        assert!((uniform - 1.0).abs() < 1e-3);
        assert!(union_jack > 1.4);
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| disc_deflection(6, 1.2, 75.0, LeeSacks::default(), true))
    };
    let (a, b) = (run(1), run(4));
    assert_eq!(a.0.to_bits(), b.0.to_bits());
    assert_eq!(a.1.to_bits(), b.1.to_bits());
}

#[test]
fn clamped_disc_with_bending_next_to_febio() {
    // FEBio tri3 elastic-shell, same law and load, 12 rings (864 elements): 3.4558 mm; 24 rings:
    // 3.4851 mm (FE_NOTES §1.9). A KL shell and FEBio's solid shell differ in transverse shear,
    // thickness locking and in where the nodes sit (FEBio: front face).
    let (membrane, _) = disc_deflection(12, 1.2, 75.0, LeeSacks::default(), false);
    let (w0, _) = disc_deflection(12, 1.2, 75.0, LeeSacks::default(), true);
    println!("disc 12 rings, 75 mmHg: membrane w0 = {membrane:.4} mm, clamped KL shell {w0:.4} mm (FEBio tri3 3.4558)");
    // The KL bending boundary layer (width √(D/T) ≈ 0.7 mm) removes well under 5 % of the
    // membrane deflection; FEBio's solid-shell tri3 removes 13 % (see the crate docs).
    assert!(w0 < membrane && w0 > 0.97 * membrane, "w0 = {w0}, membrane {membrane}");
}

/// Centre deflection of the disc (A = 10, h = 1.2, default Lee–Sacks) under a tiny pressure.
fn linear_disc(rings: usize, annulus: crate::AnnulusSupport, q: f64) -> f64 {
    let mesh = disc(rings, 10.0);
    let settings =
        ShellSettings { thickness: 1.2, material: LeeSacks::default(), bending: true, annulus, contact: None };
    let model = ShellModel::new(&mesh, settings).unwrap();
    let constraints = Constraints::attached_ramped(&model, vec![Vector3::zeros(); mesh.vertices.len()]).unwrap();
    let st = StaticSettings { initial_steps: 1, absolute_residual: 1e-14, ..Default::default() };
    let sol = solve_static(
        &model,
        &Loads { pressure: q, ..Default::default() },
        &constraints,
        None,
        &st,
        &vt_observe::Silent,
    )
    .unwrap();
    -sol.positions[0].z
}

#[test]
fn circular_plate_clamped_and_hinged_match_kirchhoff() {
    // Linear Kirchhoff plate: w0 = q a⁴/(64 D) clamped, (5+ν)/(1+ν) times that hinged.
    let q = 1e-7;
    let (lam, mu) = LeeSacks::default().plane_stress_lame().unwrap();
    let d = 1.2f64.powi(3) / 12.0 * (lam + 2.0 * mu);
    let nu = lam / (lam + 2.0 * mu);
    let clamped_exact = q * 1e4 / (64.0 * d);
    let hinged_exact = clamped_exact * (5.0 + nu) / (1.0 + nu);
    let clamped = linear_disc(12, crate::AnnulusSupport::Clamped, q);
    let hinged = linear_disc(12, crate::AnnulusSupport::Hinged, q);
    println!(
        "circular plate, 12 rings: clamped w0 = {clamped:.5e} (exact {clamped_exact:.5e}), hinged {hinged:.5e} (exact {hinged_exact:.5e})"
    );
    assert!((clamped / clamped_exact - 1.0).abs() < 0.03);
    assert!((hinged / hinged_exact - 1.0).abs() < 0.05);
}
