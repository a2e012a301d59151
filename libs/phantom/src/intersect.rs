//! Self-intersection test of a triangle mesh: every pair of triangles that share no
//! vertex (by index or by position) and whose boxes overlap is tested edge-against-
//! triangle. A uniform grid of boxes is the broad phase.

use std::collections::HashMap;

use nalgebra::Point3;

/// Pairs (i, j), i < j, of non-adjacent triangles that intersect, in order.
/// `tolerance` (mm) is how far apart two corners may be and still count as shared.
pub fn self_intersections(vertices: &[Point3<f64>], triangles: &[[u32; 3]], tolerance: f64) -> Vec<(usize, usize)> {
    let corners: Vec<[Point3<f64>; 3]> = triangles.iter().map(|t| t.map(|i| vertices[i as usize])).collect();
    let boxes: Vec<(Point3<f64>, Point3<f64>)> =
        corners.iter().map(|c| (c[0].inf(&c[1]).inf(&c[2]), c[0].sup(&c[1]).sup(&c[2]))).collect();
    if boxes.is_empty() {
        return Vec::new();
    }
    let mean = boxes.iter().map(|b| (b.1 - b.0).max()).sum::<f64>() / boxes.len() as f64;
    let cell = mean.max(1e-6) * 2.0;
    let key = |p: &Point3<f64>| [0, 1, 2].map(|a| (p[a] / cell).floor() as i64);
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (t, b) in boxes.iter().enumerate() {
        let (lo, hi) = (key(&b.0), key(&b.1));
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    grid.entry([x, y, z]).or_default().push(t);
                }
            }
        }
    }
    let mut found = Vec::new();
    let mut seen = vec![usize::MAX; triangles.len()];
    for i in 0..triangles.len() {
        let (lo, hi) = (key(&boxes[i].0), key(&boxes[i].1));
        for x in lo[0]..=hi[0] {
            for y in lo[1]..=hi[1] {
                for z in lo[2]..=hi[2] {
                    for &j in grid.get(&[x, y, z]).map(|v| v.as_slice()).unwrap_or(&[]) {
                        if j <= i || seen[j] == i {
                            continue;
                        }
                        seen[j] = i;
                        if boxes_overlap(&boxes[i], &boxes[j])
                            && !share_corner(&triangles[i], &triangles[j], &corners[i], &corners[j], tolerance)
                            && triangles_intersect(&corners[i], &corners[j])
                        {
                            found.push((i, j));
                        }
                    }
                }
            }
        }
    }
    found.sort_unstable();
    found
}

fn boxes_overlap(a: &(Point3<f64>, Point3<f64>), b: &(Point3<f64>, Point3<f64>)) -> bool {
    (0..3).all(|k| a.0[k] <= b.1[k] && b.0[k] <= a.1[k])
}

fn share_corner(ti: &[u32; 3], tj: &[u32; 3], ci: &[Point3<f64>; 3], cj: &[Point3<f64>; 3], tol: f64) -> bool {
    ti.iter().any(|a| tj.contains(a)) || ci.iter().any(|p| cj.iter().any(|q| (p - q).norm() <= tol))
}

/// True when an edge of one triangle passes through the interior of the other.
pub fn triangles_intersect(a: &[Point3<f64>; 3], b: &[Point3<f64>; 3]) -> bool {
    let edges = |t: &[Point3<f64>; 3]| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])];
    edges(a).iter().any(|(p, q)| segment_hits_triangle(p, q, b))
        || edges(b).iter().any(|(p, q)| segment_hits_triangle(p, q, a))
}

/// Möller–Trumbore restricted to the segment p → q (parallel segments never hit).
fn segment_hits_triangle(p: &Point3<f64>, q: &Point3<f64>, t: &[Point3<f64>; 3]) -> bool {
    let dir = q - p;
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let h = dir.cross(&e2);
    let det = e1.dot(&h);
    let scale = dir.norm() * e1.norm() * e2.norm();
    if det.abs() <= 1e-12 * scale {
        return false;
    }
    let s = p - t[0];
    let a = s.dot(&h) / det;
    if !(0.0..=1.0).contains(&a) {
        return false;
    }
    let qv = s.cross(&e1);
    let b = dir.dot(&qv) / det;
    if b < 0.0 || a + b > 1.0 {
        return false;
    }
    let along = e2.dot(&qv) / det;
    (0.0..=1.0).contains(&along)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_triangles_are_found_and_separate_ones_not() {
        let vertices = vec![
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(2.0, 0.0, 0.0),
            Point3::new(0.0, 2.0, 0.0),
            // pierces the first triangle
            Point3::new(0.5, 0.5, -1.0),
            Point3::new(0.5, 0.5, 1.0),
            Point3::new(0.6, 1.5, 0.0),
            // parallel, 0.5 mm above: no hit
            Point3::new(0.0, 0.0, 0.5),
            Point3::new(2.0, 0.0, 0.5),
            Point3::new(0.0, 2.0, 0.5),
        ];
        let triangles = vec![[0, 1, 2], [3, 4, 5], [6, 7, 8]];
        assert_eq!(self_intersections(&vertices, &triangles, 1e-9), vec![(0, 1), (1, 2)]);
    }
}
