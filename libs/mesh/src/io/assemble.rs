//! The bridge between file contents (points, polygons, named arrays) and [`TriMesh`]:
//! triangulation, the reserved arrays `leaflet` and `boundary`, validation.

use std::path::Path;

use nalgebra::Point3;

use super::file_error;
use crate::{BoundaryTag, DataArray, MeshError, TriMesh};

pub(crate) const LEAFLET: &str = "leaflet";
pub(crate) const BOUNDARY: &str = "boundary";

/// How a face's vertex list becomes triangles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FaceKind {
    /// Fan from the first vertex.
    Polygon,
    /// Triangle strip: every three consecutive vertices, alternate ones reversed.
    Strip,
}

/// What a reader found, before triangulation.
#[derive(Debug, Default)]
pub(crate) struct RawMesh {
    pub vertices: Vec<Point3<f64>>,
    /// (kind, start, len) into `connectivity`.
    pub faces: Vec<(FaceKind, usize, usize)>,
    pub connectivity: Vec<u32>,
    pub point_arrays: Vec<DataArray>,
    /// One item per face.
    pub cell_arrays: Vec<DataArray>,
}

impl RawMesh {
    pub fn push_face(&mut self, kind: FaceKind, vertices: impl IntoIterator<Item = u32>) {
        let start = self.connectivity.len();
        self.connectivity.extend(vertices);
        self.faces.push((kind, start, self.connectivity.len() - start));
    }

    /// Triangulates, maps the reserved arrays and validates. `what` names the format.
    pub fn into_trimesh(self, path: &Path, what: &str) -> Result<TriMesh, MeshError> {
        let nv = self.vertices.len();
        if let Some((i, p)) = self.vertices.iter().enumerate().find(|(_, p)| !p.coords.iter().all(|c| c.is_finite())) {
            return Err(file_error(
                path,
                format!("{what}: point {i} has a non-finite coordinate {:?}", p.coords.as_slice()),
            ));
        }
        for a in &self.point_arrays {
            check_items(path, what, "point", a, nv)?;
        }
        for a in &self.cell_arrays {
            check_items(path, what, "cell", a, self.faces.len())?;
        }
        let mut triangles = Vec::new();
        let mut source_face = Vec::new();
        for (f, &(kind, start, len)) in self.faces.iter().enumerate() {
            let ids = &self.connectivity[start..start + len];
            if let Some(&bad) = ids.iter().find(|&&v| v as usize >= nv) {
                return Err(file_error(
                    path,
                    format!("{what}: face {f} refers to point {bad}, but there are {nv} points"),
                ));
            }
            if len < 3 {
                return Err(file_error(path, format!("{what}: face {f} has {len} vertices, expected at least 3")));
            }
            for i in 0..len - 2 {
                let tri = match kind {
                    FaceKind::Polygon => [ids[0], ids[i + 1], ids[i + 2]],
                    FaceKind::Strip if i % 2 == 0 => [ids[i], ids[i + 1], ids[i + 2]],
                    FaceKind::Strip => [ids[i + 1], ids[i], ids[i + 2]],
                };
                if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                    return Err(file_error(path, format!("{what}: face {f} repeats a vertex in triangle {tri:?}")));
                }
                triangles.push(tri);
                source_face.push(f);
            }
        }
        let mut leaflet = vec![1u16; triangles.len()];
        let mut cell_data = Vec::new();
        for a in self.cell_arrays {
            let mut values = Vec::with_capacity(source_face.len() * a.components);
            for &f in &source_face {
                values.extend_from_slice(&a.values[f * a.components..(f + 1) * a.components]);
            }
            if a.name == LEAFLET {
                leaflet = reserved_codes(path, what, &a.name, a.components, &values, 65535)?
                    .into_iter()
                    .map(|v| v as u16)
                    .collect();
            } else {
                cell_data.push(DataArray::new(a.name, a.components, values));
            }
        }
        let mut boundary = vec![BoundaryTag::Interior; nv];
        let mut point_data = Vec::new();
        for a in self.point_arrays {
            if a.name == BOUNDARY {
                boundary = reserved_codes(path, what, &a.name, a.components, &a.values, 2)?
                    .into_iter()
                    .map(|c| BoundaryTag::from_code(c).unwrap_or_default())
                    .collect();
            } else {
                point_data.push(a);
            }
        }
        let mesh = TriMesh { vertices: self.vertices, triangles, leaflet, boundary, point_data, cell_data };
        mesh.validate().map_err(|e| file_error(path, format!("{what}: {e}")))?;
        Ok(mesh)
    }
}

fn check_items(path: &Path, what: &str, kind: &str, a: &DataArray, items: usize) -> Result<(), MeshError> {
    if a.components == 0 || a.values.len() != items * a.components {
        return Err(file_error(
            path,
            format!(
                "{what}: {kind} array '{}' has {} values, expected {items} × {} components",
                a.name,
                a.values.len(),
                a.components
            ),
        ));
    }
    Ok(())
}

/// A reserved array must be one integer component in 0..=max.
fn reserved_codes(
    path: &Path,
    what: &str,
    name: &str,
    comps: usize,
    v: &[f64],
    max: i64,
) -> Result<Vec<i64>, MeshError> {
    if comps != 1 {
        return Err(file_error(path, format!("{what}: array '{name}' has {comps} components, expected 1")));
    }
    v.iter()
        .enumerate()
        .map(|(i, &x)| {
            if x.fract() == 0.0 && x >= 0.0 && x <= max as f64 {
                Ok(x as i64)
            } else {
                Err(file_error(
                    path,
                    format!("{what}: array '{name}' item {i} is {x}, expected an integer in 0..={max}"),
                ))
            }
        })
        .collect()
}

/// The arrays a writer stores: `boundary` / `leaflet` first (writers store item 0 of each
/// list with an integer type), then the mesh's own (an own array that reuses the reserved
/// name is skipped: the reserved field wins).
pub(crate) fn arrays_for_writing(mesh: &TriMesh) -> (Vec<DataArray>, Vec<DataArray>) {
    let mut points = vec![DataArray::new(BOUNDARY, 1, mesh.boundary.iter().map(|b| b.code() as f64).collect())];
    points.extend(mesh.point_data.iter().filter(|a| a.name != BOUNDARY).cloned());
    let mut cells = vec![DataArray::new(LEAFLET, 1, mesh.leaflet.iter().map(|&l| l as f64).collect())];
    cells.extend(mesh.cell_data.iter().filter(|a| a.name != LEAFLET).cloned());
    (points, cells)
}
