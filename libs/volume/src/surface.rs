//! Iso-surfaces of scalar fields and label maps ("marching cubes").
//!
//! Method: marching tetrahedra on the Kuhn (Freudenthal) split of every cube
//! into 6 tetrahedra around its main diagonal. Why not the classic 256-case
//! cube table: its face ambiguities need extra disambiguation to stay watertight.
//! In a tetrahedron the zero set of the linear interpolant is always a single
//! triangle or quad, and the Kuhn split is translation-invariant, so two cubes
//! sharing a face split it along the same diagonal. The result is a closed,
//! consistently oriented 2-manifold wherever no voxel value equals `iso`.
//!
//! The grid is conceptually padded by one layer of "outside" voxels, so regions
//! touching the border are closed too (half a voxel beyond the outer centres).
//! Vertices lie on tetrahedron edges and are shared (welded) via edge ids.

use nalgebra::Point3;
use rayon::prelude::*;

use crate::{LabelVolume, Volume};

/// A triangle surface in world coordinates (RAS mm). Triangles are wound
/// counter-clockwise seen from outside: normals point out of the region
/// (toward lower values).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IsoSurface {
    pub vertices: Vec<Point3<f64>>,
    pub triangles: Vec<[u32; 3]>,
}

impl IsoSurface {
    /// Enclosed volume (mm³) by the divergence theorem; positive for outward
    /// normals. Summed sequentially: deterministic.
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize].coords);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }

    /// Total area (mm²).
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize]);
                (b - a).cross(&(c - a)).norm() / 2.0
            })
            .sum()
    }
}

/// Permutations (a, b, c, d) of 0..4 with even parity, one per first element.
const EVEN_WITH_FIRST: [[usize; 4]; 4] = [[0, 1, 2, 3], [1, 0, 3, 2], [2, 0, 1, 3], [3, 0, 2, 1]];

fn is_even(p: [usize; 4]) -> bool {
    let mut inversions = 0;
    for i in 0..4 {
        for j in i + 1..4 {
            inversions += usize::from(p[i] > p[j]);
        }
    }
    inversions % 2 == 0
}

/// The 6 Kuhn tetrahedra of the unit cube as corner offsets, each ordered so
/// that its orientation det[v1−v0, v2−v0, v3−v0] is positive.
fn kuhn_tetrahedra() -> [[[usize; 3]; 4]; 6] {
    let perms = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    perms.map(|[a, b, c]| {
        let unit = |axis: usize| {
            let mut o = [0usize; 3];
            o[axis] = 1;
            o
        };
        let (ea, eb) = (unit(a), unit(b));
        let v2 = [ea[0] + eb[0], ea[1] + eb[1], ea[2] + eb[2]];
        // det[e_a, e_a + e_b, 1] = sign of the permutation (a, b, c).
        let even = is_even([a, b, c, 3]);
        if even {
            [[0, 0, 0], ea, v2, [1, 1, 1]]
        } else {
            [[0, 0, 0], ea, [1, 1, 1], v2]
        }
    })
}

/// The padded grid: point P (coordinates shifted by +1) holds the field value
/// at voxel P − 1, or nothing in the padding layer.
struct Padded<'a> {
    field: &'a Volume<f32>,
    dims: [usize; 3],
    iso: f32,
}

impl Padded<'_> {
    fn value(&self, p: [usize; 3]) -> Option<f32> {
        let d = self.field.dims();
        if (0..3).all(|a| p[a] >= 1 && p[a] <= d[a]) {
            Some(*self.field.get(p[0] - 1, p[1] - 1, p[2] - 1))
        } else {
            None
        }
    }

    fn inside(&self, p: [usize; 3]) -> bool {
        self.value(p).is_some_and(|v| v > self.iso)
    }

    fn linear(&self, p: [usize; 3]) -> u64 {
        (p[0] + self.dims[0] * (p[1] + self.dims[1] * p[2])) as u64
    }

    /// Edge id: 7 edge directions (0/1 offsets) per lower end point.
    fn edge_key(&self, a: [usize; 3], b: [usize; 3]) -> u64 {
        let (lo, hi) = if a.iter().sum::<usize>() < b.iter().sum::<usize>() { (a, b) } else { (b, a) };
        let code = (hi[0] - lo[0]) + 2 * (hi[1] - lo[1]) + 4 * (hi[2] - lo[2]);
        self.linear(lo) * 7 + (code as u64 - 1)
    }

    /// Continuous voxel coordinates of the crossing on an edge.
    fn crossing(&self, key: u64) -> Point3<f64> {
        let code = (key % 7 + 1) as usize;
        let l = (key / 7) as usize;
        let lo = [l % self.dims[0], (l / self.dims[0]) % self.dims[1], l / (self.dims[0] * self.dims[1])];
        let delta = [code & 1, (code >> 1) & 1, (code >> 2) & 1];
        let hi = [lo[0] + delta[0], lo[1] + delta[1], lo[2] + delta[2]];
        let t = match (self.value(lo), self.value(hi)) {
            (Some(a), Some(b)) => (self.iso as f64 - a as f64) / (b as f64 - a as f64),
            _ => 0.5,
        };
        // A NaN or infinite neighbour (never inside) gives no usable fraction.
        let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.5 };
        Point3::from([0, 1, 2].map(|a| lo[a] as f64 - 1.0 + t * delta[a] as f64))
    }
}

/// Triangles (as edge keys) of one tetrahedron, oriented from inside to outside.
fn tetrahedron_triangles(padded: &Padded, corners: [[usize; 3]; 4], out: &mut Vec<[u64; 3]>) {
    let inside = corners.map(|c| padded.inside(c));
    let n_inside = inside.iter().filter(|&&b| b).count();
    let e = |u: usize, v: usize| padded.edge_key(corners[u], corners[v]);
    match n_inside {
        1 | 3 => {
            let lone = (0..4).find(|&i| inside[i] == (n_inside == 1)).unwrap_or(0);
            let [a, b, c, d] = EVEN_WITH_FIRST[lone];
            if n_inside == 1 {
                out.push([e(a, b), e(a, c), e(a, d)]);
            } else {
                out.push([e(a, b), e(a, d), e(a, c)]);
            }
        }
        2 => {
            let mut ins = (0..4).filter(|&i| inside[i]);
            let mut outs = (0..4).filter(|&i| !inside[i]);
            let (a, b) = (ins.next().unwrap_or(0), ins.next().unwrap_or(1));
            let (mut c, mut d) = (outs.next().unwrap_or(2), outs.next().unwrap_or(3));
            if !is_even([a, b, c, d]) {
                std::mem::swap(&mut c, &mut d);
            }
            out.push([e(a, c), e(a, d), e(b, d)]);
            out.push([e(a, c), e(b, d), e(b, c)]);
        }
        _ => {}
    }
}

/// Iso-surface `{field = iso}` around the region `{field > iso}`.
pub fn marching_cubes(field: &Volume<f32>, iso: f32) -> IsoSurface {
    let d = field.dims();
    let padded = Padded { field, dims: [d[0] + 2, d[1] + 2, d[2] + 2], iso };
    let tets = kuhn_tetrahedra();
    // Cubes have lower corners 0..=d on each padded axis; one z-slab per task.
    let slabs: Vec<Vec<[u64; 3]>> = (0..=d[2])
        .into_par_iter()
        .map(|z| {
            let mut tris = Vec::new();
            for y in 0..=d[1] {
                for x in 0..=d[0] {
                    let corner = |o: [usize; 3]| [x + o[0], y + o[1], z + o[2]];
                    let first = padded.inside(corner([0, 0, 0]));
                    let uniform = (1..8).all(|c| padded.inside(corner([c & 1, (c >> 1) & 1, c >> 2])) == first);
                    if uniform {
                        continue;
                    }
                    for tet in &tets {
                        tetrahedron_triangles(&padded, tet.map(corner), &mut tris);
                    }
                }
            }
            tris
        })
        .collect();
    let key_triangles: Vec<[u64; 3]> = slabs.into_iter().flatten().collect();
    let mut keys: Vec<u64> = key_triangles.iter().flatten().copied().collect();
    keys.par_sort_unstable();
    keys.dedup();
    let geometry = field.geometry();
    let vertices = keys.par_iter().map(|&k| geometry.voxel_to_world(&padded.crossing(k))).collect();
    let flip = geometry.direction.determinant() < 0.0;
    let index = |k: u64| keys.binary_search(&k).unwrap_or(0) as u32;
    let triangles = key_triangles
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(index);
            if flip {
                [a, c, b]
            } else {
                [a, b, c]
            }
        })
        .collect();
    IsoSurface { vertices, triangles }
}

/// Surface of the voxels carrying `label` (the boundary half-way between label
/// and non-label voxel centres), normals pointing out of the label region.
pub fn marching_cubes_label(labels: &LabelVolume, label: u16) -> IsoSurface {
    let field = labels.map(|&v| if v == label { 1.0f32 } else { 0.0 });
    marching_cubes(&field, 0.5)
}
