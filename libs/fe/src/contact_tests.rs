//! Contact: exact derivatives of the pair penalty, and membranes that must stop one thickness
//! apart instead of passing through each other.

use nalgebra::{Point3, SMatrix, SVector, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vt_mesh::{BoundaryTag, TriMesh};

use crate::contact::{closest_region, pair_terms, ContactSettings, Region};
use crate::pressure::pressure_force;
use crate::system::System;
use crate::test_meshes::{disc, rectangle};
use crate::{solve_static, Constraints, Loads, ShellModel, ShellSettings, StaticSettings, MMHG_IN_MPA};

/// Central differences of the energy against the gradient and of the gradient against the Hessian.
fn check_pair(settings: &ContactSettings, x: [Vector3<f64>; 4], what: &str) {
    let f = |x: &SVector<f64, 12>| {
        let xs: [Vector3<f64>; 4] = std::array::from_fn(|a| Vector3::new(x[3 * a], x[3 * a + 1], x[3 * a + 2]));
        let (e, _, g, h) = pair_terms(settings, 0.7, &xs, true).unwrap().expect("pair inside the band");
        (e, g, h.unwrap())
    };
    let x0 = SVector::<f64, 12>::from_fn(|i, _| x[i / 3][i % 3]);
    let (_, g0, k0): (f64, SVector<f64, 12>, SMatrix<f64, 12, 12>) = f(&x0);
    let h = 1e-6;
    for i in 0..12 {
        let (mut xp, mut xm) = (x0, x0);
        xp[i] += h;
        xm[i] -= h;
        let ((ep, gp, _), (em, gm, _)) = (f(&xp), f(&xm));
        let dg = (ep - em) / (2.0 * h);
        assert!((dg - g0[i]).abs() < 1e-6 * g0.norm(), "{what}: gradient[{i}] {} vs FD {dg}", g0[i]);
        let dk = (gp - gm) / (2.0 * h);
        for j in 0..12 {
            assert!((dk[j] - k0[(j, i)]).abs() < 1e-5 * k0.norm(), "{what}: K[{j},{i}] {} vs {}", k0[(j, i)], dk[j]);
        }
    }
    // Translation invariance: the pair forces sum to zero (action = reaction).
    let total: Vector3<f64> = (0..4).map(|a| Vector3::new(g0[3 * a], g0[3 * a + 1], g0[3 * a + 2])).sum();
    assert!(total.norm() < 1e-12 * g0.norm(), "{what}: net pair force {total:?}");
}

#[test]
fn pair_penalty_gradient_and_hessian_are_exact_in_every_region() {
    let settings = ContactSettings { offset: 1.0, band: 1.0, ..ContactSettings::for_thickness(1.0) };
    let tri = [Vector3::new(0.1, -0.2, 0.05), Vector3::new(1.3, 0.1, -0.1), Vector3::new(0.2, 1.1, 0.2)];
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let cases = [
        (Vector3::new(0.5, 0.4, 0.9), Region::Face),
        (Vector3::new(0.8, -0.6, 0.5), Region::Edge(0, 1)),
        (Vector3::new(1.0, 1.0, 0.4), Region::Edge(1, 2)),
        (Vector3::new(-0.5, 0.5, 0.3), Region::Edge(0, 2)),
        (Vector3::new(-0.4, -0.6, 0.5), Region::Vertex(0)),
        (Vector3::new(1.9, 0.0, 0.2), Region::Vertex(1)),
        (Vector3::new(0.1, 1.8, 0.4), Region::Vertex(2)),
    ];
    for (p, region) in cases {
        for trial in 0..3 {
            let jitter =
                |rng: &mut ChaCha8Rng| Vector3::new(rng.gen_range(-0.03..0.03), rng.gen_range(-0.03..0.03), 0.0);
            let x = [p + jitter(&mut rng), tri[0] + jitter(&mut rng), tri[1] + jitter(&mut rng), tri[2]];
            let (found, d) = closest_region(&x[0], &[x[1], x[2], x[3]]);
            assert_eq!(found, region, "case {p:?}");
            assert!(d < settings.activation());
            check_pair(&settings, x, &format!("{region:?} trial {trial}"));
        }
    }
    // Beyond the activation distance the pair contributes nothing.
    let far = [Vector3::new(0.5, 0.4, 2.5), tri[0], tri[1], tri[2]];
    assert!(pair_terms(&settings, 1.0, &far, true).unwrap().is_none());
}

#[test]
fn point_triangle_distance_matches_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..200 {
        let v = |rng: &mut ChaCha8Rng| {
            Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0))
        };
        let (p, t) = (v(&mut rng), [v(&mut rng), v(&mut rng), v(&mut rng)]);
        let (_, d) = closest_region(&p, &t);
        let mut best = f64::INFINITY;
        let n = 200;
        for i in 0..=n {
            for j in 0..=(n - i) {
                let (a, b) = (i as f64 / n as f64, j as f64 / n as f64);
                let q = t[0] + (t[1] - t[0]) * a + (t[2] - t[0]) * b;
                best = best.min((p - q).norm());
            }
        }
        assert!(d <= best + 1e-12 && d > best - 2e-2, "distance {d} vs sampled {best}");
    }
}

/// Both meshes in one, the second as leaflet 2, translated by `shift`, optionally with flipped normals.
fn stack(a: &TriMesh, b: &TriMesh, shift: Vector3<f64>, flip_b: bool) -> TriMesh {
    let offset = a.vertices.len() as u32;
    let mut vertices = a.vertices.clone();
    vertices.extend(b.vertices.iter().map(|p| p + shift));
    let mut tris = a.triangles.clone();
    tris.extend(b.triangles.iter().map(|t| {
        let t = t.map(|v| v + offset);
        if flip_b {
            [t[0], t[2], t[1]]
        } else {
            t
        }
    }));
    let mut mesh = TriMesh::new(vertices, tris, 1).unwrap();
    for (f, l) in mesh.leaflet.iter_mut().enumerate() {
        *l = if f < a.triangles.len() { 1 } else { 2 };
    }
    mesh.boundary = a.boundary.iter().chain(&b.boundary).copied().collect();
    mesh
}

fn contact_settings(contact: Option<ContactSettings>) -> ShellSettings {
    ShellSettings { contact, ..Default::default() }
}

/// Contact force (−∂E_c/∂x) on each vertex at x, from the assembled system with all DOFs free.
fn contact_forces(model: &ShellModel, x: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let mut system = System::new(model, &vec![false; 3 * x.len()]).unwrap();
    let with = model.assemble(&mut system, x, 0.0, false).unwrap().residual;
    let mut bare = model.clone();
    bare.contact = None;
    let without = bare.assemble(&mut system, x, 0.0, false).unwrap().residual;
    (0..x.len()).map(|v| Vector3::from_fn(|c, _| without[3 * v + c] - with[3 * v + c])).collect()
}

#[test]
fn pressed_membranes_stop_one_thickness_apart_and_carry_the_load() {
    // Two clamped discs (R = 10 mm, 3 mm apart) pressed toward each other by 75 mmHg. Alone each
    // would bulge past the mid-plane; with contact the centres stop ξ = h apart.
    let h = 1.2;
    let (r, g0) = (10.0, 3.0);
    let one = disc(6, r);
    let mesh = stack(&one, &one, Vector3::new(0.0, 0.0, -g0), true);
    let n1 = one.vertices.len();
    let contact = ContactSettings::for_thickness(h);
    let p = 75.0 * MMHG_IN_MPA;
    let solve = |model: &ShellModel| {
        let constraints = Constraints::attached_ramped(model, vec![Vector3::zeros(); mesh.vertices.len()]).unwrap();
        // Start from gentle bulges toward each other (a flat membrane has no transverse stiffness).
        let guess: Vec<Vector3<f64>> = model
            .reference_positions()
            .iter()
            .enumerate()
            .map(|(v, q)| {
                let w = 0.5 * (1.0 - q.xy().norm_squared() / (r * r));
                Vector3::new(0.0, 0.0, if v < n1 { -w } else { w })
            })
            .collect();
        let loads = Loads { pressure: p, ..Default::default() };
        solve_static(model, &loads, &constraints, Some(&guess), &StaticSettings::default(), &vt_observe::Silent)
            .unwrap()
    };
    let free = solve(&ShellModel::new(&mesh, contact_settings(None)).unwrap());
    let free_gap = free.positions[0].z - free.positions[n1].z;
    let model = ShellModel::new(&mesh, contact_settings(Some(contact))).unwrap();
    let closed = solve(&model);
    let x = &closed.positions;
    let centre_gap = x[0].z - x[n1].z;
    let min_gap = model.min_contact_distance(x, 2.0 * h).unwrap();
    let forces = contact_forces(&model, x);
    let on_a: Vector3<f64> = forces[..n1].iter().sum();
    let on_b: Vector3<f64> = forces[n1..].iter().sum();
    let pressure_on_a: f64 = model.faces[..one.triangles.len()]
        .iter()
        .map(|f| {
            let tri: [Vector3<f64>; 3] = std::array::from_fn(|s| x[f.stencil[s].unwrap()]);
            let q = pressure_force(p, &tri);
            q[2] + q[5] + q[8]
        })
        .sum();
    let contact_vertices = forces[..n1].iter().filter(|f| f.norm() > 0.0).count();
    println!(
        "discs: free centre gap {free_gap:.4} mm; with contact centre gap {centre_gap:.4}, min gap {min_gap:.4} mm \
         (ξ = {h}), contact force on A {:.5} N (pressure resultant {pressure_on_a:.5} N) on {contact_vertices} \
         vertices, {} steps",
        on_a.z,
        closed.steps.len()
    );
    assert!(free_gap < 0.0, "without contact the discs must pass through each other, gap {free_gap}");
    assert!(min_gap >= 0.95 * h && centre_gap <= contact.activation() + 1e-9, "gap {min_gap}, centre {centre_gap}");
    // The contact carries a real share of the load, equal and opposite on the two discs.
    assert!(on_a.z > 0.2 * pressure_on_a.abs(), "contact force {on_a:?} vs pressure {pressure_on_a}");
    assert!((on_a + on_b).norm() < 1e-9 * on_a.norm());
}

#[test]
fn strip_pressed_against_a_crossing_strip_does_not_pass_through() {
    // Strip A (12 × 2 mm, ends clamped at z = 2) loaded by 150 mmHg toward strip B (2 × 12 mm,
    // crossing below at z = 0, ends clamped). Alone, A's middle sags far below B.
    let h = 1.2;
    let mut a = rectangle(24, 4, 12.0, 2.0, 0.0, false);
    let mut b = rectangle(4, 24, 2.0, 12.0, 0.0, false);
    for (m, along_x) in [(&mut a, true), (&mut b, false)] {
        for (v, p) in m.vertices.iter().enumerate() {
            let s = if along_x { p.x } else { p.y };
            if !(1e-9..=12.0 - 1e-9).contains(&s) {
                m.boundary[v] = BoundaryTag::Attached;
            }
        }
    }
    let shift_a = Vector3::new(0.0, 5.0, 2.0);
    a.vertices.iter_mut().for_each(|p| *p += shift_a);
    let b_shift = Vector3::new(5.0, 0.0, 0.0);
    let mesh = stack(&a, &b, b_shift, false);
    let na = a.vertices.len();
    let middle_a = (0..na).min_by(|&i, &j| {
        let d = |v: usize| (mesh.vertices[v] - Point3::new(6.0, 6.0, 2.0)).norm();
        d(i).total_cmp(&d(j))
    });
    let middle_a = middle_a.unwrap();
    let mut loads = Loads { pressure: 0.0, nodal_forces: vec![Vector3::zeros(); mesh.vertices.len()] };
    let solve = |model: &ShellModel, loads: &Loads| {
        let constraints = Constraints::attached_ramped(model, vec![Vector3::zeros(); mesh.vertices.len()]).unwrap();
        solve_static(model, loads, &constraints, None, &StaticSettings::default(), &vt_observe::Silent)
    };
    // Pressure on A only: dead loads of p × vertex area pointing −z.
    let p = 150.0 * MMHG_IN_MPA;
    let geometry_area = 12.0 * 2.0 / (25.0 * 5.0);
    for f in loads.nodal_forces[..na].iter_mut() {
        *f = Vector3::new(0.0, 0.0, -p * geometry_area);
    }
    let free = solve(&ShellModel::new(&mesh, contact_settings(None)).unwrap(), &loads).unwrap();
    let model = ShellModel::new(&mesh, contact_settings(Some(ContactSettings::for_thickness(h)))).unwrap();
    let pressed = solve(&model, &loads).unwrap();
    let x = &pressed.positions;
    let below_b = |x: &[Vector3<f64>]| {
        // Height of B's surface under A's middle (B is nearly flat across its 2 mm width).
        let under = (na..x.len())
            .min_by(|&i, &j| (x[i].xy() - x[middle_a].xy()).norm().total_cmp(&(x[j].xy() - x[middle_a].xy()).norm()))
            .unwrap();
        x[middle_a].z - x[under].z
    };
    let min_gap = model.min_contact_distance(x, 2.0 * h).unwrap();
    println!(
        "strips: free sag of A's middle {:.3} mm (above B by {:.3}); with contact above B by {:.4} mm, min gap \
         {min_gap:.4} mm, {} steps",
        2.0 - free.positions[middle_a].z,
        below_b(&free.positions),
        below_b(x),
        pressed.steps.len()
    );
    assert!(below_b(&free.positions) < -1.0, "without contact A must pass through B");
    // In contact (inside the activation band), on its own side of B.
    assert!(min_gap >= 0.95 * h && min_gap <= ContactSettings::for_thickness(h).activation(), "min gap {min_gap}");
    assert!(below_b(x) >= 0.95 * h, "A's middle is {} mm above B", below_b(x));
}

/// The disc pair of the static test (4 rings), pressure ramped over 30 ms, generalised-α with
/// full high-frequency damping, to 60 ms. Returns the model and the frames.
fn dynamic_disc_pair() -> (ShellModel, usize, Vec<crate::Frame>) {
    let one = disc(4, 10.0);
    let mesh = stack(&one, &one, Vector3::new(0.0, 0.0, -3.0), true);
    let model = ShellModel::new(&mesh, contact_settings(Some(ContactSettings::for_thickness(1.2)))).unwrap();
    let constraints = Constraints::attached_ramped(&model, vec![Vector3::zeros(); mesh.vertices.len()]).unwrap();
    let p = 75.0 * MMHG_IN_MPA;
    let loads = crate::DynamicLoads { pressure: Box::new(move |t: f64| p * (t / 0.03).min(1.0)) };
    let settings = crate::DynamicSettings {
        end_time: 0.06,
        initial_step: 1e-3,
        max_step: 5e-3,
        integrator: crate::Integrator::GeneralizedAlpha { rho_inf: 0.0 },
        ..Default::default()
    };
    let run = crate::solve_dynamic(&model, &loads, &constraints, None, &settings, &vt_observe::Silent);
    assert!(run.error.is_none(), "{:?}", run.error);
    (model, one.vertices.len(), run.frames)
}

#[test]
fn discs_closing_in_implicit_dynamics_never_interpenetrate() {
    // At every converged step the mid-surfaces stay ≥ 0.95 ξ apart.
    let h = 1.2;
    let (model, n1, frames) = dynamic_disc_pair();
    let gaps: Vec<f64> = frames.iter().filter_map(|f| model.min_contact_distance(&f.positions, 2.0 * h)).collect();
    let min_gap = gaps.iter().copied().fold(f64::INFINITY, f64::min);
    let last = &frames.last().unwrap().positions;
    let centre_gap = last[0].z - last[n1].z;
    let iterations: usize = frames.iter().map(|f| f.iterations).sum();
    println!(
        "dynamic discs: {} steps, {iterations} iterations, {} frames in contact, min gap over all frames \
         {min_gap:.4} mm, final centre gap {centre_gap:.4} mm",
        frames.len(),
        gaps.len()
    );
    assert!(gaps.len() > frames.len() / 3, "the discs must be in contact for much of the run");
    assert!(min_gap >= 0.95 * h, "min gap {min_gap}");
    let activation = ContactSettings::for_thickness(h).activation();
    assert!(centre_gap >= 0.95 * h && centre_gap <= activation + 1e-9, "centre gap {centre_gap}");
}

#[test]
fn contact_runs_do_not_depend_on_the_thread_count() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| dynamic_disc_pair().2)
    };
    let (a, b) = (run(1), run(3));
    assert_eq!(a.len(), b.len());
    for (fa, fb) in a.iter().zip(&b) {
        for (pa, pb) in fa.positions.iter().zip(&fb.positions) {
            assert_eq!(pa.map(f64::to_bits), pb.map(f64::to_bits));
        }
    }
}

/// Closure of the adult TAV phantom (valve frame, axis = z through the origin) from its open
/// mid-surface: the attached vertices move linearly in time to their closed-phantom positions
/// (the phantom's annulus motion), 75 mmHg ramped over 50 ms, generalised-α (ρ∞ = 0) to 0.1 s.
/// Returns the model, the frames and the run's error.
pub(crate) fn phantom_closure(
    phantom: &vt_phantom::Phantom,
    contact: Option<ContactSettings>,
) -> (ShellModel, Vec<crate::Frame>, Option<crate::FeError>) {
    let mesh = &phantom.open_valve_mesh;
    let h = phantom.thickness_mm;
    let model = ShellModel::new(mesh, ShellSettings { thickness: h, contact, ..Default::default() }).unwrap();
    let annulus = phantom.annulus_displacement();
    let ramp = 0.05;
    let constraints = Constraints::attached_ramped(&model, annulus).unwrap();
    let constraints = Constraints {
        displacement: Box::new(move |t, v| (constraints.displacement)((t / ramp).min(1.0), v)),
        ..constraints
    };
    let p = 75.0 * MMHG_IN_MPA;
    let loads = crate::DynamicLoads { pressure: Box::new(move |t: f64| p * (t / ramp).min(1.0)) };
    let settings = crate::DynamicSettings {
        end_time: 0.1,
        initial_step: 1e-3,
        max_step: 5e-3,
        integrator: crate::Integrator::GeneralizedAlpha { rho_inf: 0.0 },
        ..Default::default()
    };
    let run = crate::solve_dynamic(&model, &loads, &constraints, None, &settings, &vt_observe::Silent);
    (model, run.frames, run.error)
}

#[test]
fn phantom_valve_closes_with_its_annulus_motion_and_coapting_leaflets() {
    // Adult TAV phantom, 8 radial intervals (528 triangles). Without contact the leaflets pass
    // through each other; with it they coapt one thickness apart, no triangle folds over, and
    // the free edges reach the valve centre.
    // The systolic root is dilated (3 % at the annulus, 7 % at the STJ), so the annulus
    // contracts on closure.
    use vt_phantom::{Age, MotionSpec, Phantom, PhantomSpec, RadialDilation, ValveType};
    let motion = MotionSpec { open_dilation: Some(RadialDilation { annulus: 0.03, stj: 0.07 }), ..Default::default() };
    let spec = PhantomSpec { radial_intervals: 8, motion, ..PhantomSpec::new(ValveType::Tav, Age::Adult) };
    let phantom = Phantom::build(&spec).unwrap();
    let mesh = &phantom.open_valve_mesh;
    let h = phantom.thickness_mm;
    let contact = ContactSettings::for_thickness(h);
    let probe =
        ShellModel::new(mesh, ShellSettings { thickness: h, contact: Some(contact), ..Default::default() }).unwrap();
    let min_gap = |frames: &[crate::Frame]| {
        frames.iter().filter_map(|f| probe.min_contact_distance(&f.positions, 2.0 * h)).fold(f64::INFINITY, f64::min)
    };
    let (_, free, error) = phantom_closure(&phantom, None);
    assert!(error.is_none(), "{error:?}");
    let (model, closed, error) = phantom_closure(&phantom, Some(contact));
    assert!(error.is_none(), "{error:?}");
    let last = &closed.last().unwrap().positions;
    let axis = (Vector3::zeros(), Vector3::z());
    let metrics = crate::closure_metrics(&model, mesh, last, axis.0, axis.1).unwrap();
    let reference: Vec<Vector3<f64>> = mesh.vertices.iter().map(|p| p.coords).collect();
    let open = crate::closure_metrics(&model, mesh, &reference, axis.0, axis.1).unwrap();
    let truth: Vec<Vector3<f64>> = phantom.closed_valve_mesh.vertices.iter().map(|p| p.coords).collect();
    let target = crate::closure_metrics::free_edge_to_axis(mesh, &truth, axis.0, axis.1);
    // Distance to the phantom's closed mid-surface (same vertex order; informative only).
    let distances: Vec<f64> = last.iter().zip(&truth).map(|(a, b)| (a - b).norm()).collect();
    let mean_distance = distances.iter().sum::<f64>() / distances.len() as f64;
    let max_distance = distances.iter().copied().fold(0.0, f64::max);
    let radius = mesh.vertices.iter().map(|p| p.xy().coords.norm()).fold(0.0, f64::max);
    let annulus_motion = (0..mesh.vertices.len())
        .filter(|&v| mesh.boundary[v] == BoundaryTag::Attached)
        .map(|v| (truth[v] - reference[v]).norm())
        .fold(0.0, f64::max);
    let iterations: usize = closed.iter().map(|f| f.iterations).sum();
    println!(
        "phantom ({} triangles, radius {radius:.2} mm, annulus motion up to {annulus_motion:.3} mm): without contact min gap {:.4} mm; with contact {} steps, \
         {iterations} iterations, min gap over all frames {:.4} mm, {} leaflet–leaflet pairs, coaptation area \
         {:.1} mm² ({:.1} % of {:.1} mm²), {} folded triangles; free edge to axis (mm) open {:?}, closed {:?}, \
         phantom closed {:?}; effective strain mean {:.3} max {:.3}; distance to the \
         phantom's closed mid-surface mean {mean_distance:.3} mm, max {max_distance:.3} mm",
        mesh.triangles.len(),
        min_gap(&free),
        closed.len(),
        min_gap(&closed),
        metrics.coapting_pairs,
        metrics.coaptation_area,
        100.0 * metrics.coaptation_area / model.faces.iter().map(|f| f.membrane.area).sum::<f64>(),
        model.faces.iter().map(|f| f.membrane.area).sum::<f64>(),
        metrics.folded_triangles,
        open.free_edge_to_axis,
        metrics.free_edge_to_axis,
        target,
        metrics.mean_effective_strain,
        metrics.max_effective_strain,
    );
    assert!(min_gap(&free) < 0.5 * h, "without contact the leaflets must meet or cross");
    assert!(min_gap(&closed) >= 0.95 * h, "interpenetration beyond 5 % of the thickness");
    assert!(metrics.coapting_pairs > 0 && metrics.coaptation_area > 0.0, "the leaflets must coapt");
    assert_eq!(metrics.folded_triangles, 0);
    // Every leaflet's free edge reaches the centre (open: far out).
    assert_eq!(metrics.free_edge_to_axis.len(), 3);
    for ((_, closed), (_, open)) in metrics.free_edge_to_axis.iter().zip(&open.free_edge_to_axis) {
        assert!(*open > 0.5 * radius && *closed < 0.25 * radius, "free edge to axis: open {open}, closed {closed}");
    }
}
