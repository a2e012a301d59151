//! Frames as meshes: the deformed mid-surface with per-triangle deformation gradient,
//! Green–Lagrange tensor (3×3, thickness component included) and areal stretch from the
//! reference, and their output as numbered VTK files with a table of times.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use vt_mesh::{DataArray, TriMesh};

use crate::dynamics::Frame;
use crate::{FeError, ShellModel};

/// The reference `mesh` moved to `positions`, with cell arrays `deformation_gradient` (9,
/// row-major), `green_lagrange` (9, row-major, world axes of the reference) and
/// `areal_stretch` (1), and the point array `displacement` (3). Leaflet ids and boundary tags
/// are those of `mesh`.
pub fn frame_mesh(mesh: &TriMesh, model: &ShellModel, positions: &[Vector3<f64>]) -> Result<TriMesh, FeError> {
    if positions.len() != mesh.vertices.len() || mesh.vertices.len() != model.vertex_count() {
        return Err(FeError::Settings(format!(
            "frame has {} positions, mesh {} vertices, model {}",
            positions.len(),
            mesh.vertices.len(),
            model.vertex_count()
        )));
    }
    let states = model.face_states(positions)?;
    let mut out = mesh.clone();
    let displacement: Vec<f64> = positions
        .iter()
        .zip(&mesh.vertices)
        .flat_map(|(x, p)| {
            let u = x - p.coords;
            [u.x, u.y, u.z]
        })
        .collect();
    out.vertices = positions.iter().map(|x| nalgebra::Point3::from(*x)).collect();
    let row_major = |m: nalgebra::Matrix3<f64>| (0..9).map(move |k| m[(k / 3, k % 3)]);
    let f: Vec<f64> = states.iter().flat_map(|s| row_major(s.deformation_gradient)).collect();
    let e: Vec<f64> = states.iter().flat_map(|s| row_major(s.green_lagrange)).collect();
    let a: Vec<f64> = states.iter().map(|s| s.areal_stretch).collect();
    let mesh_err = |e: vt_mesh::MeshError| FeError::Mesh(e.to_string());
    out.set_point_array(DataArray::new("displacement", 3, displacement)).map_err(mesh_err)?;
    out.set_cell_array(DataArray::new("deformation_gradient", 9, f)).map_err(mesh_err)?;
    out.set_cell_array(DataArray::new("green_lagrange", 9, e)).map_err(mesh_err)?;
    out.set_cell_array(DataArray::new("areal_stretch", 1, a)).map_err(mesh_err)?;
    Ok(out)
}

/// Writes `frame_0000.vtk`, `frame_0001.vtk`, … (time order) and `frames.tsv` (index, time,
/// file) into `dir`, all atomically. Returns the frame file paths.
pub fn write_frames(dir: &Path, mesh: &TriMesh, model: &ShellModel, frames: &[Frame]) -> Result<Vec<PathBuf>, FeError> {
    let mut table = String::from("index\ttime_s\tfile\n");
    let mut paths = Vec::with_capacity(frames.len());
    for (i, frame) in frames.iter().enumerate() {
        let name = format!("frame_{i:04}.vtk");
        let path = dir.join(&name);
        let m = frame_mesh(mesh, model, &frame.positions)?;
        vt_mesh::write_mesh_auto(&path, &m).map_err(|e| FeError::Mesh(format!("{}: {e}", path.display())))?;
        table.push_str(&format!("{i}\t{:.9e}\t{name}\n", frame.time));
        paths.push(path);
    }
    let table_path = dir.join("frames.tsv");
    vt_atomic_file::write_bytes(&table_path, table.as_bytes())
        .map_err(|e| FeError::Mesh(format!("{}: {e}", table_path.display())))?;
    Ok(paths)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_meshes::rectangle;
    use crate::ShellSettings;

    #[test]
    fn frames_round_trip_with_strain_arrays() {
        let mesh = rectangle(3, 2, 3.0, 2.0, 0.1, true);
        let model = ShellModel::new(&mesh, ShellSettings::default()).unwrap();
        // Uniform stretch 1.1 × 1.05: F = diag(1.1, 1.05, λ3), areal stretch 1.155.
        let positions: Vec<Vector3<f64>> =
            mesh.vertices.iter().map(|p| Vector3::new(1.1 * p.x, 1.05 * p.y, 0.0)).collect();
        let frames: Vec<Frame> = [0.5, 1.0]
            .iter()
            .map(|&time| Frame {
                time,
                positions: positions.clone(),
                velocities: vec![Vector3::zeros(); positions.len()],
                iterations: 1,
                strain_energy: 0.0,
                kinetic_energy: 0.0,
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let paths = write_frames(dir.path(), &mesh, &model, &frames).unwrap();
        assert_eq!(paths.len(), 2);
        let back = vt_mesh::read_mesh(&paths[1]).unwrap();
        let areal = back.cell_array("areal_stretch").unwrap();
        assert!(areal.values.iter().all(|a| (a - 1.155).abs() < 1e-6));
        let e = back.cell_array("green_lagrange").unwrap();
        assert!((e.values[0] - 0.5 * (1.21 - 1.0)).abs() < 1e-6 && (e.values[4] - 0.5 * (1.1025 - 1.0)).abs() < 1e-6);
        assert!(e.values[8] < 0.0, "thickness strain E33 = {} must be compressive", e.values[8]);
        assert_eq!(back.leaflet, mesh.leaflet);
        let table = std::fs::read_to_string(dir.path().join("frames.tsv")).unwrap();
        assert!(table.contains("1\t1.000000000e0\tframe_0001.vtk"));
    }
}
