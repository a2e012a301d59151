//! Closure benchmark: the adult TAV phantom (systolic root dilated 3 %/7 %, so the annulus
//! contracts on closure) closed by 75 mmHg with contact, generalised-α (ρ∞ = 0), pressure and
//! annulus motion ramped over 50 ms, to 0.1 s, at several mesh sizes. Each size runs in its own
//! process so that the peak memory (VmHWM) is its own.
//! `cargo run --release -p vt-fe --example closure_benchmark [radial_intervals ...]`
//! (default 15 22 31: about 2 000, 4 000 and 8 000 triangles).

use std::process::Command;
use std::sync::Mutex;
use std::time::Instant;

use nalgebra::Vector3;
use vt_fe::{
    closure_metrics, solve_dynamic, Constraints, ContactSettings, DynamicLoads, DynamicSettings, Integrator,
    ShellModel, ShellSettings, MMHG_IN_MPA,
};
use vt_observe::{Event, Observer};
use vt_phantom::{Age, MotionSpec, Phantom, PhantomSpec, RadialDilation, ValveType};

/// Keeps the named values of the run.
#[derive(Default)]
struct Values(Mutex<Vec<(String, f64)>>);

impl Observer for Values {
    fn event(&self, event: Event<'_>) {
        let verbose = std::env::var_os("VERBOSE").is_some();
        match event {
            Event::Value { name, value, iteration, .. } => {
                if verbose && name != "residual" {
                    eprintln!("{name} #{iteration}: {value}");
                }
                if let Ok(mut v) = self.0.lock() {
                    v.push((name.to_string(), value));
                }
            }
            Event::Note { text, .. } if verbose => eprintln!("note: {text}"),
            _ => {}
        }
    }
}

impl Values {
    fn sum(&self, name: &str) -> f64 {
        self.0.lock().map(|v| v.iter().filter(|(n, _)| n == name).map(|(_, x)| x).sum()).unwrap_or(f64::NAN)
    }
}

fn peak_memory_mib() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let kib = status
        .lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse::<f64>().ok());
    kib.map_or(f64::NAN, |k| k / 1024.0)
}

/// One closure; prints one table row.
fn run_one(radial_intervals: usize) -> Result<(), Box<dyn std::error::Error>> {
    let motion = MotionSpec { open_dilation: Some(RadialDilation { annulus: 0.03, stj: 0.07 }), ..Default::default() };
    let spec = PhantomSpec { radial_intervals, motion, ..PhantomSpec::new(ValveType::Tav, Age::Adult) };
    let phantom = Phantom::build(&spec)?;
    let mesh = &phantom.open_valve_mesh;
    let h = phantom.thickness_mm;
    let settings =
        ShellSettings { thickness: h, contact: Some(ContactSettings::for_thickness(h)), ..Default::default() };
    let start = Instant::now();
    let model = ShellModel::new(mesh, settings)?;
    let annulus = phantom.annulus_displacement();
    let ramp = 0.05;
    let ramped = Constraints::attached_ramped(&model, annulus)?;
    let constraints =
        Constraints { displacement: Box::new(move |t, v| (ramped.displacement)((t / ramp).min(1.0), v)), ..ramped };
    let p = 75.0 * MMHG_IN_MPA;
    let loads = DynamicLoads { pressure: Box::new(move |t: f64| p * (t / ramp).min(1.0)) };
    let dynamic = DynamicSettings {
        end_time: 0.1,
        initial_step: 1e-3,
        max_step: 5e-3,
        integrator: Integrator::GeneralizedAlpha { rho_inf: 0.0 },
        ..Default::default()
    };
    let values = Values::default();
    let run = solve_dynamic(&model, &loads, &constraints, None, &dynamic, &values);
    let seconds = start.elapsed().as_secs_f64();
    let last = run.frames.last().ok_or("no converged step")?;
    let metrics = closure_metrics(&model, mesh, &last.positions, Vector3::zeros(), Vector3::z())?;
    let min_gap_all = run
        .frames
        .iter()
        .filter_map(|f| model.min_contact_distance(&f.positions, 3.0 * h))
        .fold(f64::INFINITY, f64::min);
    let iterations: usize = run.frames.iter().map(|f| f.iterations).sum();
    let status = match &run.error {
        None => "ok".to_string(),
        Some(e) => format!("stopped at t = {:.4} s: {e}", last.time),
    };
    println!(
        "| {} | {} | {seconds:.1} | {} | {iterations} | {:.0} | {:.0} % | {:.0} | {:.3} | {:.1} | {:.1} % | {} |",
        mesh.triangles.len(),
        3 * mesh.vertices.len(),
        run.frames.len(),
        values.sum("factorisations"),
        100.0 * values.sum("linear solve seconds") / seconds,
        peak_memory_mib(),
        min_gap_all,
        metrics.coaptation_area,
        100.0 * metrics.mean_effective_strain,
        status
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--one") {
        let r = args.get(1).ok_or("--one needs radial_intervals")?.parse()?;
        return run_one(r);
    }
    let sizes: Vec<usize> =
        if args.is_empty() { vec![15, 22, 31] } else { args.iter().map(|a| a.parse()).collect::<Result<_, _>>()? };
    println!(
        "| triangles | DOF | wall s | steps | Newton iterations | factorisations | linear-solve share | peak MiB | \
         min gap mm (all frames) | coaptation area mm² | mean effective strain | status |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let exe = std::env::current_exe()?;
    for r in sizes {
        let out = Command::new(&exe).args(["--one", &r.to_string()]).output()?;
        print!("{}", String::from_utf8_lossy(&out.stdout));
        if !out.status.success() {
            println!("| radial {r}: failed: {} |", String::from_utf8_lossy(&out.stderr).trim());
        }
    }
    Ok(())
}
