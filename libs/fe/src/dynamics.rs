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

use vt_observe::{Observer, Stage};

use crate::motion_extension::MotionExtension;
use crate::statics::Constraints;
use crate::system::{dot, norm, Assembled, System};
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
    /// Relative residual tolerance ‖R₁‖ ≤ tol·‖R₀‖ (R₀ the first residual of the step), like
    /// FEBio's `rtol` (which compares squared norms, so FEBio's 0.01 is 0.1 here); 0 turns the
    /// residual criterion off (FEBio's default).
    pub residual_tolerance: f64,
    /// Relative displacement tolerance ‖Δy‖ ≤ tol·‖y − x_n‖, FEBio `dtol`.
    pub displacement_tolerance: f64,
    /// Relative energy tolerance α|d·R₁| ≤ tol·|d₀·R₀|, FEBio `etol`.
    pub energy_tolerance: f64,
    /// Absolute residual below which a step is converged [N].
    pub absolute_residual: f64,
    /// Round-off floor: a step is also converged when ‖R‖ ≤ residual_floor · ‖Σ|f_e|‖, the
    /// norm of the summed magnitudes of all force contributions (internal, pressure, contact,
    /// inertia) per DOF. Near rest the residual cannot drop further (round-off in the sum of
    /// cancelling forces and in the linear solve), so relative criteria would never be met.
    pub residual_floor: f64,
    /// Modified Newton: the factorised tangent is kept for the next iteration when that
    /// iteration reduced ‖R‖ below `reform_ratio` times its start value with a full (limited)
    /// step; otherwise the tangent is formed anew. 0 gives full Newton.
    pub reform_ratio: f64,
    /// Maximum trial points of the line search per Newton iteration.
    pub max_line_search: usize,
    /// Line-search tolerance (FEBio `lstol`): a trial point is accepted when the slope of the
    /// potential along the Newton direction has dropped to this fraction of its initial value.
    pub line_search_tolerance: f64,
}

impl Default for DynamicSettings {
    /// Tissue density, generalised-α ρ∞ = 0.5, FEBio's convergence defaults (dtol 1e-3,
    /// etol 1e-2) with a residual criterion of 1e-2.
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
            residual_tolerance: 1e-2,
            displacement_tolerance: 1e-3,
            energy_tolerance: 1e-2,
            absolute_residual: 1e-12,
            residual_floor: 1e-10,
            reform_ratio: 0.5,
            max_line_search: 10,
            line_search_tolerance: 0.9,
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

/// Name of the observer stage of a dynamic run.
pub const DYNAMICS_STAGE: &str = "fe dynamics";

/// Runs from rest at the reference configuration (plus `initial_velocity` if given) to
/// `end_time`. Prescribed displacements are `constraints.displacement(t, v)` with t the time in
/// seconds. Never panics on divergence: the frames computed so far are returned with the error.
///
/// Progress goes to `observer` in the stage [`DYNAMICS_STAGE`] (total 1000): after every
/// converged step `Progress` with done = 1000·t/end_time and the values `"time"` [s],
/// `"time step"` [s], `"newton iterations"`, `"reformations"` (tangent factorisations) and
/// `"step residual"` [N] (iteration = the step number, from 1); after every Newton iteration
/// the value `"residual"` [N] (iteration = the running Newton iteration count over the run,
/// rejected attempts included) for convergence curves; a `Note` for every cut-back; at the end
/// `"factorisations"`, `"krylov iterations"` (GMRES, see `System::factorize`) and
/// `"linear solve seconds"` (wall time, for profiling).
pub fn solve_dynamic(
    model: &ShellModel,
    loads: &DynamicLoads,
    constraints: &Constraints,
    initial_velocity: Option<&[Vector3<f64>]>,
    settings: &DynamicSettings,
    observer: &dyn Observer,
) -> DynamicRun {
    let mut frames = Vec::new();
    let stage = Stage::start(observer, DYNAMICS_STAGE, 1000);
    let error = run(model, loads, constraints, initial_velocity, settings, &stage, &mut frames).err();
    if let Some(e) = &error {
        stage.note(&format!("stopped: {e}"));
    }
    DynamicRun { frames, error }
}

/// A converged step.
struct StepResult {
    state: State,
    iterations: usize,
    reformations: usize,
    residual: f64,
    strain_energy: f64,
}

/// Reports the residual of every Newton iteration, numbered over the whole run.
struct Monitor<'s, 'o> {
    stage: &'s Stage<'o>,
    iterations: u64,
}

impl Monitor<'_, '_> {
    fn residual(&mut self, r: f64) {
        self.iterations += 1;
        self.stage.value("residual", self.iterations, r);
    }
}

fn run(
    model: &ShellModel,
    loads: &DynamicLoads,
    constraints: &Constraints,
    initial_velocity: Option<&[Vector3<f64>]>,
    settings: &DynamicSettings,
    stage: &Stage,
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
    system.regularise = true;
    let mass = lumped_masses(model, settings.density);
    let extension = MotionExtension::new(model, &constraints.fixed)?;
    let v0 = match initial_velocity {
        Some(v) if v.len() == n => v.to_vec(),
        Some(v) => return Err(FeError::Settings(format!("{} initial velocities for {n} vertices", v.len()))),
        None => vec![Vector3::zeros(); n],
    };
    let mut state = State { x: model.reference.clone(), v: v0, a: vec![Vector3::zeros(); n] };
    let (mut time, mut dt, mut retries) = (0.0, settings.initial_step, 0);
    let mut monitor = Monitor { stage, iterations: 0 };
    let mut gap_limit = model.penetration_limit();
    while time < settings.end_time * (1.0 - 1e-12) {
        let step = dt.min(settings.end_time - time);
        let advanced = advance(
            model,
            &mut system,
            &mass,
            &extension,
            loads,
            constraints,
            settings,
            &k,
            &state,
            time,
            step,
            &mut monitor,
        )
        .and_then(|result| match gap_limit {
            Some((tolerance, limit)) => {
                match model.contact_violation(&result.state.x, &system.dof_to_free, limit) {
                    // The generalised-α contact acts at the mid-point, so the end of a fast
                    // step can overshoot: retry smaller. When the smallest steps still end
                    // inside (the prescribed motion or the pressure drives the pair closer
                    // than the penalty holds), accept it, say so, and guard the new distance.
                    Some(gap) if retries < settings.max_retries && dt * 0.5 >= settings.min_step => Err((
                        result.residual,
                        step,
                        format!("end-of-step contact gap {gap:.4} mm: the step overshoots"),
                    )),
                    Some(gap) => {
                        stage.note(&format!(
                            "t = {:.6} s: contact gap {gap:.4} mm stays below {limit:.4} mm at Δt = {step:.3e} s; \
                             accepted (the reported minimum gap shows it)",
                            time + step
                        ));
                        gap_limit = Some((tolerance, (1.0 - tolerance) * gap));
                        Ok(result)
                    }
                    None => Ok(result),
                }
            }
            None => Ok(result),
        });
        match advanced {
            Ok(result) => {
                time += step;
                retries = 0;
                state = result.state;
                let (iterations, strain_energy) = (result.iterations, result.strain_energy);
                let number = frames.len() as u64 + 1;
                stage.progress((1000.0 * time / settings.end_time).round().clamp(0.0, 1000.0) as u64);
                stage.value("time", number, time);
                stage.value("time step", number, step);
                stage.value("newton iterations", number, iterations as f64);
                stage.value("reformations", number, result.reformations as f64);
                stage.value("step residual", number, result.residual);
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
                    report_solver(stage, &system, frames.len());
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
                stage.note(&format!(
                    "step {} at t = {:.6} s with Δt = {step:.3e} s failed ({}); retry {retries} with Δt = {dt:.3e} s",
                    frames.len() + 1,
                    time + step,
                    &failure.2
                ));
            }
        }
    }
    report_solver(stage, &system, frames.len());
    Ok(())
}

/// End-of-run solver statistics: `"linear solve seconds"` (wall time in factorisations and
/// solves, for profiling only) and `"factorisations"`, with iteration = the number of steps.
fn report_solver(stage: &Stage, system: &System, steps: usize) {
    stage.value("linear solve seconds", steps as u64, system.solve_seconds);
    stage.value("factorisations", steps as u64, system.factorizations as f64);
    stage.value("krylov iterations", steps as u64, system.krylov_iterations as f64);
}

/// One time step: Newton on the positions at t + Δt. Returns the new state, the iterations
/// and the strain energy, or (residual, displacement, reason) on failure.
///
/// Convergence as FEBio's (checked after each line-searched update Δy = α d, with R₁ the
/// residual at the updated positions): ‖Δy‖ ≤ dtol ‖y − x_n‖, α|d·R₁| ≤ etol |d₀·R₀| and
/// ‖R₁‖ ≤ rtol ‖R₀‖ (R₀, d₀: the first residual and Newton direction of the step), or
/// ‖R₁‖ ≤ the absolute floor.
#[allow(clippy::too_many_arguments)]
fn advance(
    model: &ShellModel,
    system: &mut System,
    mass: &[f64],
    extension: &MotionExtension,
    loads: &DynamicLoads,
    constraints: &Constraints,
    settings: &DynamicSettings,
    k: &Coefficients,
    s: &State,
    time: f64,
    dt: f64,
    monitor: &mut Monitor,
) -> Result<StepResult, (f64, f64, String)> {
    let n = s.x.len();
    let t_new = time + dt;
    let pressure = (loads.pressure)(time + k.alpha_f * dt);
    let predictor: Vec<Vector3<f64>> =
        (0..n).map(|i| s.x[i] + s.v[i] * dt + s.a[i] * (dt * dt * (0.5 - k.beta))).collect();
    // Initial guess: prescribed positions at t + Δt, free DOFs moved at constant velocity plus
    // the harmonic extension of the prescribed motion beyond it (see `motion_extension`), as far
    // as the contact step limiter allows (the guess must not carry a surface through another).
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
    let mid_point = |y: &[Vector3<f64>]| -> Vec<Vector3<f64>> {
        (0..n).map(|i| s.x[i] * (1.0 - k.alpha_f) + y[i] * k.alpha_f).collect()
    };
    let beyond_coasting: Vec<Vector3<f64>> = (0..n).map(|v| y[v] - s.x[v] - s.v[v] * dt).collect();
    let spread = extension.extend(&beyond_coasting);
    let coasting: Vec<f64> = system
        .dof_to_free
        .iter()
        .enumerate()
        .filter(|(_, &f)| f != u32::MAX)
        .map(|(g, _)| s.v[g / 3][g % 3] * dt + spread[g / 3][g % 3])
        .collect();
    let fraction = model.contact_step_limit(system, &mid_point(&y), &coasting, k.alpha_f);
    system.add_free(&mut y, &coasting, fraction);
    // Residual (and tangent values) at y.
    let evaluate = |system: &mut System, y: &[Vector3<f64>], with_tangent: bool| -> Result<Assembled, String> {
        let mid = mid_point(y);
        let mut assembled = model.assemble(system, &mid, pressure, with_tangent).map_err(|e| e.to_string())?;
        for (g, &f) in system.dof_to_free.iter().enumerate() {
            if f != u32::MAX {
                let (i, c) = (g / 3, g % 3);
                let a_new = (y[i][c] - predictor[i][c]) / (k.beta * dt * dt);
                let a_mid = (1.0 - k.alpha_m) * s.a[i][c] + k.alpha_m * a_new;
                assembled.residual[f as usize] += mass[i] * a_mid;
                assembled.magnitude[f as usize] += (mass[i] * a_mid).abs();
            }
        }
        if let Some(vals) = assembled.values.as_mut() {
            vals.iter_mut().for_each(|v| *v *= k.alpha_f);
            system.add_diagonal(vals, |g| mass[g / 3] * c_mass);
        }
        Ok(assembled)
    };
    // The converged state at y (after `iterations` updates) with its strain energy.
    let finish = |system: &mut System,
                  y: Vec<Vector3<f64>>,
                  energy_at_y: Option<f64>,
                  iterations: usize,
                  reformations: usize,
                  residual: f64,
                  step: f64| {
        // With α_f = 1 the last evaluation was at y itself.
        let strain = match energy_at_y {
            Some(e) if k.alpha_f == 1.0 => e,
            _ => model.assemble(system, &y, 0.0, false).map_err(|e| (residual, step, e.to_string()))?.energy,
        };
        let a_new: Vec<Vector3<f64>> = (0..n).map(|i| (y[i] - predictor[i]) / (k.beta * dt * dt)).collect();
        let v_new: Vec<Vector3<f64>> =
            (0..n).map(|i| s.v[i] + (s.a[i] * (1.0 - k.gamma) + a_new[i] * k.gamma) * dt).collect();
        Ok(StepResult {
            state: State { x: y, v: v_new, a: a_new },
            iterations,
            reformations,
            residual,
            strain_energy: strain,
        })
    };
    let mut current = evaluate(system, &y, true).map_err(|e| (f64::NAN, f64::NAN, e))?;
    let r_first = norm(&current.residual);
    let mut e_first = None;
    let mut reforms = 0usize;
    let total = |y: &[Vector3<f64>]| y.iter().zip(&s.x).map(|(a, b)| (a - b).norm_squared()).sum::<f64>().sqrt();
    for iteration in 0..settings.max_iterations {
        let r = norm(&current.residual);
        monitor.residual(r);
        if !r.is_finite() {
            return Err((r, f64::NAN, "non-finite residual".into()));
        }
        let floor = settings.absolute_residual.max(settings.residual_floor * current.force_scale());
        if r <= floor {
            return finish(system, y, Some(current.energy), iteration, reforms, r, 0.0);
        }
        // Modified Newton: the factor of the last reformed tangent is reused while it
        // contracts the residual well; a fresh tangent is formed when it does not.
        let fresh = current.values.is_some();
        if let Some(tangent) = current.values.take() {
            system.factorize(tangent).map_err(|e| (r, f64::NAN, e.to_string()))?;
            reforms += 1;
        }
        let mut d: Vec<f64> = current.residual.iter().map(|v| -v).collect();
        system.solve_factored(&mut d).map_err(|e| (r, f64::NAN, e.to_string()))?;
        let g0 = dot(&d, &current.residual);
        let e0 = *e_first.get_or_insert(g0.abs());
        let limit = model.contact_step_limit(system, &mid_point(&y), &d, k.alpha_f);
        let mut alpha = limit;
        let mut accepted = None;
        for _ in 0..settings.max_line_search {
            let mut trial = y.clone();
            system.add_free(&mut trial, &d, alpha);
            let Ok(at_trial) = evaluate(system, &trial, false) else {
                alpha *= 0.5;
                continue;
            };
            // Energy line search (FEBio's): g(α) = d·R(y + α d) is the slope of the potential
            // along d; accept where it has dropped to lstol |g(0)|, or at the limit if still
            // descending, else move α to the secant root of g. A step that lowers ‖R‖ is
            // always acceptable.
            let g = dot(&d, &at_trial.residual);
            if (g0 < 0.0 && g <= settings.line_search_tolerance * g0.abs()) || norm(&at_trial.residual) < r {
                accepted = Some((alpha, trial, at_trial));
                break;
            }
            alpha =
                if g0 < 0.0 && g > 0.0 { (alpha * g0 / (g0 - g)).clamp(0.1 * alpha, 0.5 * alpha) } else { 0.5 * alpha };
        }
        let Some((alpha, trial, at_trial)) = accepted else {
            if !fresh {
                // The reused factor gave a poor direction: form the tangent here and retry.
                current = evaluate(system, &y, true).map_err(|e| (r, f64::NAN, e))?;
                continue;
            }
            return Err((r, norm(&d), "line search found no acceptable step".into()));
        };
        y = trial;
        current = at_trial;
        let r1 = norm(&current.residual);
        let step = alpha * norm(&d);
        let converged = (step <= settings.displacement_tolerance * total(&y)
            && alpha * dot(&d, &current.residual).abs() <= settings.energy_tolerance * e0
            && (settings.residual_tolerance == 0.0 || r1 <= settings.residual_tolerance * r_first))
            || r1 <= settings.absolute_residual.max(settings.residual_floor * current.force_scale());
        if converged {
            return finish(system, y, Some(current.energy), iteration + 1, reforms, r1, step);
        }
        if r1 > settings.reform_ratio * r || alpha < limit {
            current = evaluate(system, &y, true).map_err(|e| (r1, step, e))?;
        }
    }
    Err((f64::NAN, f64::NAN, format!("no convergence in {} iterations", settings.max_iterations)))
}
