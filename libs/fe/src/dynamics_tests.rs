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
        residual_tolerance: 1e-10,
        absolute_residual: 1e-14,
        ..Default::default()
    };
    let loads = DynamicLoads { pressure: Box::new(|_| 0.0) };
    let run = solve_dynamic(&model, &loads, &constraints, Some(&v0), &settings);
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
    let run = solve_dynamic(&model, &loads, &constraints, None, &settings);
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
    let run = solve_dynamic(&model, &loads, &constraints, None, &settings);
    let message = run.error.as_ref().map(|e| e.to_string()).unwrap_or_default();
    println!("{message}");
    assert!(matches!(run.error, Some(crate::FeError::DynamicDiverged { .. })), "{message}");
    assert!(!run.frames.is_empty() && run.frames.last().unwrap().time < 0.05 + 1e-12);
    assert!(message.contains("time step") && message.contains("residual") && message.contains("non-finite"));
}
