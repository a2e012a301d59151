//! Surface-element ("surfel") areas of the 256 possible 2×2×2 voxel neighbourhoods.
//!
//! The surface of a binary mask is sampled at voxel *corners*: each corner sees the
//! 8 voxels around it, and their in/out pattern is an 8-bit code. A marching-cubes
//! rule places a small polygon inside the 2×2×2 cell of voxel centres, through the
//! midpoints of the cell edges whose two voxels differ; the polygon's area (in mm²,
//! after scaling by the voxel spacing) is the weight of that corner's surfel.
//!
//! We derive the table instead of storing numbers, with the rule that reproduces
//! DeepMind's `surface-distance` lookup table (verified for all 256 codes at three
//! spacings, isotropic and anisotropic; see the checksum test below):
//!
//! * **Code bits.** Bit `7 − (4a + 2b + c)` is the voxel at offset `(a, b, c)`
//!   (along i, j, k) from the corner's lower voxel: bit 0 is the `(1,1,1)` voxel, bit
//!   7 the `(0,0,0)` voxel. (This is that package's 2×2×2 correlation kernel
//!   `[[[128,64],[32,16]],[[8,4],[2,1]]]` with array axes 0, 1, 2 = i, j, k.)
//! * **Polygons.** On each face of the cell, the cut edges are joined in pairs. A face
//!   with two diagonal voxels of each kind is ambiguous: when at most 4 voxels are
//!   inside, each *inside* voxel of that face is cut off by its own segment; with
//!   more than 4, each *outside* voxel is (a code and its complement therefore get
//!   the same polygons, as in the classic 15-case marching cubes). The segments are
//!   chained into closed polygons of 3 to 6 vertices.
//! * **Triangulation** (it matters only for non-planar polygons, and only through
//!   the anisotropic scaling): triangles and quadrilaterals as a fan; pentagons as
//!   the fan of largest area in voxel units; hexagons as the central triangle on
//!   alternate vertices plus the three ears.

/// Unit-cell position (along i, j, k; each 0 or 1) of the voxel encoded by `bit`.
fn voxel_offset(bit: usize) -> [f64; 3] {
    let o = 7 - bit;
    [((o >> 2) & 1) as f64, ((o >> 1) & 1) as f64, (o & 1) as f64]
}

/// The 12 cell edges, as pairs of code bits that differ along one axis.
fn cell_edges() -> Vec<(usize, usize)> {
    let mut edges = Vec::with_capacity(12);
    for a in 0..8 {
        for b in (a + 1)..8 {
            let (pa, pb) = (voxel_offset(a), voxel_offset(b));
            let differing = (0..3).filter(|&k| pa[k] != pb[k]).count();
            if differing == 1 {
                edges.push((a, b));
            }
        }
    }
    edges
}

/// The 6 cell faces, each as its 4 code bits in cyclic order around the face.
fn cell_faces() -> Vec<[usize; 4]> {
    let mut faces = Vec::with_capacity(6);
    for axis in 0..3 {
        for value in [0.0, 1.0] {
            let on_face: Vec<usize> = (0..8).filter(|&b| voxel_offset(b)[axis] == value).collect();
            // Order: start anywhere, then always step to a neighbour along one axis.
            let mut cycle = vec![on_face[0]];
            while cycle.len() < 4 {
                let last = voxel_offset(cycle[cycle.len() - 1]);
                let next = on_face.iter().copied().find(|&b| {
                    let p = voxel_offset(b);
                    !cycle.contains(&b) && (0..3).filter(|&k| p[k] != last[k]).count() == 1
                });
                match next {
                    Some(b) => cycle.push(b),
                    None => break,
                }
            }
            faces.push([cycle[0], cycle[1], cycle[2], cycle[3]]);
        }
    }
    faces
}

/// Index in `edges` of the edge between bits `a` and `b`.
fn edge_index(edges: &[(usize, usize)], a: usize, b: usize) -> usize {
    let key = (a.min(b), a.max(b));
    edges.iter().position(|&e| e == key).unwrap_or(usize::MAX)
}

/// The marching-cubes polygons of one code, as lists of edge-midpoint positions.
fn polygons(code: u8, edges: &[(usize, usize)], faces: &[[usize; 4]]) -> Vec<Vec<[f64; 3]>> {
    let inside = |bit: usize| (code >> bit) & 1 == 1;
    let separate_inside = code.count_ones() <= 4;
    let mut segments: Vec<(usize, usize)> = Vec::new();
    for face in faces {
        let cut: Vec<usize> = (0..4)
            .filter(|&i| inside(face[i]) != inside(face[(i + 1) % 4]))
            .map(|i| edge_index(edges, face[i], face[(i + 1) % 4]))
            .collect();
        match cut.len() {
            2 => segments.push((cut[0], cut[1])),
            4 => {
                for i in 0..4 {
                    if inside(face[i]) == separate_inside {
                        let before = edge_index(edges, face[(i + 3) % 4], face[i]);
                        let after = edge_index(edges, face[i], face[(i + 1) % 4]);
                        segments.push((before, after));
                    }
                }
            }
            _ => {}
        }
    }
    chain(&segments)
        .into_iter()
        .map(|loop_edges| {
            loop_edges
                .into_iter()
                .map(|e| {
                    let (pa, pb) = (voxel_offset(edges[e].0), voxel_offset(edges[e].1));
                    [(pa[0] + pb[0]) / 2.0, (pa[1] + pb[1]) / 2.0, (pa[2] + pb[2]) / 2.0]
                })
                .collect()
        })
        .collect()
}

/// Joins segments (pairs of edge ids, every edge in exactly two segments) into loops.
fn chain(segments: &[(usize, usize)]) -> Vec<Vec<usize>> {
    let mut used = vec![false; segments.len()];
    let mut loops = Vec::new();
    for start in 0..segments.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let (first, mut current) = segments[start];
        let mut loop_edges = vec![first];
        while current != first {
            loop_edges.push(current);
            let next =
                (0..segments.len()).find(|&s| !used[s] && (segments[s].0 == current || segments[s].1 == current));
            let Some(s) = next else { break };
            used[s] = true;
            current = if segments[s].0 == current { segments[s].1 } else { segments[s].0 };
        }
        loops.push(loop_edges);
    }
    loops
}

/// Half the cross product: the triangle's area vector in voxel units.
fn triangle_normal(p: [f64; 3], q: [f64; 3], r: [f64; 3]) -> [f64; 3] {
    let u = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
    let v = [r[0] - p[0], r[1] - p[1], r[2] - p[2]];
    [0.5 * (u[1] * v[2] - u[2] * v[1]), 0.5 * (u[2] * v[0] - u[0] * v[2]), 0.5 * (u[0] * v[1] - u[1] * v[0])]
}

fn norm(n: [f64; 3]) -> f64 {
    (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
}

fn fan(polygon: &[[f64; 3]], apex: usize) -> Vec<[f64; 3]> {
    let n = polygon.len();
    (1..n - 1).map(|k| triangle_normal(polygon[apex], polygon[(apex + k) % n], polygon[(apex + k + 1) % n])).collect()
}

/// Triangle area vectors of one polygon, triangulated by the rule in the module doc.
fn triangulate(polygon: &[[f64; 3]]) -> Vec<[f64; 3]> {
    match polygon.len() {
        0..=2 => Vec::new(),
        5 => {
            let mut best: Option<(f64, Vec<[f64; 3]>)> = None;
            for apex in 0..5 {
                let triangles = fan(polygon, apex);
                let area: f64 = triangles.iter().map(|&t| norm(t)).sum();
                if best.as_ref().is_none_or(|(a, _)| area > *a + 1e-12) {
                    best = Some((area, triangles));
                }
            }
            best.map(|(_, t)| t).unwrap_or_default()
        }
        6 => {
            let p = polygon;
            vec![
                triangle_normal(p[0], p[1], p[2]),
                triangle_normal(p[2], p[3], p[4]),
                triangle_normal(p[4], p[5], p[0]),
                triangle_normal(p[0], p[2], p[4]),
            ]
        }
        _ => fan(polygon, 0),
    }
}

/// Triangle area vectors (voxel units) of the surfel of every code.
fn surfel_normals() -> Vec<Vec<[f64; 3]>> {
    let edges = cell_edges();
    let faces = cell_faces();
    (0..=255u8).map(|code| polygons(code, &edges, &faces).iter().flat_map(|p| triangulate(p)).collect()).collect()
}

/// Surfel area in mm² for each of the 256 neighbourhood codes, for voxel `spacing`
/// (mm along i, j, k). An area vector `n` in voxel units becomes
/// `(n_i s_j s_k, n_j s_i s_k, n_k s_i s_j)` in mm² (the cofactor of diag(s)).
/// Codes 0 and 255 (all out, all in) have no surface and area 0.
pub fn surfel_area_table(spacing: [f64; 3]) -> [f64; 256] {
    let [si, sj, sk] = spacing;
    let mut table = [0.0; 256];
    for (code, normals) in surfel_normals().into_iter().enumerate() {
        table[code] = normals.iter().map(|n| norm([n[0] * sj * sk, n[1] * si * sk, n[2] * si * sj])).sum();
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn single_corner_is_the_corner_triangle() {
        let t = surfel_area_table([1.0, 1.0, 1.0]);
        assert_relative_eq!(t[1], 3f64.sqrt() / 8.0, epsilon = 1e-15);
        assert_relative_eq!(t[128], 3f64.sqrt() / 8.0, epsilon = 1e-15);
        assert_eq!(t[0], 0.0);
        assert_eq!(t[255], 0.0);
    }

    #[test]
    fn planar_cases_have_their_exact_areas() {
        let t = surfel_area_table([1.0, 1.0, 1.0]);
        // Two voxels along k: a rectangle 1 × √2/2.
        assert_relative_eq!(t[0b0000_0011], 0.5f64.sqrt(), epsilon = 1e-15);
        // One full face of the cell inside (4 voxels with a = 1): the unit square at i = ½.
        assert_relative_eq!(t[0b0000_1111], 1.0, epsilon = 1e-15);
        // A voxel and its three neighbours: the regular hexagon of side √2/2.
        assert_relative_eq!(t[0b0001_0111], 3.0 * 3f64.sqrt() / 4.0, epsilon = 1e-15);
        // Non-planar pentagon (three voxels in an L): ½ + √3/4 + √3/8.
        assert_relative_eq!(t[7], 0.5 + 3f64.sqrt() * 3.0 / 8.0, epsilon = 1e-15);
    }

    #[test]
    fn full_face_scales_with_the_face_spacing() {
        // The square of code 15 lies across j and k: area s_j s_k.
        let t = surfel_area_table([0.4, 0.7, 1.3]);
        assert_relative_eq!(t[0b0000_1111], 0.7 * 1.3, epsilon = 1e-15);
    }

    #[test]
    fn complement_has_the_same_area() {
        let t = surfel_area_table([0.4, 0.7, 1.3]);
        for code in 0..256 {
            assert_relative_eq!(t[code], t[255 - code], epsilon = 1e-15);
        }
    }

    /// Checksums of DeepMind's published lookup table (`surface_distance/
    /// lookup_tables.py`, evaluated with its `create_table_neighbour_code_to_surface_area`):
    /// Σ_c area(c) and Σ_c (c+1)·area(c). The second catches a permuted code order.
    #[test]
    fn matches_the_surface_distance_package_table() {
        for (spacing, sum, weighted) in [
            ([1.0, 1.0, 1.0], 241.34313970553737, 31012.593452161556),
            ([0.4, 0.7, 1.3], 147.59857420082383, 18966.416784805846),
        ] {
            let t = surfel_area_table(spacing);
            let s: f64 = t.iter().sum();
            let w: f64 = t.iter().enumerate().map(|(c, a)| (c + 1) as f64 * a).sum();
            assert_relative_eq!(s, sum, epsilon = 1e-9);
            assert_relative_eq!(w, weighted, epsilon = 1e-7);
        }
        let t = surfel_area_table([0.4, 0.7, 1.3]);
        assert_relative_eq!(t[7], 0.8618188325286822, epsilon = 1e-12);
        assert_relative_eq!(t[27], 0.9280990745434472, epsilon = 1e-12);
        assert_relative_eq!(t[60], 1.0480935072788113, epsilon = 1e-12);
    }
}
