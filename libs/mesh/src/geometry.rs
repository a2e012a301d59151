//! Geometry and topology queries on a [`TriMesh`]: normals, areas, edges, boundaries,
//! triangle quality, orientation and a summary ([`MeshStats`]).
//!
//! Every query is sequential and in triangle order, so results are bit-identical run to run.

use std::collections::{BTreeMap, HashMap};

use nalgebra::{Point3, Vector3};

use crate::{BoundaryTag, MeshError, TriMesh};

/// Shape quality of one triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleQuality {
    /// Smallest interior angle in degrees (60 for equilateral, 0 for degenerate).
    pub min_angle_deg: f64,
    /// 2·r_in / r_circ: 1 for equilateral, 0 for degenerate.
    pub radius_ratio: f64,
}

/// Total boundary length (mm) by the tags of the two vertices of each boundary edge.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BoundaryLengths {
    /// Both ends attached (hinge line).
    pub attached: f64,
    /// Both ends on the free edge.
    pub free_edge: f64,
    /// Both ends tagged interior: a boundary nobody tagged.
    pub untagged: f64,
    /// Ends with different tags (e.g. where the free edge meets the hinge at a commissure).
    pub mixed: f64,
}

/// A summary of a mesh, for reports and the CLI.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshStats {
    pub vertices: usize,
    pub triangles: usize,
    /// Triangle count per leaflet id.
    pub triangles_per_leaflet: BTreeMap<u16, usize>,
    /// Area (mm²) per leaflet id.
    pub area_per_leaflet: BTreeMap<u16, f64>,
    pub edge_length_min: f64,
    pub edge_length_mean: f64,
    pub edge_length_max: f64,
    /// Smallest interior angle of any triangle, degrees (0 without triangles).
    pub min_angle_deg: f64,
    /// Smallest radius ratio of any triangle (0 without triangles).
    pub min_radius_ratio: f64,
    pub boundary_loops: usize,
    pub boundary_lengths: BoundaryLengths,
}

/// Unnormalised normal (cross product, |n| = 2·area) of three corners in right-hand order.
#[inline]
fn cross_normal(c: &[Point3<f64>; 3]) -> Vector3<f64> {
    (c[1] - c[0]).cross(&(c[2] - c[0]))
}

#[inline]
fn sorted_edge(a: u32, b: u32) -> [u32; 2] {
    if a < b {
        [a, b]
    } else {
        [b, a]
    }
}

/// Per undirected edge: the triangles using it with the direction they traverse it
/// (true when the triangle goes from the smaller to the larger vertex).
type EdgeUses = HashMap<[u32; 2], Vec<(usize, bool)>>;

impl TriMesh {
    /// Unit normal of triangle `t` (right-hand order of its corners); zero if degenerate.
    pub fn triangle_normal(&self, t: usize) -> Vector3<f64> {
        let n = cross_normal(&self.corners(t));
        let len = n.norm();
        if len > 0.0 {
            n / len
        } else {
            Vector3::zeros()
        }
    }

    /// Unit normals of all triangles (zero for degenerate ones).
    pub fn triangle_normals(&self) -> Vec<Vector3<f64>> {
        (0..self.triangles.len()).map(|t| self.triangle_normal(t)).collect()
    }

    /// Area of triangle `t` in mm².
    pub fn triangle_area(&self, t: usize) -> f64 {
        0.5 * cross_normal(&self.corners(t)).norm()
    }

    pub fn triangle_areas(&self) -> Vec<f64> {
        (0..self.triangles.len()).map(|t| self.triangle_area(t)).collect()
    }

    /// Total area in mm² (summed in triangle order).
    pub fn total_area(&self) -> f64 {
        (0..self.triangles.len()).map(|t| self.triangle_area(t)).sum()
    }

    /// Area per leaflet id in mm².
    pub fn area_per_leaflet(&self) -> BTreeMap<u16, f64> {
        let mut areas = BTreeMap::new();
        for t in 0..self.triangles.len() {
            *areas.entry(self.leaflet[t]).or_insert(0.0) += self.triangle_area(t);
        }
        areas
    }

    /// Per-vertex unit normals: the area-weighted mean of the adjacent triangle normals
    /// (zero for a vertex used by no triangle or whose normals cancel).
    pub fn vertex_normals(&self) -> Vec<Vector3<f64>> {
        let mut sums = vec![Vector3::zeros(); self.vertices.len()];
        for (t, tri) in self.triangles.iter().enumerate() {
            let n = cross_normal(&self.corners(t));
            for &v in tri {
                sums[v as usize] += n;
            }
        }
        sums.into_iter()
            .map(|s| {
                let len = s.norm();
                if len > 0.0 {
                    s / len
                } else {
                    Vector3::zeros()
                }
            })
            .collect()
    }

    /// Unique undirected edges `[a, b]` with `a < b`, sorted.
    pub fn edges(&self) -> Vec<[u32; 2]> {
        let mut edges: Vec<[u32; 2]> = self
            .triangles
            .iter()
            .flat_map(|&[a, b, c]| [sorted_edge(a, b), sorted_edge(b, c), sorted_edge(c, a)])
            .collect();
        edges.sort_unstable();
        edges.dedup();
        edges
    }

    /// Lengths of [`TriMesh::edges`], in the same order.
    pub fn edge_lengths(&self) -> Vec<f64> {
        self.edges().iter().map(|e| self.edge_length(*e)).collect()
    }

    fn edge_length(&self, [a, b]: [u32; 2]) -> f64 {
        (self.vertices[a as usize] - self.vertices[b as usize]).norm()
    }

    fn edge_uses(&self) -> Result<EdgeUses, MeshError> {
        let mut uses: EdgeUses = HashMap::new();
        for (t, &[a, b, c]) in self.triangles.iter().enumerate() {
            for (p, q) in [(a, b), (b, c), (c, a)] {
                uses.entry(sorted_edge(p, q)).or_default().push((t, p < q));
            }
        }
        // Report the smallest offending edge so the error is the same every run.
        let worst = uses.iter().filter(|(_, u)| u.len() > 2).map(|(e, u)| (*e, u.len())).min();
        if let Some((edge, triangles)) = worst {
            return Err(MeshError::NonManifoldEdge { edge, triangles });
        }
        Ok(uses)
    }

    /// Edges used by exactly one triangle, directed as that triangle traverses them, sorted.
    /// Errors on an edge shared by more than two triangles.
    pub fn boundary_edges(&self) -> Result<Vec<[u32; 2]>, MeshError> {
        let uses = self.edge_uses()?;
        let mut edges: Vec<[u32; 2]> = uses
            .iter()
            .filter(|(_, u)| u.len() == 1)
            .map(|(&[a, b], u)| if u[0].1 { [a, b] } else { [b, a] })
            .collect();
        edges.sort_unstable();
        Ok(edges)
    }

    /// Boundary loops as ordered vertex cycles (first vertex not repeated at the end).
    ///
    /// Each loop starts at its smallest vertex and runs in the direction of the triangles
    /// on it (counter-clockwise seen from the normal side, when orientation is consistent).
    /// Loops are sorted by their first vertex. Errors on a non-manifold edge, or a vertex
    /// where two loops touch (more than two boundary edges), where the cycle is ambiguous.
    pub fn boundary_loops(&self) -> Result<Vec<Vec<u32>>, MeshError> {
        let edges = self.boundary_edges()?;
        let mut neighbours: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
        let mut outgoing: HashMap<u32, u32> = HashMap::new();
        for &[a, b] in &edges {
            neighbours.entry(a).or_default().push(b);
            neighbours.entry(b).or_default().push(a);
            outgoing.insert(a, b);
        }
        if let Some((&vertex, n)) = neighbours.iter().find(|(_, n)| n.len() != 2) {
            return Err(MeshError::NonManifoldVertex { vertex, boundary_edges: n.len() });
        }
        let mut visited: HashMap<u32, bool> = HashMap::new();
        let mut loops = Vec::new();
        for &start in neighbours.keys() {
            if visited.contains_key(&start) {
                continue;
            }
            let first_step = outgoing.get(&start).copied().unwrap_or(neighbours[&start][0]);
            let mut cycle = vec![start];
            visited.insert(start, true);
            let (mut prev, mut cur) = (start, first_step);
            while cur != start {
                cycle.push(cur);
                visited.insert(cur, true);
                let n = &neighbours[&cur];
                let next = if n[0] != prev { n[0] } else { n[1] };
                prev = cur;
                cur = next;
            }
            loops.push(cycle);
        }
        Ok(loops)
    }

    /// Quality of every triangle, in triangle order.
    pub fn triangle_quality(&self) -> Vec<TriangleQuality> {
        (0..self.triangles.len()).map(|t| quality_of(&self.corners(t))).collect()
    }

    /// Undirected edges along which the two triangles disagree in orientation (both
    /// traverse the edge in the same direction), sorted. Empty for a consistent mesh.
    pub fn inconsistent_edges(&self) -> Result<Vec<[u32; 2]>, MeshError> {
        let uses = self.edge_uses()?;
        let mut bad: Vec<[u32; 2]> =
            uses.iter().filter(|(_, u)| u.len() == 2 && u[0].1 == u[1].1).map(|(e, _)| *e).collect();
        bad.sort_unstable();
        Ok(bad)
    }

    pub fn is_consistently_oriented(&self) -> Result<bool, MeshError> {
        Ok(self.inconsistent_edges()?.is_empty())
    }

    /// Reverses every triangle (normals point the other way).
    pub fn flip(&mut self) {
        for tri in &mut self.triangles {
            tri.swap(1, 2);
        }
    }

    /// Reverses the triangles of one leaflet only.
    pub fn flip_leaflet(&mut self, leaflet: u16) {
        for (tri, &l) in self.triangles.iter_mut().zip(&self.leaflet) {
            if l == leaflet {
                tri.swap(1, 2);
            }
        }
    }

    /// Axis-aligned bounding box (min, max) of the vertices; None for no vertices.
    pub fn bounding_box(&self) -> Option<(Point3<f64>, Point3<f64>)> {
        let first = *self.vertices.first()?;
        Some(self.vertices.iter().fold((first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p))))
    }

    /// Total boundary length by vertex tags; see [`BoundaryLengths`].
    pub fn boundary_lengths(&self) -> Result<BoundaryLengths, MeshError> {
        let mut lengths = BoundaryLengths::default();
        for e in self.boundary_edges()? {
            let len = self.edge_length(e);
            let (ta, tb) = (self.boundary[e[0] as usize], self.boundary[e[1] as usize]);
            let slot = match (ta, tb) {
                _ if ta != tb => &mut lengths.mixed,
                (BoundaryTag::Attached, _) => &mut lengths.attached,
                (BoundaryTag::FreeEdge, _) => &mut lengths.free_edge,
                (BoundaryTag::Interior, _) => &mut lengths.untagged,
            };
            *slot += len;
        }
        Ok(lengths)
    }

    /// The summary of the mesh. Errors on a non-manifold edge or vertex.
    pub fn stats(&self) -> Result<MeshStats, MeshError> {
        let lengths = self.edge_lengths();
        let (mut lo, mut hi, mut sum) = (f64::INFINITY, 0.0f64, 0.0);
        for &l in &lengths {
            lo = lo.min(l);
            hi = hi.max(l);
            sum += l;
        }
        let quality = self.triangle_quality();
        let mut triangles_per_leaflet = BTreeMap::new();
        for &l in &self.leaflet {
            *triangles_per_leaflet.entry(l).or_insert(0) += 1;
        }
        let empty = lengths.is_empty();
        Ok(MeshStats {
            vertices: self.vertices.len(),
            triangles: self.triangles.len(),
            triangles_per_leaflet,
            area_per_leaflet: self.area_per_leaflet(),
            edge_length_min: if empty { 0.0 } else { lo },
            edge_length_mean: if empty { 0.0 } else { sum / lengths.len() as f64 },
            edge_length_max: hi,
            min_angle_deg: if quality.is_empty() {
                0.0
            } else {
                quality.iter().map(|q| q.min_angle_deg).fold(f64::INFINITY, f64::min)
            },
            min_radius_ratio: if quality.is_empty() {
                0.0
            } else {
                quality.iter().map(|q| q.radius_ratio).fold(f64::INFINITY, f64::min)
            },
            boundary_loops: self.boundary_loops()?.len(),
            boundary_lengths: self.boundary_lengths()?,
        })
    }
}

/// Min angle from the law of cosines on each corner; radius ratio from
/// r_in = 2A/(a+b+c) and r_circ = abc/(4A).
fn quality_of(c: &[Point3<f64>; 3]) -> TriangleQuality {
    let a = (c[1] - c[2]).norm();
    let b = (c[2] - c[0]).norm();
    let e = (c[0] - c[1]).norm();
    let area2 = cross_normal(c).norm();
    if area2 <= 0.0 || a * b * e <= 0.0 {
        return TriangleQuality { min_angle_deg: 0.0, radius_ratio: 0.0 };
    }
    let angle_at = |u: Vector3<f64>, v: Vector3<f64>| u.cross(&v).norm().atan2(u.dot(&v));
    let angles =
        [angle_at(c[1] - c[0], c[2] - c[0]), angle_at(c[2] - c[1], c[0] - c[1]), angle_at(c[0] - c[2], c[1] - c[2])];
    let min_angle = angles.iter().copied().fold(f64::INFINITY, f64::min);
    let area = 0.5 * area2;
    let r_in = 2.0 * area / (a + b + e);
    let r_circ = a * b * e / (4.0 * area);
    TriangleQuality { min_angle_deg: min_angle.to_degrees(), radius_ratio: 2.0 * r_in / r_circ }
}

#[cfg(test)]
#[path = "geometry_tests.rs"]
mod tests;
