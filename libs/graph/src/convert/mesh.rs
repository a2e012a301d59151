//! Triangle meshes (with their boundary codes and named arrays) and the medial model ↔
//! messages. Decoding checks every length and index before a mesh is built, then the
//! mesh's own invariants (`TriMesh::validate`).

use nalgebra::{Point3, Unit, Vector3};
use vt_medial::{MedialSurface, ValveAxis};
use vt_mesh::{BoundaryTag, DataArray, TriMesh};
use vt_msgs::{MedialModel, TriangleMesh};

use crate::GraphError;

type ArrayMsg = vt_msgs::DataArray;

fn array_to_msg(a: &DataArray) -> Result<ArrayMsg, GraphError> {
    let components = u32::try_from(a.components).map_err(|_| GraphError::Unrepresentable {
        what: "a mesh array",
        problem: format!("`{}` has {} components", a.name, a.components),
    })?;
    Ok(ArrayMsg { name: a.name.clone(), components, values: a.values.clone() })
}

/// A mesh as a message with `role` (the header is left empty for the caller).
pub fn mesh_to_msg(mesh: &TriMesh, role: &str) -> Result<TriangleMesh, GraphError> {
    let arrays = |list: &[DataArray]| list.iter().map(array_to_msg).collect::<Result<Vec<_>, _>>();
    Ok(TriangleMesh {
        header: Default::default(),
        role: role.to_string(),
        vertices: mesh.vertices.iter().flat_map(|p| [p.x, p.y, p.z]).collect(),
        triangles: mesh.triangles.iter().flatten().copied().collect(),
        leaflet: mesh.leaflet.clone(),
        boundary: mesh.boundary.iter().map(|b| b.code()).collect(),
        point_data: arrays(&mesh.point_data)?,
        cell_data: arrays(&mesh.cell_data)?,
    })
}

fn bad(field: impl Into<String>, problem: impl Into<String>) -> GraphError {
    GraphError::malformed::<TriangleMesh>(field, problem)
}

fn arrays_from_msg(list: &[ArrayMsg], items: usize, field: &str) -> Result<Vec<DataArray>, GraphError> {
    list.iter()
        .enumerate()
        .map(|(k, a)| {
            let expected = items.checked_mul(a.components as usize);
            if a.components == 0 || expected != Some(a.values.len()) {
                return Err(bad(
                    format!("{field}[{k}]"),
                    format!(
                        "`{}` has {} values for {items} items × {} components",
                        a.name,
                        a.values.len(),
                        a.components
                    ),
                ));
            }
            Ok(DataArray::new(a.name.clone(), a.components as usize, a.values.clone()))
        })
        .collect()
}

/// The mesh of a message (lengths, indices, boundary codes and arrays checked).
pub fn mesh_from_msg(m: &TriangleMesh) -> Result<TriMesh, GraphError> {
    if !m.vertices.len().is_multiple_of(3) {
        return Err(bad("vertices", format!("{} values is not 3 per vertex", m.vertices.len())));
    }
    if !m.triangles.len().is_multiple_of(3) {
        return Err(bad("triangles", format!("{} indices is not 3 per triangle", m.triangles.len())));
    }
    let (nv, nt) = (m.vertices.len() / 3, m.triangles.len() / 3);
    if let Some(k) = m.triangles.iter().position(|&v| v as usize >= nv) {
        return Err(bad(
            "triangles",
            format!("triangle {} refers to vertex {}, but the mesh has {nv} vertices", k / 3, m.triangles[k]),
        ));
    }
    if m.leaflet.len() != nt {
        return Err(bad("leaflet", format!("{} leaflet ids for {nt} triangles", m.leaflet.len())));
    }
    if m.boundary.len() != nv {
        return Err(bad("boundary", format!("{} boundary codes for {nv} vertices", m.boundary.len())));
    }
    let boundary = m
        .boundary
        .iter()
        .enumerate()
        .map(|(v, &code)| {
            BoundaryTag::from_code(code as i64)
                .ok_or_else(|| bad("boundary", format!("vertex {v} has code {code}, expected 0, 1 or 2")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mesh = TriMesh {
        vertices: m.vertices.chunks_exact(3).map(|p| Point3::new(p[0], p[1], p[2])).collect(),
        triangles: m.triangles.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
        leaflet: m.leaflet.clone(),
        boundary,
        point_data: arrays_from_msg(&m.point_data, nv, "point_data")?,
        cell_data: arrays_from_msg(&m.cell_data, nt, "cell_data")?,
    };
    mesh.validate().map_err(|e| bad("triangles", e.to_string()))?;
    Ok(mesh)
}

/// The open mid-surface and its axis (header and outcome left for the caller).
pub fn medial_to_msg(m: &MedialSurface) -> Result<MedialModel, GraphError> {
    let (c, d) = (m.axis.centre, m.axis.direction.into_inner());
    Ok(MedialModel {
        header: Default::default(),
        outcome: Default::default(),
        mesh: mesh_to_msg(&m.mesh, "open_medial")?,
        axis: vt_msgs::ValveAxis {
            centre: vt_msgs::Point { x: c.x, y: c.y, z: c.z },
            direction: vt_msgs::Vector3 { x: d.x, y: d.y, z: d.z },
        },
    })
}

/// The medial surface of a message (its axis direction must be a unit vector).
pub fn medial_from_msg(m: &MedialModel) -> Result<MedialSurface, GraphError> {
    let mesh = mesh_from_msg(&m.mesh).map_err(|e| e.within::<MedialModel>("mesh"))?;
    let (c, d) = (&m.axis.centre, &m.axis.direction);
    let direction = Vector3::new(d.x, d.y, d.z);
    let norm = direction.norm();
    if (norm - 1.0).abs().is_nan() || (norm - 1.0).abs() > 1e-9 {
        return Err(GraphError::malformed::<MedialModel>("axis.direction", format!("length {norm}, expected 1")));
    }
    // The sender's unit vector, bit for bit (normalising again could change the last bit).
    let axis = ValveAxis { centre: Point3::new(c.x, c.y, c.z), direction: Unit::new_unchecked(direction) };
    Ok(MedialSurface { mesh, axis })
}
