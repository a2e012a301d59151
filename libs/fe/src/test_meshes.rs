//! Meshes for the verification tests.

use std::f64::consts::PI;

use nalgebra::{Point3, Vector3};
use vt_mesh::{BoundaryTag, TriMesh};

/// Orients every triangle so that its normal has a positive dot product with `side(centroid)`.
fn orient(vertices: &[Point3<f64>], tris: &mut [[u32; 3]], side: impl Fn(&Vector3<f64>) -> Vector3<f64>) {
    for t in tris.iter_mut() {
        let [a, b, c] = t.map(|v| vertices[v as usize].coords);
        if (b - a).cross(&(c - a)).dot(&side(&((a + b + c) / 3.0))) < 0.0 {
            t.swap(1, 2);
        }
    }
}

/// Flat nx × ny rectangle [0, lx] × [0, ly] in z = 0, normals +z, with alternating ("union
/// jack") or uniform diagonals; interior vertices jittered by `jitter` × cell size
/// (deterministic pattern).
pub fn rectangle(nx: usize, ny: usize, lx: f64, ly: f64, jitter: f64, alternating: bool) -> TriMesh {
    let (dx, dy) = (lx / nx as f64, ly / ny as f64);
    let mut vertices = Vec::new();
    for j in 0..=ny {
        for i in 0..=nx {
            let interior = i > 0 && i < nx && j > 0 && j < ny;
            let (sx, sy) = if interior {
                let k = (i * 7 + j * 13) as f64;
                ((k * 1.7).sin() * jitter * dx, (k * 2.3).cos() * jitter * dy)
            } else {
                (0.0, 0.0)
            };
            vertices.push(Point3::new(i as f64 * dx + sx, j as f64 * dy + sy, 0.0));
        }
    }
    let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut tris = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if !alternating || (i + j) % 2 == 0 {
                tris.extend([[a, b, c], [a, c, d]]);
            } else {
                tris.extend([[a, b, d], [b, c, d]]);
            }
        }
    }
    orient(&vertices, &mut tris, |_| Vector3::z());
    TriMesh::new(vertices, tris, 1).expect("valid rectangle")
}

/// Flat disc of radius `radius` with `rings` rings of 6i vertices (FEBio-style polar mesh),
/// normals +z, rim vertices tagged `Attached`.
pub fn disc(rings: usize, radius: f64) -> TriMesh {
    let mut vertices = vec![Point3::origin()];
    let mut ring_start = vec![0usize];
    for i in 1..=rings {
        ring_start.push(vertices.len());
        let m = 6 * i;
        for k in 0..m {
            let th = 2.0 * PI * k as f64 / m as f64;
            let r = radius * i as f64 / rings as f64;
            vertices.push(Point3::new(r * th.cos(), r * th.sin(), 0.0));
        }
    }
    let mut tris = Vec::new();
    for i in 1..=rings {
        let (m_in, m_out) = (if i == 1 { 1 } else { 6 * (i - 1) }, 6 * i);
        let inner = |j: usize| (ring_start[i - 1] + j % m_in) as u32;
        let outer = |k: usize| (ring_start[i] + k % m_out) as u32;
        if m_in == 1 {
            tris.extend((0..m_out).map(|k| [inner(0), outer(k), outer(k + 1)]));
            continue;
        }
        let (mut j, mut k) = (0usize, 0usize);
        while j < m_in || k < m_out {
            // Advance on the ring whose next vertex comes first in angle (zipper).
            let next_in = (j + 1) as f64 / m_in as f64;
            let next_out = (k + 1) as f64 / m_out as f64;
            if k < m_out && (j >= m_in || next_out <= next_in) {
                tris.push([inner(j), outer(k), outer(k + 1)]);
                k += 1;
            } else {
                tris.push([inner(j), outer(k), inner(j + 1)]);
                j += 1;
            }
        }
    }
    orient(&vertices, &mut tris, |_| Vector3::z());
    let mut mesh = TriMesh::new(vertices, tris, 1).expect("valid disc");
    for v in ring_start[rings]..mesh.vertices.len() {
        mesh.boundary[v] = BoundaryTag::Attached;
    }
    mesh
}

#[allow(clippy::needless_range_loop)]
/// One octant (x, y, z ≥ 0) of a sphere of radius `radius`, n × n subdivision of the
/// spherical triangle, normals pointing inward (the pressurised side is the inside).
pub fn sphere_octant(n: usize, radius: f64) -> TriMesh {
    let corners = [Vector3::x(), Vector3::y(), Vector3::z()];
    let mut vertices = Vec::new();
    let mut index = vec![vec![0u32; n + 1]; n + 1];
    for i in 0..=n {
        for j in 0..=(n - i) {
            let k = n - i - j;
            let p = (corners[0] * i as f64 + corners[1] * j as f64 + corners[2] * k as f64).normalize() * radius;
            index[i][j] = vertices.len() as u32;
            vertices.push(Point3::from(p));
        }
    }
    let mut tris = Vec::new();
    for i in 0..n {
        for j in 0..(n - i) {
            tris.push([index[i][j], index[i + 1][j], index[i][j + 1]]);
            if j + 1 < n - i {
                tris.push([index[i + 1][j], index[i + 1][j + 1], index[i][j + 1]]);
            }
        }
    }
    orient(&vertices, &mut tris, |c| -c);
    TriMesh::new(vertices, tris, 1).expect("valid octant")
}
