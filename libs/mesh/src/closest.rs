//! Exact closest point on a triangle (Voronoi-region classification of the query point
//! against the triangle's vertices, edges and face, after Ericson, *Real-Time Collision
//! Detection*, §5.1.5). Written from the method's description.

use nalgebra::Point3;

/// The point of triangle (a, b, c) nearest to `p`. Degenerate triangles (collinear or
/// coincident corners) give the nearest point of their segments.
pub fn closest_point_on_triangle(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>, c: &Point3<f64>) -> Point3<f64> {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a; // vertex region A
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return *b; // vertex region B
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * safe_ratio(d1, d1 - d3); // edge region AB
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return *c; // vertex region C
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * safe_ratio(d2, d2 - d6); // edge region AC
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * safe_ratio(d4 - d3, (d4 - d3) + (d5 - d6)); // edge region BC
    }
    let denom = va + vb + vc;
    if denom.abs() <= f64::MIN_POSITIVE || !denom.is_finite() {
        return nearest_on_edges(p, a, b, c);
    }
    let v = vb / denom;
    let w = vc / denom;
    a + ab * v + ac * w // face region
}

/// Barycentric coordinates (wa, wb, wc), summing to 1, of the projection of `p` onto
/// the plane of triangle (a, b, c): `p ≈ wa·a + wb·b + wc·c` for a point on the triangle
/// (e.g. from [`closest_point_on_triangle`]), for interpolating vertex data there.
/// A degenerate triangle gives the weights of its nearest corner.
pub fn barycentric(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>, c: &Point3<f64>) -> [f64; 3] {
    let (v0, v1, v2) = (b - a, c - a, p - a);
    let (d00, d01, d11) = (v0.dot(&v0), v0.dot(&v1), v1.dot(&v1));
    let (d20, d21) = (v2.dot(&v0), v2.dot(&v1));
    let denom = d00 * d11 - d01 * d01;
    if denom.abs() <= f64::EPSILON * d00 * d11 || denom == 0.0 {
        let d = [(p - a).norm_squared(), (p - b).norm_squared(), (p - c).norm_squared()];
        let i = (0..3).fold(0, |best, i| if d[i] < d[best] { i } else { best });
        let mut w = [0.0; 3];
        w[i] = 1.0;
        return w;
    }
    let v = (d11 * d20 - d01 * d21) / denom;
    let w = (d00 * d21 - d01 * d20) / denom;
    [1.0 - v - w, v, w]
}

/// Distance from `p` to triangle (a, b, c).
pub fn point_triangle_distance(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>, c: &Point3<f64>) -> f64 {
    (p - closest_point_on_triangle(p, a, b, c)).norm()
}

#[inline]
fn safe_ratio(num: f64, den: f64) -> f64 {
    if den > 0.0 {
        (num / den).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

fn nearest_on_segment(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> Point3<f64> {
    let ab = b - a;
    let len2 = ab.norm_squared();
    if len2 <= 0.0 {
        return *a;
    }
    a + ab * ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
}

/// Fallback for a degenerate triangle: the best of its three edges.
fn nearest_on_edges(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>, c: &Point3<f64>) -> Point3<f64> {
    let candidates = [nearest_on_segment(p, a, b), nearest_on_segment(p, b, c), nearest_on_segment(p, c, a)];
    let mut best = candidates[0];
    for q in &candidates[1..] {
        if (p - q).norm_squared() < (p - best).norm_squared() {
            best = *q;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn random_point(rng: &mut rand_chacha::ChaCha8Rng, scale: f64) -> Point3<f64> {
        Point3::new(rng.gen_range(-scale..scale), rng.gen_range(-scale..scale), rng.gen_range(-scale..scale))
    }

    /// Dense barycentric sampling of the triangle: the true distance is ≤ every sample's,
    /// and within the sampling step of the best sample.
    #[test]
    fn agrees_with_brute_force_sampling_on_random_triangles() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let n = 200;
        for _ in 0..300 {
            let (a, b, c) = (random_point(&mut rng, 1.0), random_point(&mut rng, 1.0), random_point(&mut rng, 1.0));
            let p = random_point(&mut rng, 2.0);
            let q = closest_point_on_triangle(&p, &a, &b, &c);
            let d = (p - q).norm();
            let mut best = f64::INFINITY;
            for i in 0..=n {
                for j in 0..=(n - i) {
                    let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                    let s = a + (b - a) * u + (c - a) * v;
                    best = best.min((p - s).norm());
                }
            }
            let step =
                [(b - a).norm(), (c - a).norm(), (c - b).norm()].iter().fold(0.0f64, |m, &x| m.max(x)) / n as f64;
            assert!(d <= best + 1e-12, "closest {d} above a sample {best}");
            assert!(best - d <= step, "closest {d} too far below best sample {best} (step {step})");
            // q lies on the triangle: barycentric coordinates in [0, 1].
            let n_tri = (b - a).cross(&(c - a));
            assert!((q - a).dot(&n_tri).abs() <= 1e-9 * n_tri.norm().max(1.0));
        }
    }

    #[test]
    fn regions_of_a_unit_right_triangle() {
        let (a, b, c) = (Point3::origin(), Point3::new(1.0, 0.0, 0.0), Point3::new(0.0, 1.0, 0.0));
        let cases = [
            (Point3::new(0.25, 0.25, 2.0), Point3::new(0.25, 0.25, 0.0), 2.0),
            (Point3::new(-1.0, -1.0, 0.0), a, 2f64.sqrt()),
            (Point3::new(2.0, -1.0, 0.0), b, 2f64.sqrt()),
            (Point3::new(0.5, -3.0, 4.0), Point3::new(0.5, 0.0, 0.0), 5.0),
            (Point3::new(1.0, 1.0, 0.0), Point3::new(0.5, 0.5, 0.0), 0.5f64.sqrt()),
        ];
        for (p, expected, dist) in cases {
            let q = closest_point_on_triangle(&p, &a, &b, &c);
            assert!((q - expected).norm() < 1e-14, "{p} → {q}, expected {expected}");
            assert!((point_triangle_distance(&p, &a, &b, &c) - dist).abs() < 1e-14);
        }
    }

    #[test]
    fn barycentric_weights_rebuild_the_point() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for _ in 0..100 {
            let (a, b, c) = (random_point(&mut rng, 1.0), random_point(&mut rng, 1.0), random_point(&mut rng, 1.0));
            let q = closest_point_on_triangle(&random_point(&mut rng, 2.0), &a, &b, &c);
            let w = barycentric(&q, &a, &b, &c);
            let back = Point3::from(a.coords * w[0] + b.coords * w[1] + c.coords * w[2]);
            assert!((back - q).norm() < 1e-9, "{back} vs {q}");
            assert!(w.iter().all(|&x| (-1e-9..=1.0 + 1e-9).contains(&x)));
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        let (a, b, c) = (Point3::origin(), Point3::new(2.0, 0.0, 0.0), Point3::new(0.0, 4.0, 0.0));
        assert_eq!(barycentric(&Point3::new(0.5, 1.0, 3.0), &a, &b, &c), [0.5, 0.25, 0.25]);
    }

    #[test]
    fn degenerate_triangle_uses_its_segment() {
        let (a, b, c) = (Point3::origin(), Point3::new(2.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0));
        let p = Point3::new(1.5, 1.0, 0.0);
        assert!((point_triangle_distance(&p, &a, &b, &c) - 1.0).abs() < 1e-14);
        let q = closest_point_on_triangle(&p, &a, &a, &a);
        assert_eq!(q, a);
    }
}
