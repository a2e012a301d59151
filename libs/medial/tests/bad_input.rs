//! Bad input gets a typed error that says what is wrong.

use nalgebra::Point3;
use vt_medial::{extract_medial_surface, import_medial_surface, MedialError, MedialParams};
use vt_mesh::TriMesh;
use vt_volume::{Geometry, LabelVolume, Volume};

fn grid() -> Geometry {
    Geometry::new([40, 40, 40], [0.6, 0.6, 0.6], [-12.0, -12.0, -12.0]).unwrap()
}

/// A thin cylindrical band of radius 8 mm (a plausible "leaflet" ring) in label 1.
fn band() -> LabelVolume {
    let g = grid();
    let data = (0..g.len())
        .map(|i| {
            let [x, y, z] = g.ijk(i);
            let p = g.voxel_to_world(&Point3::new(x as f64, y as f64, z as f64));
            let r = p.x.hypot(p.y);
            u16::from((r - 8.0).abs() <= 0.6 && p.z.abs() < 4.0 && p.y > 0.0)
        })
        .collect();
    Volume::from_vec(g, data).unwrap()
}

fn extract(seg: &LabelVolume, labels: &[u16]) -> Result<vt_medial::MedialSurface, MedialError> {
    extract_medial_surface(seg, labels, 1.2, &MedialParams::default(), &vt_observe::Silent)
}

#[test]
fn an_empty_segmentation_is_an_error() {
    let seg = Volume::filled(grid(), 0u16);
    let err = extract(&seg, &[1, 2, 3]).unwrap_err();
    assert!(matches!(err, MedialError::NoLeafletVoxels { .. }), "{err}");
    assert!(err.to_string().contains("no voxel of any leaflet label"));
}

#[test]
fn an_empty_label_is_named() {
    let err = extract(&band(), &[1, 4]).unwrap_err();
    assert!(matches!(err, MedialError::EmptyLabel { label: 4 }), "{err}");
}

#[test]
fn a_compact_blob_is_not_leaflet_like() {
    let g = grid();
    let data = (0..g.len())
        .map(|i| {
            let [x, y, z] = g.ijk(i);
            let p = g.voxel_to_world(&Point3::new(x as f64, y as f64, z as f64));
            let ball = (p - Point3::new(7.0, 0.0, 0.0)).norm() < 3.0;
            let ring = { (p.x.hypot(p.y) - 8.0).abs() <= 0.6 && p.z.abs() < 4.0 && p.y < -2.0 };
            if ball {
                2
            } else {
                u16::from(ring)
            }
        })
        .collect();
    let seg = Volume::from_vec(g, data).unwrap();
    let err = extract(&seg, &[1, 2]).unwrap_err();
    assert!(matches!(err, MedialError::NotLeafletLike { label: 2, .. }), "{err}");
    assert!(err.to_string().contains("blob"), "{err}");
}

#[test]
fn bad_parameters_are_named() {
    let params = MedialParams { edge_mm: 0.0, ..MedialParams::default() };
    let err = extract_medial_surface(&band(), &[1], 1.2, &params, &vt_observe::Silent).unwrap_err();
    assert!(err.to_string().contains("edge_mm"), "{err}");
    let err =
        extract_medial_surface(&band(), &[1], f64::NAN, &MedialParams::default(), &vt_observe::Silent).unwrap_err();
    assert!(err.to_string().contains("thickness_mm"), "{err}");
}

#[test]
fn a_band_gives_a_half_cylinder_midway_through_it() {
    // A band has no lean to tell the aortic side: the axis is given.
    let axis = vt_medial::ValveAxis::new(Point3::origin(), nalgebra::Vector3::z()).unwrap();
    let params = MedialParams { axis: Some(axis), ..MedialParams::default() };
    let m = extract_medial_surface(&band(), &[1], 1.2, &params, &vt_observe::Silent).unwrap();
    let mut worst: f64 = 0.0;
    for p in &m.mesh.vertices {
        worst = worst.max((p.x.hypot(p.y) - 8.0).abs());
    }
    assert!(worst < 0.2, "{worst}"); // a third of a voxel: the label is jagged
                                     // Height extent: the band spans |z| < 4 (voxel centres to ±3.9); the mesh stops the
                                     // edge inset (0.43 t) inside the label's extent.
    let (lo, hi) = m.mesh.bounding_box().unwrap();
    assert!((hi.z - 3.9 + 0.516).abs() < 0.2 && (lo.z + 3.9 - 0.516).abs() < 0.2, "{lo:?} {hi:?}");
    let stats = m.mesh.stats().unwrap();
    assert!(stats.min_angle_deg >= 20.0, "{stats:?}");
}

#[test]
fn a_non_manifold_import_is_rejected() {
    // Three triangles on one edge (a "book" of three pages).
    let vertices = vec![
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(0.0, 0.0, 1.0),
        Point3::new(1.0, 0.0, 0.5),
        Point3::new(-1.0, 0.0, 0.5),
        Point3::new(0.0, 1.0, 0.5),
    ];
    let mesh = TriMesh::new(vertices, vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]], 1).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("book.vtk");
    vt_mesh::write_mesh_auto(&path, &mesh).unwrap();
    let err =
        import_medial_surface(&path, &band(), &[1], 1.2, &MedialParams::default(), &vt_observe::Silent).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, MedialError::Import { .. }), "{text}");
    assert!(text.contains("non-manifold edge") && text.contains("book.vtk") && text.contains("3 triangles"), "{text}");
}

#[test]
fn a_missing_import_file_names_the_file() {
    let err = import_medial_surface(
        std::path::Path::new("/nonexistent/medial.stl"),
        &band(),
        &[1],
        1.2,
        &MedialParams::default(),
        &vt_observe::Silent,
    )
    .unwrap_err();
    assert!(err.to_string().contains("/nonexistent/medial.stl"), "{err}");
}
