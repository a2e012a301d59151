//! Moving points and meshes through chains (DESIGN §3, GREEDY_NOTES §1.8).
//!
//! A registration of moving M to fixed F gives ψ: F → M (the chain that reslices M
//! into F's grid). Hence:
//! - fixed-space points → moving space: apply ψ itself ([`move_points`] with that chain);
//! - moving-space points → fixed space: apply ψ⁻¹ = [`Chain::inverse`]
//!   (`[InverseAffine(A), field(u⁻¹)]`, Greedy `-rs in out -r affine.mat,-1 inverse_warp`).

use nalgebra::Point3;
use rayon::prelude::*;
use vt_mesh::TriMesh;

use crate::chain::Chain;

/// Each point mapped through the chain (in parallel; order kept).
pub fn move_points(points: &[Point3<f64>], chain: &Chain) -> Vec<Point3<f64>> {
    points.par_iter().map(|p| chain.apply(p)).collect()
}

/// The mesh with every vertex mapped through the chain; triangles, leaflet ids,
/// boundary tags and data arrays are kept (same vertex order).
pub fn move_mesh(mesh: &TriMesh, chain: &Chain) -> TriMesh {
    let mut out = mesh.clone();
    out.vertices = move_points(&mesh.vertices, chain);
    out
}
