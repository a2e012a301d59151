//! The first guess of a dynamic step where the boundary moves: the prescribed motion of the
//! fixed DOFs spread smoothly into the free ones.
//!
//! Without it, the first Newton iterate of a step in which the annulus moves strains the
//! first row of triangles alone (residuals of hundreds of N against the ~10 N of the 75 mmHg
//! load), and the line search and the contact step limiter cut the following iterations short.
//! Per component, the free values are the harmonic extension of the fixed ones: the graph
//! Laplacian of the mesh edges, fixed DOFs as Dirichlet values, factorised once per model.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::Llt;
use faer::sparse::{SparseColMat, Triplet};
use faer::Side;
use nalgebra::Vector3;

use crate::{FeError, ShellModel};

const NONE: u32 = u32::MAX;

/// A tiny diagonal keeps the Laplacian of a part without fixed vertices (a detached leaflet)
/// definite; such a part gets no extension.
const REGULARISATION: f64 = 1e-9;

pub(crate) struct MotionExtension {
    components: Vec<ComponentExtension>,
}

/// One coordinate: the unknown index of every vertex whose component is free, the edges
/// between a free and a fixed vertex, and the factor of the free vertices' Laplacian.
struct ComponentExtension {
    unknown: Vec<u32>,
    count: usize,
    boundary_edges: Vec<(usize, usize)>,
    factor: Option<Llt<usize, f64>>,
}

impl MotionExtension {
    pub fn new(model: &ShellModel, fixed: &[[bool; 3]]) -> Result<Self, FeError> {
        let mut edges: Vec<(usize, usize)> = model
            .faces
            .iter()
            .flat_map(|face| {
                let t: [usize; 3] = std::array::from_fn(|s| face.stencil[s].unwrap_or(0));
                [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])]
            })
            .flat_map(|(a, b)| [(a, b), (b, a)])
            .collect();
        edges.sort_unstable();
        edges.dedup();
        let components = (0..3).map(|c| ComponentExtension::new(&edges, fixed, c)).collect::<Result<_, _>>()?;
        Ok(MotionExtension { components })
    }

    /// The free-vertex displacements (all vertices; fixed ones zero) that extend the fixed
    /// vertices' displacements `boundary` harmonically.
    pub fn extend(&self, boundary: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        let mut out = vec![Vector3::zeros(); boundary.len()];
        for (c, component) in self.components.iter().enumerate() {
            let Some(factor) = &component.factor else { continue };
            let mut rhs = vec![0.0; component.count];
            for &(free, fixed) in &component.boundary_edges {
                rhs[component.unknown[free] as usize] += boundary[fixed][c];
            }
            let mut x = faer::MatMut::from_column_major_slice_mut(&mut rhs, component.count, 1);
            factor.solve_in_place(x.as_mut());
            for (v, &u) in component.unknown.iter().enumerate() {
                if u != NONE {
                    out[v][c] = rhs[u as usize];
                }
            }
        }
        out
    }
}

impl ComponentExtension {
    fn new(edges: &[(usize, usize)], fixed: &[[bool; 3]], c: usize) -> Result<Self, FeError> {
        let mut unknown = vec![NONE; fixed.len()];
        let mut count = 0usize;
        for (v, f) in fixed.iter().enumerate() {
            if !f[c] {
                unknown[v] = count as u32;
                count += 1;
            }
        }
        let mut triplets = Vec::new();
        let mut diagonal = vec![REGULARISATION; count];
        let mut boundary_edges = Vec::new();
        for &(a, b) in edges {
            if unknown[a] == NONE {
                continue;
            }
            diagonal[unknown[a] as usize] += 1.0;
            match unknown[b] {
                NONE => boundary_edges.push((a, b)),
                ub => triplets.push(Triplet::new(unknown[a] as usize, ub as usize, -1.0)),
            }
        }
        let any_fixed = !boundary_edges.is_empty();
        triplets.extend(diagonal.iter().enumerate().map(|(i, &d)| Triplet::new(i, i, d)));
        let factor = match (count, any_fixed) {
            (0, _) | (_, false) => None,
            _ => {
                let laplacian = SparseColMat::<usize, f64>::try_new_from_triplets(count, count, &triplets)
                    .map_err(|e| FeError::LinearSolve(format!("motion extension Laplacian: {e:?}")))?;
                Some(
                    laplacian
                        .sp_cholesky(Side::Lower)
                        .map_err(|e| FeError::LinearSolve(format!("motion extension factor: {e:?}")))?,
                )
            }
        };
        Ok(ComponentExtension { unknown, count, boundary_edges, factor })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_meshes::rectangle;
    use crate::ShellSettings;

    /// Constants are harmonic: when every fixed vertex moves by the same vector, so does every
    /// free vertex (a rigid translation of the annulus carries the leaflets along); fixed
    /// vertices get nothing (their motion is prescribed separately).
    #[test]
    fn a_translation_of_the_fixed_vertices_carries_every_free_vertex() {
        let mesh = rectangle(8, 5, 8.0, 5.0, 0.2, true);
        let model = ShellModel::new(&mesh, ShellSettings::default()).unwrap();
        let fixed: Vec<[bool; 3]> = model.reference_positions().iter().map(|p| [p.x < 1e-9; 3]).collect();
        let extension = MotionExtension::new(&model, &fixed).unwrap();
        let shift = Vector3::new(0.1, -0.2, 0.3);
        let boundary: Vec<Vector3<f64>> =
            fixed.iter().map(|f| if f[0] { shift } else { Vector3::new(9.0, 9.0, 9.0) }).collect();
        let spread = extension.extend(&boundary);
        for (v, f) in fixed.iter().enumerate() {
            let expected = if f[0] { Vector3::zeros() } else { shift };
            assert!((spread[v] - expected).norm() < 1e-6, "vertex {v}: {:?}", spread[v]);
        }
    }

    /// Without any fixed vertex there is nothing to extend: the guess is left to coasting.
    #[test]
    fn a_part_without_fixed_vertices_gets_no_extension() {
        let mesh = rectangle(4, 3, 4.0, 3.0, 0.0, false);
        let model = ShellModel::new(&mesh, ShellSettings::default()).unwrap();
        let fixed = vec![[false; 3]; model.vertex_count()];
        let extension = MotionExtension::new(&model, &fixed).unwrap();
        let spread = extension.extend(&vec![Vector3::new(1.0, 1.0, 1.0); model.vertex_count()]);
        assert!(spread.iter().all(|d| *d == Vector3::zeros()));
    }
}
