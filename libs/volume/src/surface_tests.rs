//! Tests of the iso-surfaces: closed-form volumes, topology and orientation.

use std::collections::HashMap;

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};

use crate::test_util::run_in_pools;
use crate::{marching_cubes, marching_cubes_label, Geometry, IsoSurface, LabelVolume, Volume};

/// Checks that every directed edge occurs once and its reverse once (closed,
/// consistently oriented) and returns the Euler characteristic V − E + F.
fn closed_oriented_euler(s: &IsoSurface) -> i64 {
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for t in &s.triangles {
        assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2], "degenerate triangle {t:?}");
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            *directed.entry((a, b)).or_default() += 1;
        }
    }
    for (&(a, b), &n) in &directed {
        assert_eq!(n, 1, "directed edge {a}->{b} used {n} times");
        assert_eq!(directed.get(&(b, a)), Some(&1), "edge {a}-{b} has no opposite half");
    }
    let used: std::collections::HashSet<u32> = s.triangles.iter().flatten().copied().collect();
    assert_eq!(used.len(), s.vertices.len(), "unused vertices");
    s.vertices.len() as i64 - (directed.len() / 2) as i64 + s.triangles.len() as i64
}

fn sphere_labels(g: Geometry, center: Point3<f64>, radius: f64, label: u16) -> LabelVolume {
    let data = (0..g.len())
        .map(|n| {
            let w = g.index_to_world(n);
            if (w - center).norm() <= radius {
                label
            } else if w.x > center.x + radius + 2.0 {
                7 // another label, must not appear in the surface of `label`
            } else {
                0
            }
        })
        .collect();
    LabelVolume::from_vec(g, data).unwrap()
}

#[test]
fn voxelised_sphere_is_closed_genus_zero_and_has_the_right_volume() {
    let r = 9.0;
    for flip in [false, true] {
        let rot = Rotation3::from_euler_angles(0.3, 0.1, -0.4).into_inner();
        let dir = if flip { rot * Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0)) } else { rot };
        let g = Geometry::with_direction([30, 26, 22], [0.8, 1.0, 1.2], [-5.0, 3.0, 2.0], dir).unwrap();
        let center = g.center();
        let labels = sphere_labels(g.clone(), center, r, 3);
        let s = marching_cubes_label(&labels, 3);
        assert_eq!(closed_oriented_euler(&s), 2, "flip {flip}");
        let mask_volume = labels.data().iter().filter(|&&v| v == 3).count() as f64 * g.voxel_volume();
        let ball = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        let v = s.signed_volume();
        assert!(v > 0.0, "inward normals: {v}");
        assert!((v - mask_volume).abs() / mask_volume < 0.01, "flip {flip}: {v} vs mask {mask_volume}");
        assert!((v - ball).abs() / ball < 0.015, "flip {flip}: {v} vs ball {ball}");
        // Surface points lie within about one voxel of the sphere.
        let worst = s.vertices.iter().map(|p| ((p - center).norm() - r).abs()).fold(0.0, f64::max);
        assert!(worst < 0.9, "vertex {worst} mm off the sphere");
    }
}

#[test]
fn smooth_field_sphere_is_accurate() {
    let g = Geometry::new([32, 32, 32], [1.0, 1.0, 1.0], [0.0; 3]).unwrap();
    let c = Point3::new(15.3, 15.6, 15.1);
    let r = 10.0;
    let data = (0..g.len())
        .map(|n| {
            let [i, j, k] = g.ijk(n);
            (r - (Point3::new(i as f64, j as f64, k as f64) - c).norm()) as f32
        })
        .collect();
    let field = Volume::from_vec(g, data).unwrap();
    let s = marching_cubes(&field, 0.0);
    assert_eq!(closed_oriented_euler(&s), 2);
    let ball = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let v = s.signed_volume();
    assert!((v - ball).abs() / ball < 0.008, "{v} vs {ball}");
    let worst = s.vertices.iter().map(|p| ((p - c).norm() - r).abs()).fold(0.0, f64::max);
    assert!(worst < 0.06, "vertex {worst} mm off the sphere");
    let area = 4.0 * std::f64::consts::PI * r * r;
    assert!((s.area() - area).abs() / area < 0.01, "area {} vs {area}", s.area());
}

#[test]
fn region_touching_the_border_is_closed_by_padding() {
    let g = Geometry::new([4, 3, 2], [1.0, 2.0, 0.5], [0.0; 3]).unwrap();
    let labels = LabelVolume::filled(g, 1);
    let s = marching_cubes_label(&labels, 1);
    assert_eq!(closed_oriented_euler(&s), 2);
    // The surface lies half a voxel outside the outer centres on every face.
    let (lo, hi) = s.vertices.iter().fold(([f64::MAX; 3], [f64::MIN; 3]), |(mut lo, mut hi), p| {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
        (lo, hi)
    });
    assert_eq!(lo, [-0.5, -1.0, -0.25]);
    assert_eq!(hi, [3.5, 5.0, 0.75]);
    let v = s.signed_volume();
    // The Kuhn split cuts the box's edges and corners: a bit less than 4 × 6 × 1 mm³.
    assert!(v > 0.85 * 24.0 && v < 24.0, "{v}");
}

#[test]
fn absent_label_gives_an_empty_surface_and_vertices_are_welded() {
    let g = Geometry::new([10, 10, 10], [1.0; 3], [0.0; 3]).unwrap();
    let labels = sphere_labels(g, Point3::new(4.5, 4.5, 4.5), 3.0, 2);
    assert!(marching_cubes_label(&labels, 5).triangles.is_empty());
    let s = marching_cubes_label(&labels, 2);
    let mut positions: Vec<[u64; 3]> = s.vertices.iter().map(|p| [p.x, p.y, p.z].map(f64::to_bits)).collect();
    positions.sort_unstable();
    positions.dedup();
    assert_eq!(positions.len(), s.vertices.len(), "duplicate vertex positions");
}

#[test]
fn same_bits_with_one_and_four_threads() {
    let g = Geometry::new([20, 18, 16], [0.9, 1.0, 1.1], [0.0; 3]).unwrap();
    let labels = sphere_labels(g.clone(), g.center(), 6.0, 1);
    let (a, b) = run_in_pools(|| marching_cubes_label(&labels, 1));
    assert_eq!(a.triangles, b.triangles);
    let bits = |s: &IsoSurface| s.vertices.iter().flat_map(|p| [p.x, p.y, p.z].map(f64::to_bits)).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b));
}

#[test]
fn nan_values_are_outside_and_give_finite_vertices() {
    let g = Geometry::new([6, 6, 6], [1.0; 3], [0.0; 3]).unwrap();
    let mut field = Volume::filled(g, -1.0f32);
    for (i, j, k) in [(2, 2, 2), (3, 2, 2), (2, 3, 2), (2, 2, 3)] {
        *field.get_mut(i, j, k) = 1.0;
    }
    *field.get_mut(4, 2, 2) = f32::NAN;
    let s = marching_cubes(&field, 0.0);
    assert_eq!(closed_oriented_euler(&s), 2);
    assert!(s.vertices.iter().all(|p| p.coords.iter().all(|c| c.is_finite())));
    assert!(s.signed_volume() > 0.0);
}
