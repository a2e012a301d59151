//! Static / quasi-static equilibrium: full Newton with a backtracking line search on the
//! residual norm, load stepping in a load factor t ∈ (0, 1] with automatic cut-back.
//! The pressure is p·t and the prescribed displacements are given as functions of t.

use nalgebra::Vector3;

use vt_observe::{Observer, Stage};

use crate::system::{norm, System};
use crate::{FeError, ShellModel};

/// Boundary conditions: which components of each vertex are prescribed, and their
/// displacement as a function of the load factor t (the ramp).
pub struct Constraints<'a> {
    /// Per vertex: fixed x, y, z components.
    pub fixed: Vec<[bool; 3]>,
    /// Displacement of vertex v at load factor t (only fixed components are used).
    pub displacement: Box<dyn Fn(f64, usize) -> Vector3<f64> + Sync + 'a>,
}

impl<'a> Constraints<'a> {
    /// All `Attached` vertices fixed, moving linearly in t to `final_displacement[v]`.
    pub fn attached_ramped(model: &ShellModel, final_displacement: Vec<Vector3<f64>>) -> Result<Self, FeError> {
        if final_displacement.len() != model.vertex_count() {
            return Err(FeError::Settings(format!(
                "{} annulus displacements for {} vertices",
                final_displacement.len(),
                model.vertex_count()
            )));
        }
        let fixed = model.boundary().iter().map(|&b| [b == vt_mesh::BoundaryTag::Attached; 3]).collect();
        Ok(Constraints { fixed, displacement: Box::new(move |t, v| final_displacement[v] * t) })
    }
}

/// Newton and load-stepping controls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticSettings {
    /// Number of equal load increments tried first.
    pub initial_steps: usize,
    /// Maximum number of step halvings over the whole run.
    pub max_cutbacks: usize,
    pub max_iterations: usize,
    /// Converged when ‖R‖ ≤ residual_tolerance · ‖R₀‖ (first residual of the step) ...
    pub residual_tolerance: f64,
    /// ... or ‖R‖ ≤ absolute_residual [N] ...
    pub absolute_residual: f64,
    /// ... or, at round-off level, the Newton correction is below this fraction of the
    /// displacement norm while ‖R‖ ≤ 1e-4 ‖R₀‖ (FEBio's displacement criterion).
    pub displacement_tolerance: f64,
    pub max_line_search: usize,
}

impl Default for StaticSettings {
    fn default() -> Self {
        StaticSettings {
            initial_steps: 10,
            max_cutbacks: 12,
            max_iterations: 30,
            residual_tolerance: 1e-9,
            absolute_residual: 1e-11,
            displacement_tolerance: 1e-10,
            max_line_search: 12,
        }
    }
}

/// One converged load step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    pub load_factor: f64,
    pub iterations: usize,
    pub residual: f64,
    /// Strain energy minus the work of the dead nodal loads (the pressure work is not included).
    pub energy: f64,
}

#[derive(Debug, Clone)]
pub struct StaticSolution {
    /// Converged positions at t = 1.
    pub positions: Vec<Vector3<f64>>,
    pub steps: Vec<StepReport>,
    pub cutbacks: usize,
}

struct NewtonFailure {
    residual: f64,
    displacement: f64,
    reason: String,
}

/// External loads at load factor t = 1 (scaled by t).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Loads {
    /// Follower pressure on the aortic side [MPa].
    pub pressure: f64,
    /// Dead (fixed-direction) nodal forces [N], one per vertex, or empty.
    pub nodal_forces: Vec<Vector3<f64>>,
}

/// Name of the observer stage of a static run.
pub const STATICS_STAGE: &str = "fe statics";

/// Solves for equilibrium under the loads (ramped by t) and the constraints.
/// `initial_guess` (displacements) is added to the free DOFs before the first step: it lets a
/// flat membrane, which has no transverse stiffness, start from a bulged state.
///
/// Progress goes to `observer` in the stage [`STATICS_STAGE`] (total 1000): after every
/// converged load step `Progress` with done = 1000·t and the values `"load factor"`,
/// `"newton iterations"` and `"step residual"` [N] (iteration = the step number, from 1);
/// after every Newton iteration the value `"residual"` [N] (iteration = the running count);
/// a `Note` for every cut-back.
pub fn solve_static(
    model: &ShellModel,
    loads: &Loads,
    constraints: &Constraints,
    initial_guess: Option<&[Vector3<f64>]>,
    settings: &StaticSettings,
    observer: &dyn Observer,
) -> Result<StaticSolution, FeError> {
    let stage = Stage::start(observer, STATICS_STAGE, 1000);
    let mut iterations = 0u64;
    let n = model.vertex_count();
    if constraints.fixed.len() != n {
        return Err(FeError::Settings(format!("{} constraint rows for {n} vertices", constraints.fixed.len())));
    }
    if !loads.nodal_forces.is_empty() && loads.nodal_forces.len() != n {
        return Err(FeError::Settings(format!("{} nodal forces for {n} vertices", loads.nodal_forces.len())));
    }
    if settings.initial_steps == 0 {
        return Err(FeError::Settings("initial_steps must be ≥ 1".into()));
    }
    let fixed: Vec<bool> = constraints.fixed.iter().flat_map(|f| f.iter().copied()).collect();
    let mut system = System::new(model, &fixed)?;
    let mut x: Vec<Vector3<f64>> = model.reference.clone();
    if let Some(guess) = initial_guess {
        if guess.len() != n {
            return Err(FeError::Settings(format!("initial guess has {} vertices, mesh {n}", guess.len())));
        }
        for v in 0..n {
            for c in 0..3 {
                if !constraints.fixed[v][c] {
                    x[v][c] += guess[v][c];
                }
            }
        }
    }
    let mut t_done = 0.0;
    let mut dt = 1.0 / settings.initial_steps as f64;
    let mut steps = Vec::new();
    let mut cutbacks = 0;
    while t_done < 1.0 - 1e-12 {
        let t = (t_done + dt).min(1.0);
        let mut trial = x.clone();
        for (v, (xv, fixed)) in trial.iter_mut().zip(&constraints.fixed).enumerate() {
            if fixed.iter().any(|&f| f) {
                let u = (constraints.displacement)(t, v);
                for c in (0..3).filter(|&c| fixed[c]) {
                    xv[c] = model.reference[v][c] + u[c];
                }
            }
        }
        let load = StepLoad { pressure: loads.pressure * t, nodal: &loads.nodal_forces, scale: t };
        let mut monitor = |r: f64| {
            iterations += 1;
            stage.value("residual", iterations, r);
        };
        match newton(model, &mut system, &mut trial, &load, settings, &mut monitor) {
            Ok(report) => {
                x = trial;
                t_done = t;
                steps.push(StepReport { load_factor: t, ..report });
                let number = steps.len() as u64;
                stage.progress((1000.0 * t).round().clamp(0.0, 1000.0) as u64);
                stage.value("load factor", number, t);
                stage.value("newton iterations", number, report.iterations as f64);
                stage.value("step residual", number, report.residual);
                if report.iterations <= 4 {
                    dt *= 1.5;
                }
            }
            Err(failure) => {
                cutbacks += 1;
                if cutbacks > settings.max_cutbacks {
                    return Err(FeError::Diverged {
                        step: steps.len() + 1,
                        load_factor: t,
                        last_converged: t_done,
                        cutbacks,
                        residual: failure.residual,
                        displacement: failure.displacement,
                        reason: failure.reason,
                    });
                }
                dt *= 0.5;
                stage.note(&format!(
                    "load step to t = {t:.6} failed ({}); cut-back {cutbacks}, increment {dt:.3e}",
                    failure.reason
                ));
            }
        }
    }
    Ok(StaticSolution { positions: x, steps, cutbacks })
}

/// The loads of one step.
struct StepLoad<'a> {
    pressure: f64,
    nodal: &'a [Vector3<f64>],
    scale: f64,
}

/// Subtracts the dead nodal loads from the assembled residual (and adds their work).
fn apply_nodal(
    system: &System,
    load: &StepLoad,
    residual: &mut [f64],
    x: &[Vector3<f64>],
    reference: &[Vector3<f64>],
) -> f64 {
    let mut work = 0.0;
    for (v, f) in load.nodal.iter().enumerate() {
        for c in 0..3 {
            let d = system.dof_to_free[3 * v + c];
            if d != u32::MAX {
                residual[d as usize] -= load.scale * f[c];
            }
            work += load.scale * f[c] * (x[v][c] - reference[v][c]);
        }
    }
    work
}

/// Residual norm at `x`, or `None` when a triangle inverts or the material overflows.
fn residual_norm(model: &ShellModel, system: &mut System, x: &[Vector3<f64>], load: &StepLoad) -> Option<f64> {
    let mut residual = model.assemble(system, x, load.pressure, false).ok()?.residual;
    apply_nodal(system, load, &mut residual, x, &model.reference);
    let r = norm(&residual);
    r.is_finite().then_some(r)
}

fn newton(
    model: &ShellModel,
    system: &mut System,
    x: &mut [Vector3<f64>],
    load: &StepLoad,
    settings: &StaticSettings,
    monitor: &mut dyn FnMut(f64),
) -> Result<StepReport, NewtonFailure> {
    let fail = |residual, displacement, reason: String| NewtonFailure { residual, displacement, reason };
    let mut r0 = None;
    let mut last_step = f64::NAN;
    for iteration in 0..=settings.max_iterations {
        let mut assembled =
            model.assemble(system, x, load.pressure, true).map_err(|e| fail(f64::NAN, last_step, e.to_string()))?;
        assembled.energy -= apply_nodal(system, load, &mut assembled.residual, x, &model.reference);
        let r = norm(&assembled.residual);
        monitor(r);
        let r_first = *r0.get_or_insert(r);
        if !r.is_finite() {
            return Err(fail(r, last_step, "non-finite residual".into()));
        }
        if r <= settings.residual_tolerance * r_first || r <= settings.absolute_residual {
            return Ok(StepReport { load_factor: 0.0, iterations: iteration, residual: r, energy: assembled.energy });
        }
        if iteration == settings.max_iterations {
            break;
        }
        let values = assembled.values.ok_or_else(|| fail(r, last_step, "tangent missing".into()))?;
        let mut d: Vec<f64> = assembled.residual.iter().map(|v| -v).collect();
        system.solve(values, &mut d).map_err(|e| fail(r, last_step, e.to_string()))?;
        last_step = norm(&d);
        let displacement: f64 = x.iter().zip(&model.reference).map(|(a, b)| (a - b).norm_squared()).sum::<f64>().sqrt();
        if last_step <= settings.displacement_tolerance * displacement && r <= 1e-4 * r_first {
            return Ok(StepReport { load_factor: 0.0, iterations: iteration, residual: r, energy: assembled.energy });
        }
        let mut alpha = model.contact_step_limit(system, x, &d, 1.0);
        let mut accepted = false;
        for _ in 0..settings.max_line_search {
            let mut trial = x.to_vec();
            system.add_free(&mut trial, &d, alpha);
            if residual_norm(model, system, &trial, load).is_some_and(|rt| rt < r) {
                x.copy_from_slice(&trial);
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted && r <= 1e-5 * r_first {
            // Round-off floor of the internal forces: no further decrease is possible.
            return Ok(StepReport { load_factor: 0.0, iterations: iteration, residual: r, energy: assembled.energy });
        }
        if !accepted {
            return Err(fail(r, last_step, "line search found no decrease of the residual".into()));
        }
    }
    Err(fail(f64::NAN, last_step, format!("no convergence in {} iterations", settings.max_iterations)))
}
