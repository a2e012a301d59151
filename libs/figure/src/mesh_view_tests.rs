use nalgebra::Point3;
use vt_mesh::TriMesh;

use super::*;
use crate::{Colormap, WHITE};

const RED: [u8; 3] = [200, 0, 0];
const BLUE: [u8; 3] = [0, 0, 200];

/// Squares [x0, x0 + 10]² at heights z (counter-clockwise from above: normals +z), each
/// split along its diagonal into a lower-right and an upper-left triangle.
fn squares(at: &[(f64, f64)]) -> TriMesh {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for &(x0, z) in at {
        let b = vertices.len() as u32;
        for (x, y) in [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)] {
            vertices.push(Point3::new(x0 + x, y, z));
        }
        triangles.push([b, b + 1, b + 2]);
        triangles.push([b, b + 2, b + 3]);
    }
    TriMesh::new(vertices, triangles, 1).unwrap()
}

fn from_above(width: usize) -> MeshView {
    MeshView {
        width,
        height: width,
        margin: 5,
        view: View { direction: [0.0, 0.0, -1.0], up: [0.0, 1.0, 0.0] },
        background: WHITE,
    }
}

#[test]
fn flat_mesh_seen_from_above_shows_its_triangle_colours_where_they_are() {
    let mesh = squares(&[(0.0, 0.0)]);
    let img = render_mesh(&mesh, &[RED, BLUE], &from_above(110)).unwrap();
    // 10 mm over 100 pixels: x = 5 + 10·u, y = 105 − 10·v.
    assert_eq!(img.pixel(80, 80), RED, "(7.55, 2.45) is in the lower-right triangle");
    assert_eq!(img.pixel(30, 30), BLUE, "(2.55, 7.45) is in the upper-left triangle");
    assert_eq!(img.pixel(6, 103), RED, "(0.15, 0.15) lower-left corner region");
    assert_eq!((img.pixel(2, 2), img.pixel(107, 50), img.pixel(50, 106)), (WHITE, WHITE, WHITE));
    // Exactly the 100 × 100 pixels with centres inside the square are covered.
    let covered = img.pixels.chunks(3).filter(|p| *p != WHITE).count();
    assert_eq!(covered, 100 * 100);
}

#[test]
fn strain_colours_of_a_flat_mesh_are_the_colour_map_at_the_values() {
    let mesh = squares(&[(0.0, 0.0)]);
    let scale = ColourScale::new(Colormap::Viridis, 0.0, 0.4).unwrap();
    let colours = triangle_colours(&[0.1, 0.4], &scale);
    let img = render_mesh(&mesh, &colours, &from_above(110)).unwrap();
    assert_eq!(img.pixel(80, 80), Colormap::Viridis.colour(0.25));
    assert_eq!(img.pixel(30, 30), Colormap::Viridis.colour(1.0));
}

#[test]
fn the_nearest_surface_wins_whatever_the_triangle_order() {
    // Square B (x 5..15, z = 2) listed before square A (x 0..10, z = 0); they overlap on x 5..10.
    let mesh = squares(&[(5.0, 2.0), (0.0, 0.0)]);
    let colours = [BLUE, BLUE, RED, RED];
    let img = render_mesh(&mesh, &colours, &from_above(160)).unwrap();
    // 15 mm wide over 150 pixels: x = 5 + 10·u, y = 105 + 25 − 10·v (10 mm tall, centred).
    let (y_mid, x_overlap, x_only_a) = (80, 80, 30);
    assert_eq!(img.pixel(x_overlap, y_mid), BLUE, "seen from above, z = 2 is in front");
    assert_eq!(img.pixel(x_only_a, y_mid), RED);
    let mut below = from_above(160);
    below.view = View { direction: [0.0, 0.0, 1.0], up: [0.0, 1.0, 0.0] };
    let img = render_mesh(&mesh, &colours, &below).unwrap();
    // Mirrored: screen right is −x now, so x = 155 − 10·u; u = 7.55 (overlap) at pixel 79.
    assert_eq!(img.pixel(79, y_mid), RED, "seen from below, z = 0 is in front");
}

#[test]
fn shading_follows_the_angle_between_normal_and_view() {
    // A square tilted by 60° about the x axis: |n · d| = cos 60° = 0.5.
    let (c, s) = (0.5f64, 0.75f64.sqrt());
    let vertices = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]
        .iter()
        .map(|&(x, y)| Point3::new(x, y * c, y * s))
        .collect();
    let mesh = TriMesh::new(vertices, vec![[0, 1, 2], [0, 2, 3]], 1).unwrap();
    let img = render_mesh(&mesh, &[[200, 40, 0]; 2], &from_above(110)).unwrap();
    let expected = [200.0, 40.0, 0.0].map(|v: f64| (v * (AMBIENT + (1.0 - AMBIENT) * 0.5)).round() as u8);
    assert_eq!(expected, [135, 27, 0]);
    assert_eq!(img.pixel(55, 55), expected);
}

#[test]
fn aortic_view_looks_against_the_mean_normal() {
    let mesh = squares(&[(0.0, 0.0)]);
    let v = View::from_aortic_side(&mesh);
    assert_eq!(v.direction, [0.0, 0.0, -1.0]);
    assert_eq!(v.up, [0.0, 1.0, 0.0]);
}

#[test]
fn bad_views_and_colour_counts_are_errors() {
    let mesh = squares(&[(0.0, 0.0)]);
    assert!(render_mesh(&mesh, &[RED], &from_above(110)).is_err());
    let mut look = from_above(110);
    look.view.up = [0.0, 0.0, 3.0];
    assert!(matches!(render_mesh(&mesh, &[RED; 2], &look), Err(FigureError::Parameter { name: "view up", .. })));
    look.view.direction = [f64::NAN, 0.0, 0.0];
    assert!(render_mesh(&mesh, &[RED; 2], &look).is_err());
    let mut broken = squares(&[(0.0, 0.0)]);
    broken.triangles[1][2] = 9;
    assert!(matches!(
        render_mesh(&broken, &[RED; 2], &from_above(110)),
        Err(FigureError::Parameter { name: "mesh triangles", .. })
    ));
    let mut small = from_above(110);
    small.margin = 60;
    assert!(render_mesh(&mesh, &[RED; 2], &small).is_err());
}
