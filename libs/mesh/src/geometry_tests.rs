use approx::assert_relative_eq;
use nalgebra::{Point3, Vector3};

use crate::{BoundaryTag, MeshError, TriMesh};

fn p(x: f64, y: f64, z: f64) -> Point3<f64> {
    Point3::new(x, y, z)
}

/// Unit square in z = 0, two counter-clockwise triangles seen from +z.
fn square() -> TriMesh {
    TriMesh::new(vec![p(0., 0., 0.), p(1., 0., 0.), p(1., 1., 0.), p(0., 1., 0.)], vec![[0, 1, 2], [0, 2, 3]], 1)
        .unwrap()
}

/// An open cylinder of radius r, height h, n segments: two boundary circles.
fn tube(n: usize, r: f64, h: f64) -> TriMesh {
    let mut v = Vec::new();
    for z in [0.0, h] {
        for i in 0..n {
            let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            v.push(p(r * a.cos(), r * a.sin(), z));
        }
    }
    let n32 = n as u32;
    let mut t = Vec::new();
    for i in 0..n32 {
        let j = (i + 1) % n32;
        t.push([i, j, j + n32]);
        t.push([i, j + n32, i + n32]);
    }
    TriMesh::new(v, t, 2).unwrap()
}

#[test]
fn normals_areas_and_per_leaflet_totals() {
    let mut m = square();
    m.leaflet = vec![1, 3];
    for n in m.triangle_normals() {
        assert_relative_eq!(n, Vector3::z(), epsilon = 1e-15);
    }
    assert_eq!(m.triangle_areas(), vec![0.5, 0.5]);
    assert_eq!(m.total_area(), 1.0);
    let per = m.area_per_leaflet();
    assert_eq!(per.get(&1), Some(&0.5));
    assert_eq!(per.get(&3), Some(&0.5));
    let t = tube(64, 2.0, 3.0);
    // A polygonal cylinder's area is n · chord · h.
    let chord = 2.0 * 2.0 * (std::f64::consts::PI / 64.0).sin();
    assert_relative_eq!(t.total_area(), 64.0 * chord * 3.0, max_relative = 1e-12);
}

#[test]
fn vertex_normals_are_area_weighted() {
    // Two unit right triangles sharing edge (0,0,0)-(0,1,0): one in z=0 (normal +z),
    // one in x=0 (normal +x). Shared vertices get (x+z)/√2.
    let m =
        TriMesh::new(vec![p(0., 0., 0.), p(0., 1., 0.), p(1., 0., 0.), p(0., 0., 1.)], vec![[0, 2, 1], [0, 1, 3]], 1)
            .unwrap();
    let tn = m.triangle_normals();
    assert_relative_eq!(tn[0], Vector3::z(), epsilon = 1e-15);
    assert_relative_eq!(tn[1], Vector3::x(), epsilon = 1e-15);
    let vn = m.vertex_normals();
    let s = 0.5f64.sqrt();
    assert_relative_eq!(vn[0], Vector3::new(s, 0.0, s), epsilon = 1e-15);
    assert_relative_eq!(vn[1], Vector3::new(s, 0.0, s), epsilon = 1e-15);
    assert_relative_eq!(vn[2], Vector3::z(), epsilon = 1e-15);
    assert_relative_eq!(vn[3], Vector3::x(), epsilon = 1e-15);
}

#[test]
fn edges_lengths_and_boundary_of_the_square() {
    let m = square();
    assert_eq!(m.edges(), vec![[0, 1], [0, 2], [0, 3], [1, 2], [2, 3]]);
    let l = m.edge_lengths();
    assert_eq!(&l[..1], &[1.0]);
    assert_relative_eq!(l[1], 2f64.sqrt(), epsilon = 1e-15);
    assert_eq!(m.boundary_edges().unwrap(), vec![[0, 1], [1, 2], [2, 3], [3, 0]]);
    assert_eq!(m.boundary_loops().unwrap(), vec![vec![0, 1, 2, 3]]);
    let (lo, hi) = m.bounding_box().unwrap();
    assert_eq!((lo, hi), (p(0., 0., 0.), p(1., 1., 0.)));
    assert!(TriMesh::default().bounding_box().is_none());
}

#[test]
fn tube_has_two_loops_of_the_polygon_perimeter() {
    let m = tube(12, 1.0, 2.0);
    let loops = m.boundary_loops().unwrap();
    assert_eq!(loops.len(), 2);
    assert_eq!(loops[0], (0..12).collect::<Vec<u32>>());
    // The top circle runs the other way (the triangles lie below it).
    assert_eq!(loops[1][0], 12);
    assert_eq!(loops[1][1], 23);
    let s = m.stats().unwrap();
    let chord = 2.0 * (std::f64::consts::PI / 12.0).sin();
    assert_relative_eq!(s.boundary_lengths.untagged, 24.0 * chord, max_relative = 1e-12);
    assert_eq!(s.boundary_loops, 2);
    assert_eq!(s.triangles_per_leaflet.get(&2), Some(&24));
}

#[test]
fn non_manifold_edge_and_vertex_are_errors() {
    let fin = TriMesh::new(
        vec![p(0., 0., 0.), p(1., 0., 0.), p(0., 1., 0.), p(0., -1., 0.), p(0., 0., 1.)],
        vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
        1,
    )
    .unwrap();
    match fin.boundary_edges() {
        Err(MeshError::NonManifoldEdge { edge, triangles }) => assert_eq!((edge, triangles), ([0, 1], 3)),
        other => panic!("expected NonManifoldEdge, got {other:?}"),
    }
    assert!(fin.stats().is_err());
    // Two triangles touching at vertex 0 only (a bow tie).
    let bowtie = TriMesh::new(
        vec![p(0., 0., 0.), p(1., 0., 0.), p(1., 1., 0.), p(-1., 0., 0.), p(-1., -1., 0.)],
        vec![[0, 1, 2], [0, 3, 4]],
        1,
    )
    .unwrap();
    match bowtie.boundary_loops() {
        Err(MeshError::NonManifoldVertex { vertex, boundary_edges }) => assert_eq!((vertex, boundary_edges), (0, 4)),
        other => panic!("expected NonManifoldVertex, got {other:?}"),
    }
}

#[test]
fn quality_of_known_triangles() {
    let right = square().triangle_quality();
    assert_relative_eq!(right[0].min_angle_deg, 45.0, epsilon = 1e-12);
    // r_in = (2 − √2)/2, r_circ = √2/2 → 2 r_in / r_circ = 2(√2 − 1).
    assert_relative_eq!(right[0].radius_ratio, 2.0 * (2f64.sqrt() - 1.0), epsilon = 1e-12);
    let h = 3f64.sqrt() / 2.0;
    let eq = TriMesh::new(vec![p(0., 0., 0.), p(1., 0., 0.), p(0.5, h, 0.)], vec![[0, 1, 2]], 1).unwrap();
    let q = eq.triangle_quality()[0];
    assert_relative_eq!(q.min_angle_deg, 60.0, epsilon = 1e-12);
    assert_relative_eq!(q.radius_ratio, 1.0, epsilon = 1e-12);
    let flat = TriMesh::new(vec![p(0., 0., 0.), p(1., 0., 0.), p(2., 0., 0.)], vec![[0, 1, 2]], 1).unwrap();
    assert_eq!(flat.triangle_quality()[0].radius_ratio, 0.0);
    assert_eq!(flat.triangle_normal(0), Vector3::zeros());
}

#[test]
fn orientation_check_and_flips() {
    let mut m = square();
    assert!(m.is_consistently_oriented().unwrap());
    m.triangles[1] = [0, 3, 2];
    assert_eq!(m.inconsistent_edges().unwrap(), vec![[0, 2]]);
    m.triangles[1] = [0, 2, 3];
    m.flip();
    assert!(m.is_consistently_oriented().unwrap());
    assert_relative_eq!(m.triangle_normal(0), -Vector3::z(), epsilon = 1e-15);
    m.leaflet = vec![1, 2];
    m.flip_leaflet(2);
    assert_relative_eq!(m.triangle_normal(1), Vector3::z(), epsilon = 1e-15);
    assert_relative_eq!(m.triangle_normal(0), -Vector3::z(), epsilon = 1e-15);
    assert!(!m.is_consistently_oriented().unwrap());
}

#[test]
fn stats_summarise_edges_angles_and_tagged_boundary() {
    let mut m = square();
    m.boundary = vec![BoundaryTag::Attached, BoundaryTag::Attached, BoundaryTag::FreeEdge, BoundaryTag::FreeEdge];
    let s = m.stats().unwrap();
    assert_eq!((s.vertices, s.triangles), (4, 2));
    assert_eq!(s.edge_length_min, 1.0);
    assert_relative_eq!(s.edge_length_max, 2f64.sqrt(), epsilon = 1e-15);
    assert_relative_eq!(s.edge_length_mean, (4.0 + 2f64.sqrt()) / 5.0, epsilon = 1e-15);
    assert_relative_eq!(s.min_angle_deg, 45.0, epsilon = 1e-12);
    assert_eq!(s.boundary_lengths.attached, 1.0);
    assert_eq!(s.boundary_lengths.free_edge, 1.0);
    assert_eq!(s.boundary_lengths.mixed, 2.0);
    assert_eq!(s.boundary_lengths.untagged, 0.0);
    assert_eq!(s.area_per_leaflet.get(&1), Some(&1.0));
}
