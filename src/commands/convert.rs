//! `valvetrack convert`: re-write a volume or a mesh in another format or data type.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use vt_volume::VoxelType;

use super::{file_kind, FileKind};

/// Convert a volume or a mesh to another format or data type.
///
/// Volumes: data type, compression by extension (.nii.gz), one frame of a 4D file.
/// Meshes: .vtk/.vtp/.ply/.stl/.obj in; .vtk or .vtp out.
/// Volumes are written with sform = qform (code 1) and no header text fields.
#[derive(clap::Args)]
pub struct Args {
    input: PathBuf,
    output: PathBuf,
    /// Output voxel type (volumes): u8, i16, u16, i32, f32, f64. Default: the input's.
    #[arg(long, value_parser = parse_voxel_type)]
    dtype: Option<VoxelType>,
    /// Frame of a 4D volume to extract (0-based).
    #[arg(long)]
    frame: Option<usize>,
    /// Read the volume as a label map (no intensity scaling; integer labels 0–65535).
    #[arg(long)]
    labels: bool,
    /// Write a .vtk mesh as ASCII instead of binary.
    #[arg(long)]
    ascii: bool,
    /// Write a .vtk mesh as an UNSTRUCTURED_GRID of triangles instead of POLYDATA
    /// (for readers such as meshio that do not take PolyData).
    #[arg(long)]
    unstructured_grid: bool,
}

fn parse_voxel_type(s: &str) -> Result<VoxelType, String> {
    Ok(match s {
        "u8" | "uint8" => VoxelType::U8,
        "i16" | "int16" => VoxelType::I16,
        "u16" | "uint16" => VoxelType::U16,
        "i32" | "int32" => VoxelType::I32,
        "f32" | "float32" => VoxelType::F32,
        "f64" | "float64" => VoxelType::F64,
        _ => return Err(format!("unknown voxel type '{s}', expected u8, i16, u16, i32, f32 or f64")),
    })
}

pub fn run(args: Args) -> Result<()> {
    match (file_kind(&args.input)?, file_kind(&args.output)?) {
        (FileKind::Nifti, FileKind::Nifti) => convert_volume(&args),
        (FileKind::Mesh, FileKind::Mesh) => convert_mesh(&args),
        _ => bail!("{} → {}: cannot convert between a volume and a mesh", args.input.display(), args.output.display()),
    }
}

fn convert_volume(args: &Args) -> Result<()> {
    let info = vt_volume::read_header(&args.input)?;
    let dtype = args.dtype.unwrap_or(info.datatype);
    if args.labels {
        let labels = vt_volume::read_labels(&args.input, args.frame)?;
        vt_volume::write_labels(&args.output, &labels, dtype)?;
    } else {
        // Double precision so that every stored type, float64 included, converts exactly.
        let gray = vt_volume::read_gray_f64(&args.input, args.frame)?;
        vt_volume::write_scalar(&args.output, &gray, dtype)?;
    }
    Ok(())
}

fn convert_mesh(args: &Args) -> Result<()> {
    use vt_mesh::MeshFormat;
    let mesh = vt_mesh::read_mesh(&args.input)?;
    let is_vtk = args.output.extension().is_some_and(|e| e.eq_ignore_ascii_case("vtk"));
    if !is_vtk && (args.ascii || args.unstructured_grid) {
        bail!("--ascii and --unstructured-grid apply to .vtk output only, not {}", args.output.display());
    }
    let format = match (is_vtk, args.ascii, args.unstructured_grid) {
        (false, ..) => None,
        (true, false, false) => Some(MeshFormat::VtkBinary),
        (true, true, false) => Some(MeshFormat::VtkAscii),
        (true, false, true) => Some(MeshFormat::VtkGridBinary),
        (true, true, true) => Some(MeshFormat::VtkGridAscii),
    };
    match format {
        Some(f) => vt_mesh::write_mesh(&args.output, &mesh, f),
        None => vt_mesh::write_mesh_auto(&args.output, &mesh),
    }
    .with_context(|| format!("writing {}", args.output.display()))
}
