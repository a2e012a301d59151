//! Implicit dynamics: energy conservation and period of a plate mode, numerical dissipation,
//! the quasi-static limit and divergence reporting.

use std::f64::consts::PI;

use nalgebra::Vector3;

use crate::material::{Compressibility, LeeSacks, VolumetricModel, MMHG_IN_MPA};
use crate::test_meshes::{disc, rectangle};
use crate::{
    solve_dynamic, solve_static, Constraints, DynamicLoads, DynamicSettings, Integrator, Loads, ShellModel,
    ShellSettings, StaticSettings,
};

/// Hinged square plate (a = 1, t = 0.01, E = 1e6, ν = 0, ρ = 1e-3) started with the velocity
/// of its (1,1) mode. Returns (period estimate, E_end / E_0, ω_exact).
fn plate_vibration(integrator: Integrator, steps_per_period: f64, periods: f64) -> (f64, f64, f64) {
    let mesh = rectangle(8, 8, 1.0, 1.0, 0.0, false);
    let mu = 0.5e6;
    let material = LeeSacks::neo_hookean(
        mu,
        Compressibility::Compressible { bulk_modulus: 2.0 * mu / 3.0, volumetric: VolumetricModel::LogSquared },
    );
    let (t, rho) = (0.01, 1e-3);
    let model = ShellModel::new(&mesh, ShellSettings { thickness: t, material, ..Default::default() }).unwrap();
    let on_edge = |p: &nalgebra::Point3<f64>| {
        p.x.abs() < 1e-9 || p.y.abs() < 1e-9 || (p.x - 1.0).abs() < 1e-9 || (p.y - 1.0).abs() < 1e-9
    };
    let fixed = mesh.vertices.iter().map(|p| [on_edge(p); 3]).collect();
    let constraints = Constraints { fixed, displacement: Box::new(|_, _| Vector3::zeros()) };
    let d = 1e6 * t * t * t / 12.0;
    let omega = 2.0 * PI * PI * (d / (rho * t)).sqrt();
    let amplitude = 1e-4;
    let v0: Vec<Vector3<f64>> = mesh
        .vertices
        .iter()
        .map(|p| Vector3::new(0.0, 0.0, omega * amplitude * (PI * p.x).sin() * (PI * p.y).sin()))
        .collect();
    let period = 2.0 * PI / omega;
    let dt = period / steps_per_period;
    let settings = DynamicSettings {
        density: rho,
        integrator,
        end_time: periods * period,
        initial_step: dt,
        min_step: dt / 64.0,
        max_step: dt,
        energy_tolerance: 1e-14,
        displacement_tolerance: 1e-8,
        reform_ratio: 0.0,
        // Energy and displacement criteria only (FEBio's default): this thin plate's residual
        // floor (condition number ~1e8) is far above 1e-10 of R₀ in steps that start near rest.
        residual_tolerance: 0.0,
        absolute_residual: 1e-14,
        ..Default::default()
    };
    let loads = DynamicLoads { pressure: Box::new(|_| 0.0) };
    let run = solve_dynamic(&model, &loads, &constraints, Some(&v0), &settings, &vt_observe::Silent);
    assert!(run.error.is_none(), "{:?}", run.error);
    let centre = mesh.vertices.iter().position(|p| (p.x - 0.5).abs() < 1e-9 && (p.y - 0.5).abs() < 1e-9).unwrap();
    // First downward zero crossing of the centre deflection is at half a period.
    let w: Vec<(f64, f64)> = run.frames.iter().map(|f| (f.time, f.positions[centre].z)).collect();
    let half = w
        .windows(2)
        .find(|p| p[0].1 > 0.0 && p[1].1 <= 0.0)
        .map(|p| p[0].0 + (p[1].0 - p[0].0) * p[0].1 / (p[0].1 - p[1].1))
        .unwrap();
    let masses = super::dynamics::lumped_masses(&model, rho);
    let e0: f64 = v0.iter().zip(&masses).map(|(v, m)| 0.5 * m * v.norm_squared()).sum();
    let last = run.frames.last().unwrap();
    (2.0 * half, (last.kinetic_energy + last.strain_energy) / e0, omega)
}

#[test]
fn newmark_conserves_energy_and_gets_the_plate_period() {
    let (period, energy_ratio, omega) = plate_vibration(Integrator::Newmark, 40.0, 2.0);
    let exact = 2.0 * PI / omega;
    println!(
        "plate (1,1) mode: period {period:.5e} s vs Kirchhoff {exact:.5e} s, Newmark E_end/E_0 = {energy_ratio:.7}"
    );
    assert!((period / exact - 1.0).abs() < 0.03, "period {period} vs {exact}");
    assert!((energy_ratio - 1.0).abs() < 1e-4, "energy ratio {energy_ratio}");
}

#[test]
fn generalized_alpha_dissipates() {
    let (_, energy_ratio, _) = plate_vibration(Integrator::GeneralizedAlpha { rho_inf: 0.0 }, 10.0, 2.0);
    println!("generalised-α ρ∞ = 0, 10 steps per period: E_end/E_0 after 2 periods = {energy_ratio:.5}");
    assert!(energy_ratio < 0.95 && energy_ratio > 0.2, "energy ratio {energy_ratio}");
}

#[test]
fn slow_ramp_ends_at_the_static_solution() {
    // FE_NOTES §1.9: a slowly ramped dynamic run ends at the static solution.
    let mesh = disc(6, 10.0);
    let model = ShellModel::new(&mesh, ShellSettings::default()).unwrap();
    let constraints = Constraints::attached_ramped(&model, vec![Vector3::zeros(); mesh.vertices.len()]).unwrap();
    let p = 75.0 * MMHG_IN_MPA;
    let loads = DynamicLoads { pressure: Box::new(move |t: f64| p * (t / 0.5).min(1.0)) };
    let settings = DynamicSettings { end_time: 1.0, initial_step: 0.005, max_step: 0.05, ..Default::default() };
    let run = solve_dynamic(&model, &loads, &constraints, None, &settings, &vt_observe::Silent);
    assert!(run.error.is_none(), "{:?}", run.error);
    let dynamic = -run.frames.last().unwrap().positions[0].z;
    let guess: Vec<Vector3<f64>> = model
        .reference_positions()
        .iter()
        .map(|q| Vector3::new(0.0, 0.0, -2.0 * (1.0 - q.xy().norm_squared() / 100.0)))
        .collect();
    let st = solve_static(
        &model,
        &Loads { pressure: p, ..Default::default() },
        &constraints,
        Some(&guess),
        &StaticSettings::default(),
        &vt_observe::Silent,
    )
    .unwrap();
    let stat = -st.positions[0].z;
    let iterations: usize = run.frames.iter().map(|f| f.iterations).sum();
    println!(
        "disc 6 rings: dynamic end w0 = {dynamic:.5} mm in {} steps / {iterations} iterations, static {stat:.5} mm",
        run.frames.len()
    );
    assert!((dynamic / stat - 1.0).abs() < 1e-3);
}

#[test]
fn divergence_is_reported_with_the_frames_kept() {
    let mesh = disc(3, 10.0);
    let model = ShellModel::new(&mesh, ShellSettings::default()).unwrap();
    let constraints = Constraints::attached_ramped(&model, vec![Vector3::zeros(); mesh.vertices.len()]).unwrap();
    // A load that becomes undefined after 0.05 s.
    let loads = DynamicLoads { pressure: Box::new(|t: f64| if t < 0.05 { 0.001 } else { f64::NAN }) };
    let settings =
        DynamicSettings { end_time: 1.0, initial_step: 0.01, max_step: 0.01, max_retries: 3, ..Default::default() };
    let run = solve_dynamic(&model, &loads, &constraints, None, &settings, &vt_observe::Silent);
    let message = run.error.as_ref().map(|e| e.to_string()).unwrap_or_default();
    println!("{message}");
    assert!(matches!(run.error, Some(crate::FeError::DynamicDiverged { .. })), "{message}");
    assert!(!run.frames.is_empty() && run.frames.last().unwrap().time < 0.05 + 1e-12);
    assert!(message.contains("time step") && message.contains("residual") && message.contains("non-finite"));
}

/// Records every observer event as (kind, name, iteration, value).
#[derive(Default)]
struct Recorder(std::sync::Mutex<Vec<(String, String, u64, f64)>>);

impl vt_observe::Observer for Recorder {
    fn event(&self, event: vt_observe::Event<'_>) {
        use vt_observe::Event;
        let row = match event {
            Event::StageStarted { stage, total } => ("start".into(), stage.to_string(), total, 0.0),
            Event::Progress { done, .. } => ("progress".into(), String::new(), done, 0.0),
            Event::StageFinished { stage } => ("finish".into(), stage.to_string(), 0, 0.0),
            Event::Value { name, iteration, value, .. } => ("value".into(), name.to_string(), iteration, value),
            Event::Note { text, .. } => ("note".into(), text.to_string(), 0, 0.0),
        };
        self.0.lock().unwrap().push(row);
    }
}

impl Recorder {
    fn values(&self, name: &str) -> Vec<(u64, f64)> {
        let rows = self.0.lock().unwrap();
        rows.iter().filter(|r| r.0 == "value" && r.1 == name).map(|r| (r.2, r.3)).collect()
    }
}

#[test]
fn observer_gets_progress_iterations_residuals_and_cutbacks() {
    let mesh = disc(3, 10.0);
    let model = ShellModel::new(&mesh, ShellSettings::default()).unwrap();
    let constraints = Constraints::attached_ramped(&model, vec![Vector3::zeros(); mesh.vertices.len()]).unwrap();
    let p = 75.0 * MMHG_IN_MPA;
    let loads = DynamicLoads { pressure: Box::new(move |t: f64| p * (t / 0.05).min(1.0)) };
    let settings = DynamicSettings { end_time: 0.1, initial_step: 0.01, max_step: 0.02, ..Default::default() };
    let recorder = Recorder::default();
    let run = solve_dynamic(&model, &loads, &constraints, None, &settings, &recorder);
    assert!(run.error.is_none(), "{:?}", run.error);
    let rows = recorder.0.lock().unwrap().clone();
    assert_eq!(rows.first().map(|r| (r.0.as_str(), r.1.as_str(), r.2)), Some(("start", crate::DYNAMICS_STAGE, 1000)));
    assert_eq!(rows.last().map(|r| r.0.as_str()), Some("finish"));
    let progress: Vec<u64> = rows.iter().filter(|r| r.0 == "progress").map(|r| r.2).collect();
    assert_eq!(progress.len(), run.frames.len());
    assert!(progress.windows(2).all(|w| w[0] < w[1]) && progress.last() == Some(&1000), "{progress:?}");
    // One iteration count and one time per converged step, equal to the frames'.
    let its = recorder.values("newton iterations");
    let frame_its: Vec<(u64, f64)> =
        run.frames.iter().enumerate().map(|(i, f)| (i as u64 + 1, f.iterations as f64)).collect();
    assert_eq!(its, frame_its);
    let times = recorder.values("time");
    assert!(times.iter().zip(&run.frames).all(|(t, f)| t.1 == f.time));
    // A residual per Newton iteration, numbered consecutively (no rejected attempt here).
    let residuals = recorder.values("residual");
    let total: usize = run.frames.iter().map(|f| f.iterations).sum();
    assert!(residuals.len() >= total, "{} residuals for {total} iterations", residuals.len());
    assert!(residuals.iter().enumerate().all(|(i, r)| r.0 == i as u64 + 1 && r.1.is_finite() && r.1 >= 0.0));
    let reforms = recorder.values("reformations");
    assert!(reforms.iter().zip(&its).all(|(r, i)| r.1 >= 1.0 && r.1 <= i.1.max(1.0)));

    // A load that fails after 0.05 s: every cut-back is noted, and the stage still closes.
    let failing = DynamicLoads { pressure: Box::new(|t: f64| if t < 0.05 { 0.001 } else { f64::NAN }) };
    let settings = DynamicSettings { end_time: 1.0, max_step: 0.01, max_retries: 3, ..settings };
    let recorder = Recorder::default();
    let run = solve_dynamic(&model, &failing, &constraints, None, &settings, &recorder);
    assert!(run.error.is_some());
    let rows = recorder.0.lock().unwrap();
    let notes: Vec<&String> = rows.iter().filter(|r| r.0 == "note").map(|r| &r.1).collect();
    println!("{notes:#?}");
    assert_eq!(notes.iter().filter(|n| n.contains("retry")).count(), 3, "{notes:?}");
    assert!(notes.last().is_some_and(|n| n.starts_with("stopped")));
    assert_eq!(rows.last().map(|r| r.0.as_str()), Some("finish"));
}

#[test]
fn static_solver_reports_load_steps() {
    let mesh = disc(3, 10.0);
    let model = ShellModel::new(&mesh, ShellSettings::default()).unwrap();
    let constraints = Constraints::attached_ramped(&model, vec![Vector3::zeros(); mesh.vertices.len()]).unwrap();
    let guess: Vec<Vector3<f64>> = model
        .reference_positions()
        .iter()
        .map(|q| Vector3::new(0.0, 0.0, -2.0 * (1.0 - q.xy().norm_squared() / 100.0)))
        .collect();
    let loads = Loads { pressure: 75.0 * MMHG_IN_MPA, ..Default::default() };
    let recorder = Recorder::default();
    let settings = StaticSettings { initial_steps: 4, ..Default::default() };
    let solution = solve_static(&model, &loads, &constraints, Some(&guess), &settings, &recorder).unwrap();
    let factors = recorder.values("load factor");
    assert_eq!(factors.len(), solution.steps.len());
    assert!(factors.iter().zip(&solution.steps).all(|(f, s)| f.1 == s.load_factor));
    assert_eq!(factors.last().map(|f| f.1), Some(1.0));
    let its = recorder.values("newton iterations");
    let total: f64 = its.iter().map(|i| i.1).sum();
    assert_eq!(total as usize, solution.steps.iter().map(|s| s.iterations).sum::<usize>());
    // Each step evaluates the residual once more than it iterates (the converged check).
    assert_eq!(recorder.values("residual").len(), total as usize + solution.steps.len());
}
