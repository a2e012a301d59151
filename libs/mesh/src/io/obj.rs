//! Wavefront OBJ reader via tobj (positions only; polygons triangulated as fans; points,
//! lines, normals, texture coordinates and materials ignored). Several objects or groups
//! become one mesh, their vertex lists concatenated.

use std::path::Path;

use nalgebra::Point3;

use super::assemble::{FaceKind, RawMesh};
use super::file_error;
use crate::{MeshError, TriMesh};

pub(crate) fn parse(bytes: &[u8], path: &Path) -> Result<TriMesh, MeshError> {
    let options = tobj::LoadOptions { triangulate: true, single_index: false, ignore_points: true, ignore_lines: true };
    let mut reader = std::io::BufReader::new(bytes);
    let (models, _materials) = tobj::load_obj_buf(&mut reader, &options, |_| Err(tobj::LoadError::OpenFileFailed))
        .map_err(|e| file_error(path, format!("OBJ: {e}")))?;
    let mut raw = RawMesh::default();
    for (m, model) in models.iter().enumerate() {
        let mesh = &model.mesh;
        if mesh.positions.len() % 3 != 0 || mesh.indices.len() % 3 != 0 {
            return Err(file_error(path, format!("OBJ: object {m} ('{}') is not made of whole triangles", model.name)));
        }
        let base = raw.vertices.len();
        raw.vertices.extend(mesh.positions.chunks_exact(3).map(|p| Point3::new(p[0], p[1], p[2])));
        let nv = mesh.positions.len() / 3;
        for (t, tri) in mesh.indices.chunks_exact(3).enumerate() {
            if let Some(&bad) = tri.iter().find(|&&v| v as usize >= nv) {
                return Err(file_error(path, format!("OBJ: object {m} triangle {t} refers to vertex {bad} of {nv}")));
            }
            let ids: Option<Vec<u32>> = tri.iter().map(|&v| u32::try_from(base + v as usize).ok()).collect();
            raw.push_face(FaceKind::Polygon, ids.ok_or_else(|| file_error(path, "OBJ: more than 2³² vertices"))?);
        }
    }
    raw.into_trimesh(path, "OBJ")
}
