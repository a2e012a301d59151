//! Steps 2 and 3: the open mid-surface mesh, and where its annulus goes in the closed frame.

use std::path::Path;

use nalgebra::{Point3, Vector3};
use vt_medial::{MedialSurface, ValveAxis};
use vt_mesh::{BoundaryTag, TriMesh};
use vt_observe::Observer;
use vt_volume::LabelVolume;

use crate::{MedialSettings, PipelineError, Registration};

/// Step 2: the tagged open mid-surface, extracted from the open segmentation, or
/// imported from `surface` (a medial surface made elsewhere) when given.
pub fn medial_surface(
    open_segmentation: &LabelVolume,
    labels: &[u16],
    thickness_mm: f64,
    surface: Option<&Path>,
    settings: &MedialSettings,
    observer: &dyn Observer,
) -> Result<MedialSurface, PipelineError> {
    let params = settings.to_medial_params();
    Ok(match surface {
        Some(path) => {
            vt_medial::import_medial_surface(path, open_segmentation, labels, thickness_mm, &params, observer)?
        }
        None => vt_medial::extract_medial_surface(open_segmentation, labels, thickness_mm, &params, observer)?,
    })
}

/// Step 3: the displacement of every vertex at the end of the ramp: the attached
/// vertices moved open → closed through ψ_direct⁻¹ (points move with the inverse of the
/// pull-back, DESIGN §1 step 9), zero for the others (they are free in the FE).
pub fn annulus_targets(mesh: &TriMesh, direct: &Registration) -> Result<Vec<Vector3<f64>>, PipelineError> {
    let chain = direct.push_forward_chain()?;
    Ok(mesh
        .vertices
        .iter()
        .zip(&mesh.boundary)
        .map(|(p, &tag)| if tag == BoundaryTag::Attached { chain.apply(p) - p } else { Vector3::zeros() })
        .collect())
}

/// The annulus targets smoothed along the hinge: `iterations` Jacobi steps replacing each
/// attached vertex's displacement by ½ (its own + the mean of its attached neighbours along
/// the boundary). Registration noise at the voxel scale makes neighbouring attached
/// vertices disagree by a large fraction of their spacing (mean 30 %, up to 80 % of the
/// edge on the small phantoms), a hinge strain the FE closure cannot absorb; a few steps
/// remove that noise and keep the smooth annulus motion. Other vertices are unchanged.
pub fn smooth_along_annulus(
    mesh: &TriMesh,
    targets: &[Vector3<f64>],
    iterations: usize,
) -> Result<Vec<Vector3<f64>>, PipelineError> {
    let attached: Vec<bool> = mesh.boundary.iter().map(|&b| b == BoundaryTag::Attached).collect();
    let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); mesh.vertices.len()];
    for [a, b] in mesh.boundary_edges().map_err(PipelineError::mesh("annulus motion"))? {
        let (a, b) = (a as usize, b as usize);
        if attached[a] && attached[b] {
            neighbours[a].push(b);
            neighbours[b].push(a);
        }
    }
    let mut current = targets.to_vec();
    for _ in 0..iterations {
        let previous = current.clone();
        for (v, list) in neighbours.iter().enumerate() {
            if !list.is_empty() {
                let mean = list.iter().map(|&n| previous[n]).sum::<Vector3<f64>>() / list.len() as f64;
                current[v] = 0.5 * (previous[v] + mean);
            }
        }
    }
    Ok(current)
}

/// Circumferential direction about the valve axis at each triangle's centroid of
/// `vertices` (the e1 of the strain frames, DESIGN §3).
pub fn circumferential_directions(mesh: &TriMesh, vertices: &[Point3<f64>], axis: &ValveAxis) -> Vec<Vector3<f64>> {
    let d = axis.direction.into_inner();
    mesh.triangles
        .iter()
        .map(|t| {
            let c = Point3::from(
                (vertices[t[0] as usize].coords + vertices[t[1] as usize].coords + vertices[t[2] as usize].coords)
                    / 3.0,
            );
            d.cross(&(c - axis.centre))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A strip of triangles whose bottom row is attached: vertices 2k (bottom), 2k + 1 (top).
    fn strip(n: usize) -> TriMesh {
        let mut vertices = Vec::new();
        let mut triangles = Vec::new();
        for k in 0..n {
            vertices.push(Point3::new(k as f64, 0.0, 0.0));
            vertices.push(Point3::new(k as f64, 1.0, 0.0));
            if k > 0 {
                let (p, q) = (2 * k as u32 - 2, 2 * k as u32);
                triangles.push([p, q, p + 1]);
                triangles.push([q, q + 1, p + 1]);
            }
        }
        let mut mesh = TriMesh::new(vertices, triangles, 1).unwrap();
        for v in (0..2 * n).step_by(2) {
            mesh.boundary[v] = BoundaryTag::Attached;
        }
        mesh
    }

    #[test]
    fn smoothing_keeps_a_uniform_motion_and_damps_a_zigzag() {
        let mesh = strip(9);
        let uniform = vec![Vector3::new(0.3, -0.2, 1.0); mesh.vertices.len()];
        let out = smooth_along_annulus(&mesh, &uniform, 10).unwrap();
        assert!(out.iter().zip(&uniform).all(|(a, b)| (a - b).norm() < 1e-15));
        let zigzag: Vec<Vector3<f64>> = (0..mesh.vertices.len())
            .map(|v| if v % 2 == 0 { Vector3::z() * if (v / 2) % 2 == 0 { 1.0 } else { -1.0 } } else { Vector3::x() })
            .collect();
        let out = smooth_along_annulus(&mesh, &zigzag, 10).unwrap();
        // Interior attached vertices: the alternating mode decays by ½(1 − 1) = 0 per step
        // away from the ends; everything attached ends well below the input amplitude.
        for v in (2..16).step_by(2) {
            assert!(out[v].norm() < 0.3, "vertex {v}: {}", out[v]);
        }
        // Vertices that are not attached keep their targets.
        for v in (1..18).step_by(2) {
            assert_eq!(out[v], Vector3::x());
        }
    }
}
