use std::path::Path;

use nalgebra::Point3;

use super::*;
use crate::{BoundaryTag, DataArray, TriMesh};

pub(super) fn sample_mesh() -> TriMesh {
    let vertices = vec![
        Point3::new(0.1, 0.2, 0.3),
        Point3::new(1.0 / 3.0, -2.0e-300, 7.0e20),
        Point3::new(-0.0, 5.5, std::f64::consts::PI),
        Point3::new(1.0, 1.0, -1.0e-7),
        Point3::new(123456.789, -0.000123, 2.0),
    ];
    let triangles = vec![[0, 1, 2], [0, 2, 3], [3, 2, 4]];
    let mut m = TriMesh::new(vertices, triangles, 1).unwrap();
    m.leaflet = vec![1, 2, 3];
    m.boundary = vec![
        BoundaryTag::Interior,
        BoundaryTag::Attached,
        BoundaryTag::FreeEdge,
        BoundaryTag::Attached,
        BoundaryTag::Interior,
    ];
    m.set_point_array(DataArray::new("uv", 2, (0..10).map(|i| i as f64 * 0.1).collect())).unwrap();
    m.set_point_array(DataArray::new("thickness mm", 1, vec![0.5, 0.25, 1.0 / 7.0, 2.0, 1e-12])).unwrap();
    m.set_cell_array(DataArray::new("strain", 9, (0..27).map(|i| (i as f64).sqrt() - 2.0).collect())).unwrap();
    m
}

fn bits(m: &TriMesh) -> Vec<u64> {
    m.vertices.iter().flat_map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]).collect()
}

#[test]
fn write_then_read_is_the_identity_in_every_format() {
    let dir = tempfile::tempdir().unwrap();
    let m = sample_mesh();
    for (name, format) in [
        ("a.vtk", MeshFormat::VtkAscii),
        ("b.vtk", MeshFormat::VtkBinary),
        ("c.vtp", MeshFormat::VtpAscii),
        ("d.vtp", MeshFormat::VtpBinary),
        ("e.vtk", MeshFormat::VtkGridAscii),
        ("f.vtk", MeshFormat::VtkGridBinary),
    ] {
        let path = dir.path().join(name);
        write_mesh(&path, &m, format).unwrap();
        let back = read_mesh(&path).unwrap();
        assert_eq!(back, m, "{format:?}");
        assert_eq!(bits(&back), bits(&m), "{format:?}: vertex bits differ");
        for (a, b) in back.cell_data[0].values.iter().zip(&m.cell_data[0].values) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }
    // Only the written file is left (the temporary was renamed).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 6);
}

#[test]
fn nan_in_a_data_array_survives_and_auto_format_follows_the_extension() {
    let dir = tempfile::tempdir().unwrap();
    let mut m = sample_mesh();
    m.set_cell_array(DataArray::new("maybe", 1, vec![f64::NAN, 1.0, f64::INFINITY])).unwrap();
    for name in ["m.vtk", "m.vtp"] {
        let path = dir.path().join(name);
        write_mesh_auto(&path, &m).unwrap();
        let back = read_mesh(&path).unwrap();
        let a = back.cell_array("maybe").unwrap();
        assert!(a.values[0].is_nan() && a.values[1] == 1.0 && a.values[2] == f64::INFINITY);
        assert_eq!(bits(&back), bits(&m));
    }
    let head = std::fs::read(dir.path().join("m.vtk")).unwrap();
    assert!(head.windows(6).any(|w| w == b"BINARY"));
    let err = write_mesh_auto(dir.path().join("m.ply"), &m).unwrap_err().to_string();
    assert!(err.contains("m.ply") && err.contains(".vtk or .vtp"), "{err}");
}

const PLY_HEADER: &str = "element vertex 4
property float x
property float y
property float z
property uchar boundary
property double temperature
element face 2
property list uchar int vertex_indices
property ushort leaflet
end_header
";

#[test]
fn hand_written_ply_ascii() {
    let text = format!(
        "ply\nformat ascii 1.0\ncomment made by hand\n{PLY_HEADER}0 0 0 1 36.6\n1 0 0 1 37\n1 1 0 2 38\n0 1 0 0 39.5\n4 0 1 2 3 2\n3 0 1 3 3\n"
    );
    let m = ply::parse(text.as_bytes(), Path::new("t.ply")).unwrap();
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 1, 3]]);
    assert_eq!(m.leaflet, vec![2, 2, 3]);
    assert_eq!(
        m.boundary,
        vec![BoundaryTag::Attached, BoundaryTag::Attached, BoundaryTag::FreeEdge, BoundaryTag::Interior]
    );
    assert_eq!(m.point_array("temperature").unwrap().values, vec![36.6, 37.0, 38.0, 39.5]);
}

pub(super) fn binary_ply(big: bool) -> Vec<u8> {
    let fmt = if big { "binary_big_endian" } else { "binary_little_endian" };
    let mut b = format!("ply\nformat {fmt} 1.0\n{PLY_HEADER}").into_bytes();
    let f32b = |x: f32| if big { x.to_be_bytes() } else { x.to_le_bytes() };
    let f64b = |x: f64| if big { x.to_be_bytes() } else { x.to_le_bytes() };
    let i32b = |x: i32| if big { x.to_be_bytes() } else { x.to_le_bytes() };
    let u16b = |x: u16| if big { x.to_be_bytes() } else { x.to_le_bytes() };
    for (i, v) in [[0f32, 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.25]].iter().enumerate() {
        v.iter().for_each(|&x| b.extend_from_slice(&f32b(x)));
        b.push((i % 3) as u8);
        b.extend_from_slice(&f64b(i as f64 + 0.5));
    }
    b.push(4);
    [0, 1, 2, 3].iter().for_each(|&i| b.extend_from_slice(&i32b(i)));
    b.extend_from_slice(&u16b(7));
    b.push(3);
    [3, 2, 1].iter().for_each(|&i| b.extend_from_slice(&i32b(i)));
    b.extend_from_slice(&u16b(8));
    b
}

#[test]
fn hand_made_ply_binary_both_byte_orders() {
    for big in [false, true] {
        let m = ply::parse(&binary_ply(big), Path::new("t.ply")).unwrap();
        assert_eq!(m.vertices[3], Point3::new(0.0, 1.0, 0.25));
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [3, 2, 1]]);
        assert_eq!(m.leaflet, vec![7, 7, 8]);
        assert_eq!(m.boundary[2], BoundaryTag::FreeEdge);
        assert_eq!(m.point_array("temperature").unwrap().values, vec![0.5, 1.5, 2.5, 3.5]);
    }
}

#[test]
fn ply_errors() {
    let path = Path::new("t.ply");
    let mut truncated = binary_ply(false);
    truncated.truncate(truncated.len() - 3);
    let e = ply::parse(&truncated, path).unwrap_err().to_string();
    assert!(e.contains("t.ply") && e.contains("truncated"), "{e}");
    let huge =
        format!("ply\nformat binary_little_endian 1.0\n{}", PLY_HEADER.replace("vertex 4", "vertex 4000000000000"));
    let e = ply::parse(huge.as_bytes(), path).unwrap_err().to_string();
    assert!(e.contains("header promises"), "{e}");
    let e = ply::parse(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n", path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("x, y and z"), "{e}");
    let e = ply::parse(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quaternion x\nend_header\n", path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 4") && e.contains("quaternion"), "{e}");
    let e =
        ply::parse(b"ply\nformat ascii 1.0\nelement vertex 99999999999999999999999\n", path).unwrap_err().to_string();
    assert!(e.contains("is not a count"), "{e}");
}

#[test]
fn stl_ascii_and_binary_merge_identical_corners() {
    let ascii = "solid two
facet normal 0 0 1
 outer loop
  vertex 0 0 0
  vertex 1 0 0
  vertex 1 1 0
 endloop
endfacet
facet normal 0 0 1
 outer loop
  vertex 0 0 0
  vertex 1 1 0
  vertex 0 1 0
 endloop
endfacet
endsolid two
";
    let m = stl::parse(ascii.as_bytes(), Path::new("t.stl")).unwrap();
    assert_eq!((m.vertices.len(), m.triangles.len()), (4, 2));
    assert_eq!(m.total_area(), 1.0);
    assert!(m.is_consistently_oriented().unwrap());
    // A bare "solid" line (meshio, some CAD exporters) reads the same.
    let anonymous = ascii.replacen("solid two", "solid", 1).replacen("endsolid two", "endsolid", 1);
    let m = stl::parse(anonymous.as_bytes(), Path::new("t.stl")).unwrap();
    assert_eq!((m.vertices.len(), m.triangles.len(), m.total_area()), (4, 2, 1.0));
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&2u32.to_le_bytes());
    for tri in [[[0f32, 0., 0.], [2., 0., 0.], [0., 2., 0.]], [[2., 0., 0.], [2., 2., 0.], [0., 2., 0.]]] {
        [0f32, 0., 1.].iter().for_each(|x| b.extend_from_slice(&x.to_le_bytes()));
        tri.iter().flatten().for_each(|x| b.extend_from_slice(&x.to_le_bytes()));
        b.extend_from_slice(&[0, 0]);
    }
    let m = stl::parse(&b, Path::new("t.stl")).unwrap();
    assert_eq!((m.vertices.len(), m.triangles.len()), (4, 2));
    assert_eq!(m.total_area(), 4.0);
    b.truncate(b.len() - 10);
    assert!(stl::parse(&b, Path::new("t.stl")).unwrap_err().to_string().contains("t.stl"));
}

#[test]
fn obj_polygons_are_triangulated_and_objects_merged() {
    let text = "# two objects
o first
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vn 0 0 1
f 1//1 2//1 3//1 4//1
o second
v 5 0 0
v 6 0 0
v 5 1 0
f 5 6 7
l 5 6
";
    let m = obj::parse(text.as_bytes(), Path::new("t.obj")).unwrap();
    assert_eq!(m.vertices.len(), 7);
    assert_eq!(m.triangles.len(), 3);
    assert_eq!(m.total_area(), 1.5);
    assert_eq!(m.leaflet, vec![1, 1, 1]);
    let e = obj::parse(b"v 0 0 0\nv 1 0 0\nf 1 2 3\n", Path::new("t.obj")).unwrap_err().to_string();
    assert!(e.contains("t.obj"), "{e}");
}

#[test]
fn read_mesh_dispatches_by_extension_and_reports_missing_files() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("UPPER.VTK");
    std::fs::write(&path, super::tests_vtk::VTK_ASCII).unwrap();
    assert_eq!(read_mesh(&path).unwrap().triangles.len(), 3);
    let e = read_mesh(dir.path().join("x.off")).unwrap_err().to_string();
    assert!(e.contains("unknown mesh extension '.off'"), "{e}");
    assert!(matches!(read_mesh(dir.path().join("missing.vtk")), Err(crate::MeshError::Io { .. })));
}

/// Truncations and byte flips of valid files of every format: each read returns Ok or
/// a File error, never panics.
#[test]
fn damaged_files_give_errors_not_panics() {
    use rand::{Rng, SeedableRng};
    let m = sample_mesh();
    type Parse = fn(&[u8], &Path) -> Result<TriMesh, crate::MeshError>;
    let mut samples: Vec<(&str, Vec<u8>, Parse)> = vec![
        ("vtk", vtk_write::serialise(&m, false, false), vtk_read::parse),
        ("vtk", vtk_write::serialise(&m, true, false), vtk_read::parse),
        ("vtk", vtk_write::serialise(&m, true, true), vtk_read::parse),
        ("vtp", vtp_write::serialise(&m, false), vtp_read::parse),
        ("vtp", vtp_write::serialise(&m, true), vtp_read::parse),
        ("ply", binary_ply(false), ply::parse),
        ("obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3 4\nf 1/1/1 2/2/2 3/3/3\n".to_vec(), obj::parse),
    ];
    let mut stl = vec![0u8; 80];
    stl.extend_from_slice(&1u32.to_le_bytes());
    (0..12).for_each(|i| stl.extend_from_slice(&(i as f32).to_le_bytes()));
    stl.extend_from_slice(&[0, 0]);
    samples.push(("stl", stl, stl::parse));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for (ext, bytes, parse) in &samples {
        let path = Path::new("damaged").with_extension(ext);
        for cut in (0..bytes.len()).step_by((bytes.len() / 150).max(1)) {
            if let Err(e) = parse(&bytes[..cut], &path) {
                assert!(matches!(e, crate::MeshError::File { .. }), "{e:?}");
            }
        }
        for _ in 0..300 {
            let mut b = bytes.clone();
            for _ in 0..rng.gen_range(1..4) {
                let i = rng.gen_range(0..b.len());
                b[i] = rng.gen();
            }
            let _ = parse(&b, &path);
        }
    }
}
