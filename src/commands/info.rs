//! `valvetrack info`: what a NIfTI volume or a mesh file holds.

use std::path::PathBuf;

use anyhow::Result;
use serde_json::{json, Value};

use super::{file_kind, print_json, FileKind};

/// Show what a NIfTI volume or a mesh file holds.
///
/// Volumes: grid, voxel → RAS affine, data type, frames, scaling. Meshes: counts per
/// leaflet, edge lengths, triangle quality, boundary loops and their lengths by tag.
#[derive(clap::Args)]
pub struct Args {
    /// A NIfTI volume (.nii, .nii.gz) or a mesh (.vtk, .vtp, .ply, .stl, .obj).
    file: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<()> {
    let summary = match file_kind(&args.file)? {
        FileKind::Nifti => nifti_summary(&args)?,
        FileKind::Mesh => mesh_summary(&args)?,
    };
    if args.json {
        print_json(&summary)
    } else {
        print_text(&summary, 0);
        Ok(())
    }
}

fn nifti_summary(args: &Args) -> Result<Value> {
    let info = vt_volume::read_header(&args.file)?;
    let g = &info.geometry;
    let affine = g.affine();
    Ok(json!({
        "kind": "nifti",
        "file": args.file,
        "dims": info.dims,
        "frames": info.frames,
        "datatype": format!("{:?}", info.datatype).to_lowercase(),
        "spacing_mm": g.spacing.as_slice(),
        "origin_ras_mm": g.origin.as_slice(),
        "direction": (0..3).map(|r| (0..3).map(|c| g.direction[(r, c)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "affine": (0..4).map(|r| (0..4).map(|c| affine[(r, c)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "geometry_from": format!("{:?}", info.geometry_source).to_lowercase(),
        "scl_slope": info.scl_slope,
        "scl_inter": info.scl_inter,
        "frame_interval": info.frame_interval,
        "has_text_fields": info.has_text_fields,
    }))
}

fn mesh_summary(args: &Args) -> Result<Value> {
    let mesh = vt_mesh::read_mesh(&args.file)?;
    let s = mesh.stats()?;
    let per_leaflet: serde_json::Map<String, Value> = s
        .triangles_per_leaflet
        .iter()
        .map(|(id, n)| {
            let area = s.area_per_leaflet.get(id).copied().unwrap_or(0.0);
            (id.to_string(), json!({"triangles": n, "area_mm2": area}))
        })
        .collect();
    Ok(json!({
        "kind": "mesh",
        "file": args.file,
        "vertices": s.vertices,
        "triangles": s.triangles,
        "leaflets": per_leaflet,
        "edge_length_mm": {"min": s.edge_length_min, "mean": s.edge_length_mean, "max": s.edge_length_max},
        "min_angle_deg": s.min_angle_deg,
        "min_radius_ratio": s.min_radius_ratio,
        "boundary_loops": s.boundary_loops,
        "boundary_length_mm": {
            "attached": s.boundary_lengths.attached,
            "free_edge": s.boundary_lengths.free_edge,
            "untagged": s.boundary_lengths.untagged,
            "mixed": s.boundary_lengths.mixed,
        },
        "point_arrays": mesh.point_data.iter().map(|a| &a.name).collect::<Vec<_>>(),
        "cell_arrays": mesh.cell_data.iter().map(|a| &a.name).collect::<Vec<_>>(),
    }))
}

/// Indented `key: value` lines, numbers with 4 significant decimals.
fn print_text(value: &Value, indent: usize) {
    let pad = " ".repeat(indent);
    if let Value::Object(map) = value {
        for (k, v) in map {
            match v {
                Value::Object(_) => {
                    println!("{pad}{k}:");
                    print_text(v, indent + 2);
                }
                _ => println!("{pad}{k}: {}", compact(v)),
            }
        }
    }
}

fn compact(v: &Value) -> String {
    match v {
        Value::Number(n) => match n.as_f64() {
            Some(f) if n.is_f64() => format!("{f:.4}"),
            _ => n.to_string(),
        },
        Value::String(s) => s.clone(),
        Value::Array(items) => format!("[{}]", items.iter().map(compact).collect::<Vec<_>>().join(", ")),
        other => other.to_string(),
    }
}
