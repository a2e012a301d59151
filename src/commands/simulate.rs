//! `valvetrack simulate`: valve closure of a tagged leaflet mesh (FE shell model).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::ValueEnum;
use nalgebra::Vector3;
use vt_fe::{
    solve_dynamic, write_feb, Constraints, ContactSettings, DynamicLoads, DynamicSettings, FebProblem, Integrator,
    ShellModel, ShellSettings, MMHG_IN_MPA,
};
use vt_mesh::BoundaryTag;

/// Simulate valve closure: uniform aortic-side pressure on the leaflet shells, the
/// annulus (attached vertices) held or moved, free edges free, leaflet contact,
/// implicit dynamics. Writes frame_NNNN.vtk (F, E, areal stretch per triangle) and
/// frames.tsv into --out.
///
/// MESH is a tagged mesh from `valvetrack medial` or a phantom's truth/: cell array
/// `leaflet`, point array `boundary` (1 = attached, 2 = free edge), normals toward
/// the aortic side. Material: the paper's Lee–Sacks parameters (Table 1).
/// `--export-feb FILE` writes the same model as an FEBio 4.0 file before solving.
#[derive(clap::Args)]
pub struct Args {
    mesh: PathBuf,
    #[arg(long)]
    out: PathBuf,
    /// Patient group: sets the default pressure (75 / 45 mmHg) and thickness (1.2 / 1.0 mm).
    #[arg(long, value_enum, default_value = "adult")]
    group: GroupArg,
    #[arg(long)]
    pressure_mmhg: Option<f64>,
    #[arg(long)]
    thickness_mm: Option<f64>,
    /// A mesh with the same vertices in the same order whose attached vertices give the
    /// annulus position at the end of the ramp (e.g. moved through the direct registration).
    #[arg(long)]
    annulus_target: Option<PathBuf>,
    /// Time over which pressure and annulus motion are ramped in, s.
    #[arg(long, default_value_t = 0.05)]
    ramp_s: f64,
    /// Simulated time, s.
    #[arg(long, default_value_t = 0.1)]
    end_s: f64,
    /// Leaflets may pass through each other (for comparison only).
    #[arg(long)]
    no_contact: bool,
    /// Also write the same model (tri3 shells, material, loads, annulus motion, contact,
    /// dynamic control) as an FEBio 4.0 input file, before solving.
    #[arg(long, value_name = "FILE")]
    export_feb: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
enum GroupArg {
    Adult,
    Pediatric,
}

pub fn run(args: Args, bars: &crate::progress::ProgressBars) -> Result<()> {
    if !(args.ramp_s > 0.0 && args.end_s >= args.ramp_s) {
        bail!("--ramp-s must be > 0 and at most --end-s (got {} and {})", args.ramp_s, args.end_s);
    }
    let mesh = vt_mesh::read_mesh(&args.mesh)?;
    let (default_p, default_h) = match args.group {
        GroupArg::Adult => (75.0, 1.2),
        GroupArg::Pediatric => (45.0, 1.0),
    };
    let (pressure_mmhg, h) = (args.pressure_mmhg.unwrap_or(default_p), args.thickness_mm.unwrap_or(default_h));
    if !mesh.boundary.contains(&BoundaryTag::Attached) {
        bail!(
            "{}: no vertex is tagged attached (point array `boundary` = 1): the annulus is undefined",
            args.mesh.display()
        );
    }
    let target = match &args.annulus_target {
        None => vec![Vector3::zeros(); mesh.vertices.len()],
        Some(path) => {
            let t = vt_mesh::read_mesh(path)?;
            if t.vertices.len() != mesh.vertices.len() {
                bail!("{}: {} vertices, the mesh has {}", path.display(), t.vertices.len(), mesh.vertices.len());
            }
            t.vertices.iter().zip(&mesh.vertices).map(|(a, b)| a - b).collect()
        }
    };
    let settings = ShellSettings {
        thickness: h,
        contact: (!args.no_contact).then(|| ContactSettings::for_thickness(h)),
        ..Default::default()
    };
    let model = ShellModel::new(&mesh, settings)
        .with_context(|| format!("building the shell model of {}", args.mesh.display()))?;
    // ρ∞ = 0 damps the high-frequency ringing of the impact at coaptation.
    let dynamic = DynamicSettings {
        end_time: args.end_s,
        initial_step: 1e-3,
        max_step: 5e-3,
        integrator: Integrator::GeneralizedAlpha { rho_inf: 0.0 },
        ..Default::default()
    };
    let p = pressure_mmhg * MMHG_IN_MPA;
    if let Some(path) = &args.export_feb {
        let problem = FebProblem {
            mesh: &mesh,
            thickness: h,
            material: settings.material,
            pressure: p,
            ramp_time: args.ramp_s,
            annulus_displacement: &target,
            annulus: settings.annulus,
            contact: settings.contact,
            dynamics: &dynamic,
        };
        write_feb(path, &problem).with_context(|| format!("exporting the FEBio model to {}", path.display()))?;
        println!("FEBio 4.0 model written to {}", path.display());
    }
    let ramp = args.ramp_s;
    let fixed = mesh.boundary.iter().map(|&b| [b == BoundaryTag::Attached; 3]).collect();
    let constraints = Constraints { fixed, displacement: Box::new(move |t, v| target[v] * (t / ramp).min(1.0)) };
    let loads = DynamicLoads { pressure: Box::new(move |t: f64| p * (t / ramp).min(1.0)) };
    let run = solve_dynamic(&model, &loads, &constraints, None, &dynamic, bars);
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let written = vt_fe::write_frames(&args.out, &mesh, &model, &run.frames)?;
    let iterations: usize = run.frames.iter().map(|f| f.iterations).sum();
    let end = run.frames.last().map_or(0.0, |f| f.time);
    println!(
        "{}: {} triangles, {pressure_mmhg} mmHg, thickness {h} mm: {} steps to t = {end:.4} s, {iterations} Newton iterations",
        args.mesh.display(),
        mesh.triangles.len(),
        run.frames.len()
    );
    if let (Some(last), false) = (run.frames.last(), args.no_contact) {
        if let Some(gap) = model.min_contact_distance(&last.positions, 3.0 * h) {
            println!(
                "  minimum mid-surface gap {gap:.3} mm; leaflet pairs in contact {}",
                model.coapting_pairs(&last.positions)
            );
        }
    }
    println!("  {} frames written to {}", written.len(), args.out.display());
    match run.error {
        Some(e) => Err(e).context(format!("the simulation stopped at t = {end:.4} s; the frames so far are kept")),
        None => Ok(()),
    }
}
