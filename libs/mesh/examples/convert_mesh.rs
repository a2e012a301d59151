//! Reads a mesh in any supported format and writes it as .vtk/.vtp (by extension, or
//! `--ascii` for ASCII/ascii encodings); prints a one-line summary. Used for interop
//! checks against VTK/ParaView and meshio.
//!
//! cargo run -p vt-mesh --example convert_mesh -- IN OUT [--ascii] [--grid]
//! (`--grid`: .vtk as UNSTRUCTURED_GRID, for meshio)

use vt_mesh::{read_mesh, write_mesh, MeshFormat};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(input), Some(output)) = (args.first(), args.get(1)) else {
        return Err("usage: convert_mesh IN OUT [--ascii]".into());
    };
    let ascii = args.iter().any(|a| a == "--ascii");
    let grid = args.iter().any(|a| a == "--grid");
    let mesh = read_mesh(input)?;
    let format = match (output.to_ascii_lowercase().ends_with(".vtp"), ascii, grid) {
        (true, false, _) => MeshFormat::VtpBinary,
        (true, true, _) => MeshFormat::VtpAscii,
        (false, false, false) => MeshFormat::VtkBinary,
        (false, true, false) => MeshFormat::VtkAscii,
        (false, false, true) => MeshFormat::VtkGridBinary,
        (false, true, true) => MeshFormat::VtkGridAscii,
    };
    write_mesh(output, &mesh, format)?;
    let names: Vec<String> = mesh
        .point_data
        .iter()
        .map(|a| format!("P:{}/{}", a.name, a.components))
        .chain(mesh.cell_data.iter().map(|a| format!("C:{}/{}", a.name, a.components)))
        .collect();
    println!(
        "{} vertices, {} triangles, leaflets {:?}, area {:.6}, arrays [{}]",
        mesh.vertices.len(),
        mesh.triangles.len(),
        mesh.leaflet_ids(),
        mesh.total_area(),
        names.join(" ")
    );
    Ok(())
}
