use nalgebra::{Matrix3, Point3, Vector3};

use super::{oblique_grid, smooth_field, test_affine};
use crate::{read_affine, read_mat, read_warp, write_itk, write_mat, write_warp, Affine, DisplacementField};

fn temp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn mat_round_trip_is_exact_and_reading_tolerates_spacing() {
    let dir = temp();
    let p = dir.path().join("a.mat");
    let a = test_affine();
    write_mat(&p, &a).unwrap();
    assert_eq!(read_mat(&p).unwrap(), a);
    assert_eq!(read_affine(&p).unwrap(), a);
    let q = dir.path().join("spaced.mat");
    std::fs::write(&q, "\n  1\t0 0   2.5\r\n0 1 0 -3\n\n0 0 1 4e-1 \n0 0 0 1\n\n").unwrap();
    let b = read_mat(&q).unwrap();
    assert_eq!(b.translation(), Vector3::new(2.5, -3.0, 0.4));
    assert_eq!(b.linear(), Matrix3::identity());
}

#[test]
fn mat_errors_name_the_file_and_the_line() {
    let dir = temp();
    let cases = [
        ("1 0 0 0\n0 1 0 0\n0 0 x 0\n0 0 0 1\n", "line 3: \"x\""),
        ("1 0 0 0\n0 1 0 0\n0 0 1\n0 0 0 1\n", "line 3: 3 numbers"),
        ("1 0 0 0\n0 1 0 0\n0 0 1 0\n", "3 matrix rows"),
        ("1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 1 1\n", "line 4: last row"),
        ("1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n5 5 5 5\n", "line 5: text after"),
    ];
    for (n, (text, expect)) in cases.iter().enumerate() {
        let p = dir.path().join(format!("bad{n}.mat"));
        std::fs::write(&p, text).unwrap();
        let e = read_mat(&p).unwrap_err().to_string();
        assert!(e.contains(expect) && e.contains(&format!("bad{n}.mat")), "{e}");
    }
    assert!(read_mat(dir.path().join("missing.mat")).unwrap_err().to_string().contains("missing.mat"));
}

#[test]
fn itk_file_with_a_centre_converts_to_the_hand_computed_ras_matrix() {
    // LPS: p ↦ L (p − c) + c + t, L = 90° about x, t = (1, 2, 3), c = (0, 5, 0).
    // Offset t + c − L c = (1, 7, −2); RAS: A = F L F = [[1,0,0],[0,0,1],[0,−1,0]], b = (−1, −7, −2).
    let dir = temp();
    let p = dir.path().join("t.txt");
    std::fs::write(
        &p,
        "#Insight Transform File V1.0\n#Transform 0\nTransform: AffineTransform_double_3_3\n\
         Parameters: 1 0 0 0 0 -1 0 1 0 1 2 3\nFixedParameters: 0 5 0\n",
    )
    .unwrap();
    let a = read_affine(&p).unwrap();
    let expect = Affine::from_parts(
        &Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0),
        &Vector3::new(-1.0, -7.0, -2.0),
    );
    assert!((a.matrix - expect.matrix).abs().max() < 1e-15, "{}", a.matrix);
    // Point check by hand: RAS (1, 1, 1) = LPS (−1, −1, 1) ↦ LPS (0, 6, −3) = RAS (0, −6, −3).
    assert_eq!(a.apply(&Point3::new(1.0, 1.0, 1.0)), Point3::new(0.0, -6.0, -3.0));
}

#[test]
fn itk_round_trip_and_errors() {
    let dir = temp();
    let p = dir.path().join("a.txt");
    let a = test_affine();
    write_itk(&p, &a).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.starts_with("#Insight Transform File V1.0\n") && text.contains("AffineTransform_double_3_3"));
    let back = read_affine(&p).unwrap();
    assert!((back.matrix - a.matrix).abs().max() < 1e-15);
    // A RAS translation (1, 2, 3) is the LPS translation (−1, −2, 3).
    let t = Affine::from_parts(&Matrix3::identity(), &Vector3::new(1.0, 2.0, 3.0));
    write_itk(&p, &t).unwrap();
    assert!(std::fs::read_to_string(&p).unwrap().contains("Parameters: 1 0 0 0 1 0 0 0 1 -1 -2 3\n"));
    let bad = [
        ("Transform: Euler3DTransform_double_3_3\nParameters: 0 0 0 0 0 0\n", "line 2: transform type Euler3D"),
        ("Transform: AffineTransform_double_3_3\nParameters: 1 0 0 0 1 0 0 0 1 0 0\n", "line 3: 11 parameters"),
        (
            "Transform: AffineTransform_double_3_3\nParameters: 1 0 0 0 1 0 0 0 1 0 0 0\nTransform: AffineTransform_double_3_3\n",
            "line 4: a second transform",
        ),
    ];
    for (n, (body, expect)) in bad.iter().enumerate() {
        let q = dir.path().join(format!("bad{n}.txt"));
        std::fs::write(&q, format!("#Insight Transform File V1.0\n{body}")).unwrap();
        let e = read_affine(&q).unwrap_err().to_string();
        assert!(e.contains(expect) && e.contains(&format!("bad{n}.txt")), "{e}");
    }
}

#[test]
fn warps_are_stored_as_lps_and_round_trip() {
    let dir = temp();
    let g = oblique_grid([9, 8, 7]);
    let field = smooth_field(&g, 2.0);
    let p = dir.path().join("w.nii.gz");
    write_warp(&p, &field).unwrap();
    let back = read_warp(&p).unwrap();
    assert!(back.geometry().same_grid(&g, 1e-4));
    let worst = back.data().iter().zip(field.data()).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
    assert!(worst < 1e-6, "float32 storage: {worst}");
    // Raw components are LPS: a RAS displacement (1, 2, 3) is stored as (−1, −2, 3).
    let constant = DisplacementField::from_fn(g.clone(), |_| Vector3::new(1.0, 2.0, 3.0));
    write_warp(&p, &constant).unwrap();
    let raw = vt_volume::read_vector3(&p).unwrap();
    assert!(raw.data().iter().all(|v| *v == [-1.0, -2.0, 3.0]));
}
