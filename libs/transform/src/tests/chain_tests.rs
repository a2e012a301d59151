use nalgebra::{Point3, Vector3};
use vt_mesh::TriMesh;

use super::{oblique_grid, smooth_field, smooth_u, test_affine};
use crate::{move_mesh, Affine, Chain, DisplacementField, Outside, Transform};

#[test]
fn chain_applies_in_listed_order_like_greedy_r() {
    let g = oblique_grid([20, 18, 16]);
    let u = smooth_field(&g, 2.0);
    let a = test_affine();
    // -r warp affine: ψ(x) = A(x + u(x)).
    let chain = Chain::new(vec![Transform::field(u.clone()), Transform::Affine(a.clone())]).unwrap();
    let x = g.voxel_to_world(&Point3::new(9.0, 8.0, 7.0));
    let expect = a.apply(&(x + smooth_u(&x, 2.0)));
    assert!((chain.apply(&x) - expect).norm() < 1e-12);
    // The other order differs by millimetres: the order matters and is honoured.
    let reversed = Chain::new(vec![Transform::Affine(a.clone()), Transform::field(u.clone())]).unwrap();
    let ax = a.apply(&x);
    assert!((reversed.apply(&x) - u.apply(&ax)).norm() < 1e-12);
    assert!((reversed.apply(&x) - expect).norm() > 0.1);
}

#[test]
fn inverse_affine_undoes_affine_and_to_field_matches_apply() {
    let g = oblique_grid([12, 10, 9]);
    let a = test_affine();
    let back = Chain::new(vec![Transform::Affine(a.clone()), Transform::InverseAffine(a.clone())]).unwrap();
    let p = Point3::new(3.0, -4.0, 12.5);
    assert!((back.apply(&p) - p).norm() < 1e-12);
    let u = smooth_field(&g, 1.5);
    let chain = Chain::new(vec![Transform::field(u), Transform::Affine(a)]).unwrap();
    let field = chain.to_field(&g);
    for n in [0, 17, 333, g.len() - 1] {
        let x = g.index_to_world(n);
        assert!((field.apply(&x) - chain.apply(&x)).norm() < 1e-12);
    }
    assert_eq!(Chain::identity().apply(&p), p);
    let singular = Affine::from_parts(&nalgebra::Matrix3::zeros(), &Vector3::zeros());
    assert!(Chain::new(vec![Transform::InverseAffine(singular)]).is_err());
}

#[test]
fn outside_rule_of_a_chain_selects_clamp_or_zero() {
    let g = nalgebra::Matrix3::identity();
    let grid = vt_volume::Geometry::with_direction([4, 4, 4], [1.0; 3], [0.0; 3], g).unwrap();
    let shift = DisplacementField::from_fn(grid, |_| Vector3::new(1.0, 2.0, 3.0));
    assert_eq!(shift.max_norm(), 14f64.sqrt());
    let far = Point3::new(50.0, 1.0, 1.0);
    let clamp = Chain::new(vec![Transform::field(shift.clone())]).unwrap();
    assert_eq!(clamp.apply(&far), Point3::new(51.0, 3.0, 4.0));
    let zero = clamp.with_outside(Outside::Zero);
    assert_eq!(zero.apply(&far), far);
}

#[test]
fn meshes_move_through_the_chain_and_back_through_its_inverse() {
    let g = oblique_grid([30, 30, 30]);
    let u = smooth_field(&g, 2.0);
    let a = test_affine();
    let chain = Chain::new(vec![Transform::field(u), Transform::Affine(a)]).unwrap();
    let vertices = vec![Point3::new(0.0, 0.0, 0.0), Point3::new(3.0, 1.0, -2.0), Point3::new(-2.0, 4.0, 1.0)];
    let mesh = TriMesh::new(vertices.clone(), vec![[0, 1, 2]], 2).unwrap();
    let moved = move_mesh(&mesh, &chain);
    assert_eq!(moved.triangles, mesh.triangles);
    assert_eq!(moved.leaflet, vec![2]);
    for (p, q) in vertices.iter().zip(&moved.vertices) {
        assert!((chain.apply(p) - q).norm() < 1e-12);
    }
    // Moving → fixed: [A⁻¹, u⁻¹] brings the moved vertices home.
    let inverse = chain.inverse(&crate::InverseOptions::default()).unwrap();
    assert!(matches!(inverse.transforms()[0], Transform::InverseAffine(_)));
    let home = move_mesh(&moved, &inverse);
    // The inverse field is exact at its voxel centres; between them trilinear interpolation
    // of the curved field errs by ≈ h²/8 · |u''| = 1.3²/8 · 2 · 0.157² ≈ 0.01 mm.
    for (p, q) in vertices.iter().zip(&home.vertices) {
        assert!((p - q).norm() < 0.03, "{p} → {q}");
    }
}
