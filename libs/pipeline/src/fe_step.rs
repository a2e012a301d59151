//! Step 4: the FE closure of the open mid-surface with the annulus moved to its closed
//! position, the group's pressure and thickness, contact on (DESIGN §1 step 4).

use nalgebra::{Point3, Vector3};
use vt_fe::{
    solve_dynamic, Constraints, ContactSettings, DynamicLoads, DynamicSettings, Integrator, ShellModel, ShellSettings,
    MMHG_IN_MPA,
};
use vt_mesh::{BoundaryTag, TriMesh};
use vt_observe::Observer;
use vt_report::FeSummary;

use crate::{FeSettings, PipelineError};

/// One kept configuration of the closure.
#[derive(Debug, Clone)]
pub struct FeFrame {
    /// Simulated time (s); 0 for the open state.
    pub time_s: f64,
    /// The open mesh moved to this frame (same vertex order), with the FE's cell arrays
    /// `deformation_gradient`, `green_lagrange`, `areal_stretch` and point array `displacement`.
    pub mesh: TriMesh,
}

/// The kept frames (the first is the open state, the last the synthetic closed state).
#[derive(Debug, Clone)]
pub struct FeClosure {
    pub frames: Vec<FeFrame>,
    pub summary: FeSummary,
}

impl FeClosure {
    /// The synthetic closed mid-surface (the FE's last frame).
    pub fn last(&self) -> &TriMesh {
        // `fe_closure` never returns fewer than two frames.
        &self.frames[self.frames.len() - 1].mesh
    }
}

/// Runs the closure. `targets[v]` is the displacement of vertex v at the end of the ramp
/// (used for attached vertices only). A run that stops early is an error (the caller keeps
/// the direct result). Progress of the time stepping goes to `observer`.
pub fn fe_closure(
    mesh: &TriMesh,
    targets: &[Vector3<f64>],
    thickness_mm: f64,
    pressure_mmhg: f64,
    settings: &FeSettings,
    observer: &dyn Observer,
) -> Result<FeClosure, PipelineError> {
    if targets.len() != mesh.vertices.len() {
        return Err(fe_error(format!("{} annulus targets for {} vertices", targets.len(), mesh.vertices.len())));
    }
    if !mesh.boundary.contains(&BoundaryTag::Attached) {
        return Err(fe_error("no vertex of the open mesh is tagged attached: the annulus is undefined".into()));
    }
    let shell = ShellSettings {
        thickness: thickness_mm,
        contact: settings.contact.then(|| ContactSettings::for_thickness(thickness_mm)),
        ..Default::default()
    };
    let model = ShellModel::new(mesh, shell).map_err(|e| fe_error(e.to_string()))?;
    let ramp = settings.ramp_s;
    let fixed = mesh.boundary.iter().map(|&b| [b == BoundaryTag::Attached; 3]).collect();
    let targets = targets.to_vec();
    let constraints = Constraints { fixed, displacement: Box::new(move |t, v| targets[v] * (t / ramp).min(1.0)) };
    let p = pressure_mmhg * MMHG_IN_MPA;
    let loads = DynamicLoads { pressure: Box::new(move |t: f64| p * (t / ramp).min(1.0)) };
    let dynamic = DynamicSettings {
        end_time: settings.end_s,
        initial_step: settings.initial_step_s,
        max_step: settings.max_step_s,
        max_iterations: settings.max_iterations,
        max_retries: settings.max_retries,
        integrator: Integrator::GeneralizedAlpha { rho_inf: settings.rho_inf },
        ..Default::default()
    };
    let run = solve_dynamic(&model, &loads, &constraints, None, &dynamic, observer);
    let reached = run.frames.last().map_or(0.0, |f| f.time);
    let newton_iterations = run.frames.iter().map(|f| f.iterations).sum();
    let steps = run.frames.len();
    let radius = 3.0 * thickness_mm;
    let mut summary = FeSummary {
        converged: run.error.is_none(),
        steps,
        newton_iterations,
        min_gap_mm: radius,
        triangles: mesh.triangles.len(),
        simulated_time_s: reached,
    };
    if let Some(e) = run.error {
        if let Some(gap) = run.frames.last().and_then(|f| model.min_contact_distance(&f.positions, radius)) {
            summary.min_gap_mm = gap;
        }
        return Err(PipelineError::Fe {
            message: format!("{e} (stopped at t = {reached:.4e} s of {} s)", settings.end_s),
            summary: Some(summary),
        });
    }
    let times: Vec<f64> = run.frames.iter().map(|f| f.time).collect();
    let mut frames = Vec::with_capacity(settings.frames);
    for k in 0..settings.frames {
        let target = settings.end_s * k as f64 / (settings.frames - 1) as f64;
        let (time_s, positions): (f64, Vec<Vector3<f64>>) = if k == 0 {
            (0.0, model.reference_positions().to_vec())
        } else {
            let i =
                nearest_time(&times, target).ok_or_else(|| fe_error("the run produced no converged step".into()))?;
            (run.frames[i].time, run.frames[i].positions.clone())
        };
        if let Some(gap) = model.min_contact_distance(&positions, radius) {
            summary.min_gap_mm = summary.min_gap_mm.min(gap);
        }
        let frame = vt_fe::frame_mesh(mesh, &model, &positions).map_err(|e| fe_error(e.to_string()))?;
        frames.push(FeFrame { time_s, mesh: frame });
    }
    Ok(FeClosure { frames, summary })
}

fn fe_error(message: String) -> PipelineError {
    PipelineError::Fe { message, summary: None }
}

/// Index of the time closest to `target` (the later one on a tie).
fn nearest_time(times: &[f64], target: f64) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, &t) in times.iter().enumerate() {
        let d = (t - target).abs();
        if best.is_none_or(|(_, b)| d <= b) {
            best = Some((i, d));
        }
    }
    best.map(|(i, _)| i)
}

/// Vertex positions of a mesh as vectors (the FE's representation).
pub fn positions(mesh: &TriMesh) -> Vec<Vector3<f64>> {
    mesh.vertices.iter().map(|p| p.coords).collect()
}

/// The mesh with its vertices replaced (same topology, tags and arrays).
pub fn with_vertices(mesh: &TriMesh, vertices: Vec<Point3<f64>>) -> TriMesh {
    let mut out = mesh.clone();
    out.vertices = vertices;
    out
}

#[cfg(test)]
mod tests {
    use super::nearest_time;

    #[test]
    fn nearest_time_picks_the_closest_and_the_last_on_ties() {
        let t = [0.001, 0.0025, 0.004, 0.006];
        assert_eq!(nearest_time(&t, 0.0), Some(0));
        assert_eq!(nearest_time(&t, 0.003), Some(1));
        assert_eq!(nearest_time(&t, 0.0049), Some(2));
        assert_eq!(nearest_time(&[1.0, 2.0, 3.0], 2.5), Some(2));
        assert_eq!(nearest_time(&t, 1.0), Some(3));
        assert_eq!(nearest_time(&[], 1.0), None);
    }
}
