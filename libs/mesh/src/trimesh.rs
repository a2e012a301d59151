//! The triangle mesh type of valvetrack: a leaflet mid-surface with its tags and data arrays.

use nalgebra::Point3;

use crate::MeshError;

/// Where a vertex sits on its leaflet. Stored in files as the point array
/// `boundary` with these integer codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[repr(u8)]
pub enum BoundaryTag {
    #[default]
    Interior = 0,
    /// On the hinge line to the aortic root: its motion is prescribed.
    Attached = 1,
    /// On the free edge: unconstrained.
    FreeEdge = 2,
}

impl BoundaryTag {
    pub fn code(self) -> u8 {
        self as u8
    }

    pub fn from_code(code: i64) -> Option<Self> {
        match code {
            0 => Some(Self::Interior),
            1 => Some(Self::Attached),
            2 => Some(Self::FreeEdge),
            _ => None,
        }
    }
}

/// A named per-vertex or per-triangle array with `components` values per item
/// (1 for scalars, 2 for (u, v), 3 for vectors, 9 for tensors), stored flat.
#[derive(Debug, Clone, PartialEq)]
pub struct DataArray {
    pub name: String,
    pub components: usize,
    pub values: Vec<f64>,
}

impl DataArray {
    pub fn new(name: impl Into<String>, components: usize, values: Vec<f64>) -> Self {
        DataArray { name: name.into(), components, values }
    }

    /// Number of items (vertices or triangles) the array covers.
    pub fn items(&self) -> usize {
        self.values.len().checked_div(self.components).unwrap_or(0)
    }
}

/// A triangle mesh with per-triangle leaflet ids and per-vertex boundary tags.
///
/// Invariants (checked by [`TriMesh::validate`], which every reader calls):
/// every index < vertex count, no triangle repeats a vertex, `leaflet.len() ==
/// triangles.len()`, `boundary.len() == vertices.len()`, every data array covers
/// exactly its items, every coordinate finite.
///
/// `leaflet` holds the leaflet's segmentation label value (1 = L, 2 = R, 3 = N by
/// default; fused cusps share one). The reserved arrays `leaflet` (cell) and
/// `boundary` (point) are stored in files under those names.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    pub vertices: Vec<Point3<f64>>,
    pub triangles: Vec<[u32; 3]>,
    pub leaflet: Vec<u16>,
    pub boundary: Vec<BoundaryTag>,
    pub point_data: Vec<DataArray>,
    pub cell_data: Vec<DataArray>,
}

impl TriMesh {
    /// A mesh with all triangles on leaflet `leaflet` and all vertices interior.
    pub fn new(vertices: Vec<Point3<f64>>, triangles: Vec<[u32; 3]>, leaflet: u16) -> Result<Self, MeshError> {
        let m = TriMesh {
            leaflet: vec![leaflet; triangles.len()],
            boundary: vec![BoundaryTag::Interior; vertices.len()],
            vertices,
            triangles,
            point_data: Vec::new(),
            cell_data: Vec::new(),
        };
        m.validate()?;
        Ok(m)
    }

    /// A mesh from a marching-cubes surface of the volume crate (vertices in world mm,
    /// normals pointing out of the region), all triangles on leaflet `leaflet`.
    pub fn from_isosurface(iso: vt_volume::IsoSurface, leaflet: u16) -> Result<Self, MeshError> {
        Self::new(iso.vertices, iso.triangles, leaflet)
    }

    pub fn validate(&self) -> Result<(), MeshError> {
        let nv = self.vertices.len();
        if let Some((i, p)) = self.vertices.iter().enumerate().find(|(_, p)| !p.coords.iter().all(|c| c.is_finite())) {
            return Err(MeshError::Invalid(format!("vertex {i} has a non-finite coordinate {p:?}")));
        }
        for (t, tri) in self.triangles.iter().enumerate() {
            if let Some(&bad) = tri.iter().find(|&&v| v as usize >= nv) {
                return Err(MeshError::Invalid(format!(
                    "triangle {t} refers to vertex {bad}, but the mesh has {nv} vertices"
                )));
            }
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                return Err(MeshError::Invalid(format!("triangle {t} repeats a vertex: {tri:?}")));
            }
        }
        if self.leaflet.len() != self.triangles.len() {
            return Err(MeshError::Invalid(format!(
                "{} leaflet ids for {} triangles",
                self.leaflet.len(),
                self.triangles.len()
            )));
        }
        if self.boundary.len() != nv {
            return Err(MeshError::Invalid(format!("{} boundary tags for {nv} vertices", self.boundary.len())));
        }
        for (arrays, n, kind) in [(&self.point_data, nv, "point"), (&self.cell_data, self.triangles.len(), "cell")] {
            for a in arrays {
                if a.components == 0 || a.values.len() != n * a.components {
                    return Err(MeshError::Invalid(format!(
                        "{kind} array '{}' has {} values, expected {n} × {} components",
                        a.name,
                        a.values.len(),
                        a.components
                    )));
                }
            }
        }
        Ok(())
    }

    pub fn point_array(&self, name: &str) -> Option<&DataArray> {
        self.point_data.iter().find(|a| a.name == name)
    }

    pub fn cell_array(&self, name: &str) -> Option<&DataArray> {
        self.cell_data.iter().find(|a| a.name == name)
    }

    /// Adds or replaces a per-vertex array.
    pub fn set_point_array(&mut self, array: DataArray) -> Result<(), MeshError> {
        set_array(&mut self.point_data, array, self.vertices.len(), "point")
    }

    /// Adds or replaces a per-triangle array.
    pub fn set_cell_array(&mut self, array: DataArray) -> Result<(), MeshError> {
        set_array(&mut self.cell_data, array, self.triangles.len(), "cell")
    }

    /// Corner positions of triangle `t`.
    #[inline]
    pub fn corners(&self, t: usize) -> [Point3<f64>; 3] {
        let [a, b, c] = self.triangles[t];
        [self.vertices[a as usize], self.vertices[b as usize], self.vertices[c as usize]]
    }

    /// Distinct leaflet ids, sorted.
    pub fn leaflet_ids(&self) -> Vec<u16> {
        let mut ids = self.leaflet.clone();
        ids.sort_unstable();
        ids.dedup();
        ids
    }
}

fn set_array(arrays: &mut Vec<DataArray>, array: DataArray, items: usize, kind: &str) -> Result<(), MeshError> {
    if array.components == 0 || array.values.len() != items * array.components {
        return Err(MeshError::Invalid(format!(
            "{kind} array '{}' has {} values, expected {items} × {} components",
            array.name,
            array.values.len(),
            array.components
        )));
    }
    if let Some(slot) = arrays.iter_mut().find(|a| a.name == array.name) {
        *slot = array;
    } else {
        arrays.push(array);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use vt_volume::{marching_cubes_label, Geometry, LabelVolume};

    use super::*;

    /// A 4×4×4 block of label 3 gives a closed, consistently oriented surface: no
    /// boundary, Euler characteristic 2, outward normals (positive enclosed volume).
    #[test]
    fn from_isosurface_of_a_labelled_block() {
        let g = Geometry::new([8, 8, 8], [0.5, 0.5, 0.5], [0.0, 0.0, 0.0]).unwrap();
        let mut labels = LabelVolume::filled(g, 0);
        for k in 2..6 {
            for j in 2..6 {
                for i in 2..6 {
                    *labels.get_mut(i, j, k) = 3;
                }
            }
        }
        let iso = marching_cubes_label(&labels, 3);
        let (area, volume) = (iso.area(), iso.signed_volume());
        let mesh = TriMesh::from_isosurface(iso, 3).unwrap();
        assert!(mesh.boundary_edges().unwrap().is_empty());
        assert!(mesh.is_consistently_oriented().unwrap());
        let euler = mesh.vertices.len() as i64 - mesh.edges().len() as i64 + mesh.triangles.len() as i64;
        assert_eq!(euler, 2);
        assert!((mesh.total_area() - area).abs() < 1e-9 * area);
        assert!(volume > 0.0);
        assert_eq!(mesh.leaflet_ids(), vec![3]);
    }
}
