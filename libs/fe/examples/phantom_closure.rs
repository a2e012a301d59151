//! Closure of a coarse phantom valve under 75 mmHg with contact: minimum mid-surface gap,
//! whether the leaflets coapt (pairs of different leaflets in contact), timings.
//! `cargo run --release -p vt-fe --example phantom_closure [radial_intervals]`

use std::time::Instant;

use nalgebra::Vector3;
use vt_fe::{
    solve_dynamic, Constraints, ContactSettings, DynamicLoads, DynamicSettings, Integrator, ShellModel, ShellSettings,
    MMHG_IN_MPA,
};
use vt_phantom::{Age, Phantom, PhantomSpec, ValveType};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let radial_intervals = std::env::args().nth(1).map_or(Ok(8), |s| s.parse())?;
    let phantom = Phantom::build(&PhantomSpec { radial_intervals, ..PhantomSpec::new(ValveType::Tav, Age::Adult) })?;
    let mesh = &phantom.open_valve_mesh;
    let h = phantom.thickness_mm;
    let contact = ContactSettings::for_thickness(h);
    let settings = ShellSettings {
        thickness: h,
        contact: std::env::var("NOCONTACT").is_err().then_some(contact),
        ..Default::default()
    };
    let model = ShellModel::new(mesh, settings)?;
    // Gap measures always use the contact search, also for a run without contact (NOCONTACT=1).
    let probe = ShellModel::new(mesh, ShellSettings { contact: Some(contact), ..settings })?;
    let constraints = Constraints::attached_ramped(&model, vec![Vector3::zeros(); mesh.vertices.len()])?;
    let p = 75.0 * MMHG_IN_MPA;
    let ramp = 0.05;
    let loads = DynamicLoads { pressure: Box::new(move |t: f64| p * (t / ramp).min(1.0)) };
    let dynamic = DynamicSettings {
        end_time: 0.1,
        initial_step: 1e-3,
        max_step: 5e-3,
        integrator: Integrator::GeneralizedAlpha { rho_inf: 0.0 },
        ..Default::default()
    };
    let start = Instant::now();
    let run = solve_dynamic(&model, &loads, &constraints, None, &dynamic, &vt_observe::Silent);
    let seconds = start.elapsed().as_secs_f64();
    let iterations: usize = run.frames.iter().map(|f| f.iterations).sum();
    println!(
        "{} triangles, {} vertices, h = {h} mm: {} steps, {iterations} Newton iterations, {seconds:.2} s, error: {:?}",
        mesh.triangles.len(),
        mesh.vertices.len(),
        run.frames.len(),
        run.error.as_ref().map(|e| e.to_string())
    );
    let Some(last) = run.frames.last() else { return Ok(()) };
    let x = &last.positions;
    let min_gap = probe.min_contact_distance(x, 3.0 * h);
    let min_over_frames = run
        .frames
        .iter()
        .filter_map(|f| probe.min_contact_distance(&f.positions, 3.0 * h))
        .fold(f64::INFINITY, f64::min);
    println!("minimum gap over all {} frames: {min_over_frames:.4} mm", run.frames.len());
    let coapting = probe.coapting_pairs(x);
    let centre: f64 = mesh
        .vertices
        .iter()
        .zip(x)
        .zip(&mesh.boundary)
        .filter(|(_, b)| **b == vt_mesh::BoundaryTag::FreeEdge)
        .map(|((_, p), _)| p.xy().norm())
        .fold(f64::INFINITY, f64::min);
    println!(
        "t = {:.4} s: min gap {min_gap:?} mm (ξ = {h}), leaflet–leaflet pairs in contact {coapting}, free edge \
         closest to the axis at {centre:.3} mm",
        last.time
    );
    Ok(())
}
