//! Implicit dynamics as in FEBio's solid solver: Newmark (β = ¼, γ = ½, FEBio `rhoi` = −2) or
//! generalised-α (Chung–Hulbert, `rhoi` = ρ∞ ∈ [0, 1], α_f weighting the new state), full
//! Newton with a backtracking line search, automatic time-step control with cut-back and
//! retry, FEBio-like convergence norms, and every converged step kept as a frame.
//!
//! Residual at the unknown positions y = x_{n+1}:
//! R(y) = M a_{n+α_m} + F_int(x_{n+α_f}) − F_ext(t_{n+α_f}, x_{n+α_f}),
//! a_{n+1} = (y − x_n − Δt v_n − Δt²(½ − β) a_n)/(β Δt²), x_{n+α_f} = (1 − α_f) x_n + α_f y,
//! tangent α_m/(β Δt²) M + α_f K. The lumped mass ρ h A/3 per vertex makes the tangent positive
//! definite for small Δt, so a flat membrane can start without a bulged guess.

use nalgebra::Vector3;

use crate::statics::Constraints;
use crate::system::System;
use crate::{FeError, ShellModel};

/// Time integration scheme.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Trapezoidal Newmark (β = ¼, γ = ½): no numerical dissipation (FEBio default).
    Newmark,
    /// Generalised-α with spectral radius ρ∞ at infinite frequency (0 = most damping, 1 = none).
    GeneralizedAlpha { rho_inf: f64 },
}

/// Controls of a dynamic run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicSettings {
    /// Mass density [tonne/mm³] (1.1e-9 for leaflet tissue).
    pub density: f64,
    pub integrator: Integrator,
    pub end_time: f64,
    pub initial_step: f64,
    pub min_step: f64,
    pub max_step: f64,
    /// Desired Newton iterations per step: the step grows when fewer are needed.
    pub optimal_iterations: usize,
    pub max_iterations: usize,
    /// Successive cut-backs allowed before the run is declared divergent.
    pub max_retries: usize,
    /// Relative residual tolerance (‖R‖ ≤ tol·‖R₀‖ of the step), FEBio `rtol`.
    pub residual_tolerance: f64,
    /// Relative displacement tolerance ‖Δy‖ ≤ tol·‖y − x_n‖, FEBio `dtol`.
    pub displacement_tolerance: f64,
    /// Relative energy tolerance |Δy·R| ≤ tol·|Δy₀·R₀|, FEBio `etol`.
    pub energy_tolerance: f64,
    /// Absolute residual below which a step is converged [N].
    pub absolute_residual: f64,
}

impl Default for DynamicSettings {
    fn default() -> Self {
        DynamicSettings {
            density: 1.1e-9,
            integrator: Integrator::GeneralizedAlpha { rho_inf: 0.5 },
            end_time: 1.0,
            initial_step: 0.01,
            min_step: 1e-6,
            max_step: 0.05,
            optimal_iterations: 6,
            max_iterations: 25,
            max_retries: 8,
            residual_tolerance: 1e-8,
            displacement_tolerance: 1e-8,
            energy_tolerance: 1e-12,
            absolute_residual: 1e-12,
        }
    }
}

/// Loads of a dynamic run: the pressure [MPa] at time t (a load curve).
pub struct DynamicLoads<'a> {
    pub pressure: Box<dyn Fn(f64) -> f64 + Sync + 'a>,
}

/// One converged step.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub time: f64,
    pub positions: Vec<Vector3<f64>>,
    pub velocities: Vec<Vector3<f64>>,
    pub iterations: usize,
    /// Strain energy and kinetic energy at the end of the step.
    pub strain_energy: f64,
    pub kinetic_energy: f64,
}

/// Frames computed, and the error that stopped the run early (frames up to it are kept).
#[derive(Debug)]
pub struct DynamicRun {
    pub frames: Vec<Frame>,
    pub error: Option<FeError>,
}

struct Coefficients {
    alpha_f: f64,
    alpha_m: f64,
    beta: f64,
    gamma: f64,
}

impl Integrator {
    fn coefficients(self) -> Result<Coefficients, FeError> {
        match self {
            Integrator::Newmark => Ok(Coefficients { alpha_f: 1.0, alpha_m: 1.0, beta: 0.25, gamma: 0.5 }),
            Integrator::GeneralizedAlpha { rho_inf } => {
                if !(0.0..=1.0).contains(&rho_inf) {
                    return Err(FeError::Settings(format!("rho_inf must be in [0, 1], got {rho_inf}")));
                }
                let alpha_f = 1.0 / (1.0 + rho_inf);
                let alpha_m = (2.0 - rho_inf) / (1.0 + rho_inf);
                let beta = 0.25 * (1.0 + alpha_m - alpha_f).powi(2);
                Ok(Coefficients { alpha_f, alpha_m, beta, gamma: 0.5 + alpha_m - alpha_f })
            }
        }
    }
}

/// Lumped vertex masses ρ h A / 3.
pub(crate) fn lumped_masses(model: &ShellModel, density: f64) -> Vec<f64> {
    let mut m = vec![0.0; model.vertex_count()];
    for face in &model.faces {
        for v in face.stencil[..3].iter().flatten() {
            m[*v] += density * model.settings.thickness * face.membrane.area / 3.0;
        }
    }
    m
}

struct State {
    x: Vec<Vector3<f64>>,
    v: Vec<Vector3<f64>>,
    a: Vec<Vector3<f64>>,
}

/// Runs from rest at the reference configuration (plus `initial_velocity` if given) to
/// `end_time`. Prescribed displacements are `constraints.displacement(t, v)` with t the time in
/// seconds. Never panics on divergence: the frames computed so far are returned with the error.
pub fn solve_dynamic(
    model: &ShellModel,
    loads: &DynamicLoads,
    constraints: &Constraints,
    initial_velocity: Option<&[Vector3<f64>]>,
    settings: &DynamicSettings,
) -> DynamicRun {
    let mut frames = Vec::new();
    let error = run(model, loads, constraints, initial_velocity, settings, &mut frames).err();
    DynamicRun { frames, error }
}

fn run(
    model: &ShellModel,
    loads: &DynamicLoads,
    constraints: &Constraints,
    initial_velocity: Option<&[Vector3<f64>]>,
    settings: &DynamicSettings,
    frames: &mut Vec<Frame>,
) -> Result<(), FeError> {
    let n = model.vertex_count();
    let k = settings.integrator.coefficients()?;
    if constraints.fixed.len() != n {
        return Err(FeError::Settings(format!("{} constraint rows for {n} vertices", constraints.fixed.len())));
    }
    if !(settings.density > 0.0 && settings.initial_step > 0.0 && settings.min_step > 0.0 && settings.end_time > 0.0) {
        return Err(FeError::Settings("density, time steps and end time must be > 0".into()));
    }
    let fixed: Vec<bool> = constraints.fixed.iter().flat_map(|f| f.iter().copied()).collect();
    let mut system = System::new(model, &fixed)?;
    let mass = lumped_masses(model, settings.density);
    let v0 = match initial_velocity {
        Some(v) if v.len() == n => v.to_vec(),
        Some(v) => return Err(FeError::Settings(format!("{} initial velocities for {n} vertices", v.len()))),
        None => vec![Vector3::zeros(); n],
    };
    let mut state = State { x: model.reference.clone(), v: v0, a: vec![Vector3::zeros(); n] };
    let (mut time, mut dt, mut retries) = (0.0, settings.initial_step, 0);
    while time < settings.end_time * (1.0 - 1e-12) {
        let step = dt.min(settings.end_time - time);
        match advance(model, &mut system, &mass, loads, constraints, settings, &k, &state, time, step) {
            Ok((next, iterations, strain_energy)) => {
                time += step;
                retries = 0;
                state = next;
                let kinetic_energy = 0.5 * state.v.iter().zip(&mass).map(|(v, m)| m * v.norm_squared()).sum::<f64>();
                frames.push(Frame {
                    time,
                    positions: state.x.clone(),
                    velocities: state.v.clone(),
                    iterations,
                    strain_energy,
                    kinetic_energy,
                });
                if iterations < settings.optimal_iterations {
                    dt = (dt * 1.5).min(settings.max_step);
                }
            }
            Err(failure) => {
                retries += 1;
                dt *= 0.5;
                if retries > settings.max_retries || dt < settings.min_step {
                    return Err(FeError::DynamicDiverged {
                        step: frames.len() + 1,
                        time: time + step,
                        last_converged: time,
                        time_step: step,
                        retries,
                        residual: failure.0,
                        displacement: failure.1,
                        reason: failure.2,
                    });
                }
            }
        }
    }
    Ok(())
}

/// Residual, tangent values and strain energy at one iterate.
type Evaluated = (Vec<f64>, Option<Vec<f64>>, f64);

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// One time step: Newton on the positions at t + Δt. Returns the new state, the iterations
/// and the strain energy, or (residual, displacement, reason) on failure.
#[allow(clippy::too_many_arguments)]
fn advance(
    model: &ShellModel,
    system: &mut System,
    mass: &[f64],
    loads: &DynamicLoads,
    constraints: &Constraints,
    settings: &DynamicSettings,
    k: &Coefficients,
    s: &State,
    time: f64,
    dt: f64,
) -> Result<(State, usize, f64), (f64, f64, String)> {
    let n = s.x.len();
    let t_new = time + dt;
    let pressure = (loads.pressure)(time + k.alpha_f * dt);
    let predictor: Vec<Vector3<f64>> =
        (0..n).map(|i| s.x[i] + s.v[i] * dt + s.a[i] * (dt * dt * (0.5 - k.beta))).collect();
    let mut y = s.x.clone();
    for (v, fixed) in constraints.fixed.iter().enumerate() {
        if fixed.iter().any(|&f| f) {
            let u = (constraints.displacement)(t_new, v);
            for c in (0..3).filter(|&c| fixed[c]) {
                y[v][c] = model.reference[v][c] + u[c];
            }
        }
    }
    let c_mass = k.alpha_m / (k.beta * dt * dt);
    // Residual (and tangent values) at y.
    let mid_point = |y: &[Vector3<f64>]| -> Vec<Vector3<f64>> {
        (0..n).map(|i| s.x[i] * (1.0 - k.alpha_f) + y[i] * k.alpha_f).collect()
    };
    let evaluate = |system: &mut System, y: &[Vector3<f64>], with_tangent: bool| -> Result<Evaluated, String> {
        let mid = mid_point(y);
        let mut assembled = model.assemble(system, &mid, pressure, with_tangent).map_err(|e| e.to_string())?;
        for (g, &f) in system.dof_to_free.iter().enumerate() {
            if f != u32::MAX {
                let (i, c) = (g / 3, g % 3);
                let a_new = (y[i][c] - predictor[i][c]) / (k.beta * dt * dt);
                let a_mid = (1.0 - k.alpha_m) * s.a[i][c] + k.alpha_m * a_new;
                assembled.residual[f as usize] += mass[i] * a_mid;
            }
        }
        if let Some(vals) = assembled.values.as_mut() {
            let mut k_scaled: Vec<f64> = vals.iter().map(|v| v * k.alpha_f).collect();
            system.add_diagonal(&mut k_scaled, |g| mass[g / 3] * c_mass);
            *vals = k_scaled;
        }
        Ok((assembled.residual, assembled.values, assembled.energy))
    };
    let (mut r0, mut e0) = (None, None);
    for iteration in 0..settings.max_iterations {
        let (residual, values, _) = evaluate(system, &y, true).map_err(|e| (f64::NAN, f64::NAN, e))?;
        let r = norm(&residual);
        if !r.is_finite() {
            return Err((r, f64::NAN, "non-finite residual".into()));
        }
        let r_first = *r0.get_or_insert(r);
        let values = values.ok_or((r, f64::NAN, "tangent missing".to_string()))?;
        let mut d: Vec<f64> = residual.iter().map(|v| -v).collect();
        system.solve(&values, &mut d).map_err(|e| (r, f64::NAN, e.to_string()))?;
        let energy = d.iter().zip(&residual).map(|(a, b)| a * b).sum::<f64>().abs();
        let e_first = *e0.get_or_insert(energy);
        let mut alpha = model.contact_step_limit(system, &mid_point(&y), &d, k.alpha_f);
        let mut accepted = None;
        for _ in 0..10 {
            let mut trial = y.clone();
            system.add_free(&mut trial, &d, alpha);
            if let Ok((rt, _, _)) = evaluate(system, &trial, false) {
                if norm(&rt) < r || r <= settings.absolute_residual {
                    accepted = Some(trial);
                    break;
                }
            }
            alpha *= 0.5;
        }
        let Some(trial) = accepted else {
            return Err((r, norm(&d), "line search found no decrease of the residual".into()));
        };
        y = trial;
        let step_norm = alpha * norm(&d);
        let total: f64 = y.iter().zip(&s.x).map(|(a, b)| (a - b).norm_squared()).sum::<f64>().sqrt();
        let converged_r = r <= settings.residual_tolerance * r_first || r <= settings.absolute_residual;
        let converged_d = step_norm <= settings.displacement_tolerance * total.max(1e-300);
        let converged_e = energy <= settings.energy_tolerance * e_first.max(1e-300);
        if (converged_d && (converged_r || converged_e)) || r <= settings.absolute_residual {
            if let Some(gap) = model.contact_violation(&y) {
                return Err((r, step_norm, format!("end-of-step contact gap {gap:.4} mm: the step overshoots")));
            }
            let (_, _, strain) = evaluate(system, &y, false).map_err(|e| (r, step_norm, e))?;
            let a_new: Vec<Vector3<f64>> = (0..n).map(|i| (y[i] - predictor[i]) / (k.beta * dt * dt)).collect();
            let v_new: Vec<Vector3<f64>> =
                (0..n).map(|i| s.v[i] + (s.a[i] * (1.0 - k.gamma) + a_new[i] * k.gamma) * dt).collect();
            return Ok((State { x: y, v: v_new, a: a_new }, iteration + 1, strain));
        }
    }
    Err((f64::NAN, f64::NAN, format!("no convergence in {} iterations", settings.max_iterations)))
}
