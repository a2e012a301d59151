//! `valvetrack medial`: the tagged leaflet mid-surface mesh of a case (DESIGN §1 step 2).

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use nalgebra::{Point3, Vector3};
use vt_medial::{MedialParams, ValveAxis};
use vt_observe::Observer;

/// Extract (or import) the leaflet mid-surface and mesh it for the FE model.
///
/// Without --from-surface (and no medial_surface in the manifest) the mid-surface is
/// extracted from the open segmentation: valve axis from the leaflet voxels, thickness
/// midpoints along radial rays, a smooth fit, an isotropic remesh. With a surface file
/// (VTK, VTP, PLY, STL) it is cleaned, oriented, remeshed and tagged the same way.
/// Writes triangles with the cell arrays `leaflet` (label) and `thickness` (mm) and the
/// point arrays `boundary` (0 interior, 1 attached, 2 free edge) and `commissure`.
#[derive(clap::Args)]
pub struct Args {
    /// The case manifest (case.yaml).
    case: PathBuf,
    /// Output mesh (.vtk or .vtp).
    #[arg(long)]
    out: PathBuf,
    /// Target edge length in mm.
    #[arg(long, default_value_t = 0.4)]
    edge_mm: f64,
    /// A medial surface made elsewhere (overrides the manifest's medial_surface).
    #[arg(long)]
    from_surface: Option<PathBuf>,
    /// Valve axis centre "x,y,z" (RAS mm) on the nadir plane, instead of the estimate.
    #[arg(long, requires = "axis_direction", value_parser = parse_vector)]
    axis_centre: Option<Vector3<f64>>,
    /// Valve axis direction "x,y,z" toward the aorta, instead of the estimate.
    #[arg(long, requires = "axis_centre", value_parser = parse_vector)]
    axis_direction: Option<Vector3<f64>>,
}

fn parse_vector(text: &str) -> Result<Vector3<f64>, String> {
    let parts: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>().map_err(|e| format!("{s:?}: {e}")))
        .collect::<Result<_, _>>()?;
    match parts.as_slice() {
        [x, y, z] => Ok(Vector3::new(*x, *y, *z)),
        _ => Err(format!("{text:?}: expected three comma-separated numbers x,y,z")),
    }
}

pub fn run(args: Args, observer: &dyn Observer) -> Result<()> {
    let (case, warnings) = vt_case::Case::load(&args.case)?;
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    let seg = case.read_open_segmentation()?;
    let labels: Vec<u16> = case.manifest.leaflet_labels.values().copied().collect();
    if labels.is_empty() {
        bail!("{}: leaflet_labels is empty; expected at least one leaflet label", args.case.display());
    }
    let thickness = vt_case::effective_thickness_mm(&case.manifest);
    let axis = match (args.axis_centre, args.axis_direction) {
        (Some(c), Some(d)) => Some(ValveAxis::new(Point3::from(c), d)?),
        _ => None,
    };
    let params = MedialParams { edge_mm: args.edge_mm, axis, ..MedialParams::default() };
    let surface = args.from_surface.clone().or_else(|| case.medial_surface());
    let medial = match &surface {
        Some(path) => vt_medial::import_medial_surface(path, &seg, &labels, thickness, &params, observer)
            .with_context(|| format!("importing the medial surface {}", path.display()))?,
        None => vt_medial::extract_medial_surface(&seg, &labels, thickness, &params, observer)
            .with_context(|| format!("extracting the medial surface of {}", args.case.display()))?,
    };
    let mesh = &medial.mesh;
    vt_mesh::write_mesh_auto(&args.out, mesh).with_context(|| format!("writing {}", args.out.display()))?;
    let stats = mesh.stats()?;
    let lengths = mesh.edge_lengths();
    let within = lengths.iter().filter(|&&l| (l - args.edge_mm).abs() <= 0.25 * args.edge_mm).count();
    let source = surface
        .map_or("extracted from the open segmentation".to_string(), |p| format!("imported from {}", p.display()));
    println!("{}: {} ({source})", case.manifest.case_id, args.out.display());
    let a = &medial.axis;
    println!(
        "  axis: centre ({:.2}, {:.2}, {:.2}) mm, direction ({:.3}, {:.3}, {:.3})",
        a.centre.x, a.centre.y, a.centre.z, a.direction.x, a.direction.y, a.direction.z
    );
    for (name, label) in &case.manifest.leaflet_labels {
        let tris = stats.triangles_per_leaflet.get(label).copied().unwrap_or(0);
        let area = stats.area_per_leaflet.get(label).copied().unwrap_or(0.0);
        println!("  leaflet {name} (label {label}): {tris} triangles, {area:.1} mm²");
    }
    println!(
        "  edges: min {:.3} mean {:.3} max {:.3} mm; {:.1} % within ±25 % of {} mm",
        stats.edge_length_min,
        stats.edge_length_mean,
        stats.edge_length_max,
        100.0 * within as f64 / lengths.len().max(1) as f64,
        args.edge_mm
    );
    println!("  minimum angle {:.1}°; thickness {thickness} mm", stats.min_angle_deg);
    println!(
        "  boundary: {} loops, attached {:.1} mm, free edge {:.1} mm",
        stats.boundary_loops, stats.boundary_lengths.attached, stats.boundary_lengths.free_edge
    );
    Ok(())
}
