//! Structured triangulation of the leaflets in (u, v), the same for both states.
//!
//! Per cusp: a commissure vertex at u = 0, interior columns i = 1..n_u−1 with n_v + 1
//! vertices each (v = j / n_v), and a commissure vertex at u = 1 (the map collapses to
//! the commissure point along u = 0 and u = 1, so those columns are single vertices and
//! their quads become triangles). Cusps follow each other in layout order; neighbours do
//! not share vertices. Point arrays "u", "v" (and "cusp"); boundary tags: v = 0 and the
//! commissure corners attached, v = 1 free edge.

use nalgebra::Point3;
use vt_mesh::{BoundaryTag, DataArray, TriMesh};

use crate::leaflet::{ValveGeometry, ValveState};
use crate::phantom::PhantomError;

/// Grid size of one cusp.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CuspGrid {
    /// Intervals along u (even, so a grid line lies on the closed-state kink at u = 0.5).
    pub n_u: usize,
    /// Intervals along v.
    pub n_v: usize,
}

/// The (u, v) layout shared by the open and closed meshes.
#[derive(Debug, Clone, PartialEq)]
pub struct LeafletLayout {
    pub grids: Vec<CuspGrid>,
    /// Per vertex: (cusp, u, v).
    pub vertex_uv: Vec<(usize, f64, f64)>,
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle: its cusp.
    pub triangle_cusp: Vec<usize>,
    pub boundary: Vec<BoundaryTag>,
}

impl LeafletLayout {
    /// `radial_intervals` = n_v; n_u follows from the cusp angle (≈ 1.5 n_v per 120°, even,
    /// ×1.5 on cusps with a raphe so the ridge is resolved).
    pub fn new(geometry: &ValveGeometry, radial_intervals: usize) -> Result<Self, PhantomError> {
        if !(2..=400).contains(&radial_intervals) {
            return Err(PhantomError::Parameter {
                name: "radial_intervals",
                value: radial_intervals as f64,
                expected: "an integer in [2, 400]",
            });
        }
        let n_v = radial_intervals;
        let grids: Vec<CuspGrid> = geometry
            .cusps
            .iter()
            .map(|c| {
                let raphe = if c.raphes.is_empty() { 1.0 } else { 1.5 };
                let n = (1.5 * n_v as f64 * c.width / (std::f64::consts::TAU / 3.0) * raphe).ceil() as usize;
                CuspGrid { n_u: n.max(4).div_ceil(2) * 2, n_v }
            })
            .collect();
        let mut layout = LeafletLayout {
            grids: grids.clone(),
            vertex_uv: Vec::new(),
            triangles: Vec::new(),
            triangle_cusp: Vec::new(),
            boundary: Vec::new(),
        };
        for (k, grid) in grids.iter().enumerate() {
            layout.add_cusp(k, *grid);
        }
        Ok(layout)
    }

    fn add_cusp(&mut self, k: usize, grid: CuspGrid) {
        let CuspGrid { n_u, n_v } = grid;
        let base = self.vertex_uv.len() as u32;
        self.vertex_uv.push((k, 0.0, 0.0));
        self.boundary.push(BoundaryTag::Attached);
        for i in 1..n_u {
            for j in 0..=n_v {
                self.vertex_uv.push((k, i as f64 / n_u as f64, j as f64 / n_v as f64));
                self.boundary.push(match j {
                    0 => BoundaryTag::Attached,
                    j if j == n_v => BoundaryTag::FreeEdge,
                    _ => BoundaryTag::Interior,
                });
            }
        }
        let last = self.vertex_uv.len() as u32;
        self.vertex_uv.push((k, 1.0, 0.0));
        self.boundary.push(BoundaryTag::Attached);
        let id = |i: usize, j: usize| -> u32 {
            match i {
                0 => base,
                i if i == n_u => last,
                i => base + 1 + ((i - 1) * (n_v + 1) + j) as u32,
            }
        };
        for i in 0..n_u {
            for j in 0..n_v {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                for tri in [[a, b, c], [a, c, d]] {
                    if tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2] {
                        self.triangles.push(tri);
                        self.triangle_cusp.push(k);
                    }
                }
            }
        }
    }

    /// (u, v) centroid of triangle t (the mean of its corners' material coordinates).
    pub fn centroid_uv(&self, t: usize) -> (f64, f64) {
        let tri = self.triangles[t];
        let (mut u, mut v) = (0.0, 0.0);
        for &i in &tri {
            let (_, uu, vv) = self.vertex_uv[i as usize];
            u += uu;
            v += vv;
        }
        (u / 3.0, v / 3.0)
    }

    /// Vertex positions of `state` in its valve frame.
    pub fn positions(&self, geometry: &ValveGeometry, state: ValveState) -> Vec<Point3<f64>> {
        self.vertex_uv.iter().map(|&(k, u, v)| geometry.point(state, k, u, v)).collect()
    }

    /// The mesh of `state` with the given vertex positions (valve or world frame).
    pub fn mesh(&self, geometry: &ValveGeometry, vertices: Vec<Point3<f64>>) -> Result<TriMesh, PhantomError> {
        let leaflet = self.triangle_cusp.iter().map(|&k| geometry.cusps[k].label).collect();
        let mut mesh = TriMesh {
            vertices,
            triangles: self.triangles.clone(),
            leaflet,
            boundary: self.boundary.clone(),
            point_data: Vec::new(),
            cell_data: Vec::new(),
        };
        let column = |f: &dyn Fn(&(usize, f64, f64)) -> f64| self.vertex_uv.iter().map(f).collect::<Vec<f64>>();
        mesh.set_point_array(DataArray::new("u", 1, column(&|x| x.1)))?;
        mesh.set_point_array(DataArray::new("v", 1, column(&|x| x.2)))?;
        mesh.set_point_array(DataArray::new("cusp", 1, column(&|x| x.0 as f64)))?;
        mesh.validate()?;
        Ok(mesh)
    }
}
