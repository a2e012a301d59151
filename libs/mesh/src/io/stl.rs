//! STL reader (ascii and binary) via stl_io, which merges corners with identical bits.
//! Triangles whose corners coincide after that merge have no area and no neighbours;
//! they are dropped (common in exported STL files) rather than failing the read.

use std::path::Path;

use nalgebra::Point3;

use super::assemble::{FaceKind, RawMesh};
use super::file_error;
use crate::{MeshError, TriMesh};

pub(crate) fn parse(bytes: &[u8], path: &Path) -> Result<TriMesh, MeshError> {
    let named = name_anonymous_solid(bytes);
    let mut reader = std::io::Cursor::new(named.as_deref().unwrap_or(bytes));
    let stl = stl_io::read_stl(&mut reader).map_err(|e| file_error(path, format!("STL: {e}")))?;
    let mut raw = RawMesh {
        vertices: stl.vertices.iter().map(|v| Point3::new(v[0] as f64, v[1] as f64, v[2] as f64)).collect(),
        ..RawMesh::default()
    };
    for (f, face) in stl.faces.iter().enumerate() {
        let [a, b, c] = face.vertices;
        if a == b || b == c || a == c {
            continue;
        }
        let ids: Option<Vec<u32>> = [a, b, c].iter().map(|&v| u32::try_from(v).ok()).collect();
        let ids = ids.ok_or_else(|| file_error(path, format!("STL: triangle {f} has a vertex index beyond u32")))?;
        raw.push_face(FaceKind::Polygon, ids);
    }
    raw.into_trimesh(path, "STL")
}

/// stl_io only recognises ASCII STL whose first line names the solid ("solid NAME");
/// meshio and other writers emit a bare "solid". Such a file gets a name added.
fn name_anonymous_solid(bytes: &[u8]) -> Option<Vec<u8>> {
    let rest = bytes.strip_prefix(b"solid")?;
    let line_end = rest.iter().position(|&b| b == b'\n')?;
    if !rest[..line_end].iter().all(|b| b.is_ascii_whitespace()) {
        return None;
    }
    let mut named = b"solid unnamed".to_vec();
    named.extend_from_slice(&rest[line_end..]);
    Some(named)
}
