//! Assembly of the face terms into the reduced (free-DOF) residual and a faer sparse
//! tangent, and its solution.
//!
//! Determinism: faces are evaluated in parallel but each face by one task, and the
//! contributions are scattered sequentially in face order into precomputed positions of
//! the CSC value array, so the assembled bits do not depend on the thread count.

use faer::sparse::linalg::solvers::{Llt, Lu, SymbolicLlt, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::Side;
use std::collections::BTreeSet;

use nalgebra::Vector3;

use crate::contact::PairTerms;

use crate::model::{FaceTerms, ShellModel};
use crate::FeError;

const NONE: u32 = u32::MAX;

/// Free/fixed DOF numbering and the sparse pattern of the reduced tangent (both triangles).
pub(crate) struct System {
    /// Free equation number of each global DOF (3 per vertex), `NONE` when fixed.
    pub dof_to_free: Vec<u32>,
    pub free_count: usize,
    pattern: SymbolicSparseColMat<usize>,
    /// Per face, the CSC value index of each (i, j) pair of its 18 stencil DOFs.
    positions: Vec<[u32; 324]>,
    llt: Option<SymbolicLlt<usize>>,
    lu: Option<SymbolicLu<usize>>,
    /// Vertex pairs (lower, higher) coupled by contact, beyond the face stencils.
    couplings: BTreeSet<(usize, usize)>,
}

/// Assembled residual (internal − external forces on free DOFs) and tangent values.
pub(crate) struct Assembled {
    pub energy: f64,
    pub residual: Vec<f64>,
    pub values: Option<Vec<f64>>,
}

impl System {
    pub fn new(model: &ShellModel, fixed: &[bool]) -> Result<Self, FeError> {
        let n = 3 * model.vertex_count();
        if fixed.len() != n {
            return Err(FeError::Settings(format!("{} fixed flags for {n} DOFs", fixed.len())));
        }
        let mut dof_to_free = vec![NONE; n];
        let mut free_count = 0usize;
        for (d, slot) in dof_to_free.iter_mut().enumerate() {
            if !fixed[d] {
                *slot = free_count as u32;
                free_count += 1;
            }
        }
        let (pattern, positions) = build_pattern(model, &dof_to_free, free_count, &BTreeSet::new());
        Ok(System { dof_to_free, free_count, pattern, positions, llt: None, lu: None, couplings: BTreeSet::new() })
    }

    /// Makes room in the sparse pattern for the vertex couplings of the contact pairs. The
    /// pattern only grows (couplings are kept once seen), so the symbolic factorisation is
    /// redone only when a new vertex pair comes into contact.
    pub fn ensure_contact_pattern(&mut self, model: &ShellModel, pairs: &[PairTerms]) {
        let mut changed = false;
        for pair in pairs {
            let p = pair.vertices[0];
            for &q in &pair.vertices[1..] {
                changed |= self.couplings.insert((p.min(q), p.max(q)));
            }
        }
        if changed {
            let (pattern, positions) = build_pattern(model, &self.dof_to_free, self.free_count, &self.couplings);
            self.pattern = pattern;
            self.positions = positions;
            self.llt = None;
            self.lu = None;
        }
    }

    /// Adds the contact pair terms (in their order) to an assembled system. Tangent entries
    /// need the pattern made by [`System::ensure_contact_pattern`] for these pairs.
    pub fn add_contact(&self, assembled: &mut Assembled, pairs: &[PairTerms]) -> Result<(), FeError> {
        let col_ptr = self.pattern.col_ptr();
        let row_idx = self.pattern.row_idx();
        for pair in pairs {
            assembled.energy += pair.energy;
            let dofs: [u32; 12] = std::array::from_fn(|k| self.dof_to_free[3 * pair.vertices[k / 3] + k % 3]);
            for (k, &d) in dofs.iter().enumerate() {
                if d != NONE {
                    assembled.residual[d as usize] += pair.gradient[k];
                }
            }
            if let (Some(vals), Some(h)) = (assembled.values.as_mut(), &pair.hessian) {
                for (j, &c) in dofs.iter().enumerate().filter(|(_, &c)| c != NONE) {
                    let (lo, hi) = (col_ptr[c as usize], col_ptr[c as usize + 1]);
                    for (i, &r) in dofs.iter().enumerate().filter(|(_, &r)| r != NONE) {
                        let k = row_idx[lo..hi].binary_search(&(r as usize)).map_err(|_| {
                            FeError::LinearSolve(format!("contact coupling ({r}, {c}) missing from the sparse pattern"))
                        })?;
                        vals[lo + k] += h[(i, j)];
                    }
                }
            }
        }
        Ok(())
    }

    /// Sums the face terms into the free residual and (if present) the tangent values.
    pub fn assemble(&self, model: &ShellModel, terms: &[FaceTerms]) -> Assembled {
        let mut residual = vec![0.0; self.free_count];
        let with_tangent = terms.first().is_some_and(|t| t.tangent.is_some());
        let mut values = with_tangent.then(|| vec![0.0; self.pattern.row_idx().len()]);
        let mut energy = 0.0;
        for ((face, t), pos) in model.faces.iter().zip(terms).zip(&self.positions) {
            energy += t.energy;
            for k in 0..18 {
                if let Some(v) = face.stencil[k / 3] {
                    let d = self.dof_to_free[3 * v + k % 3];
                    if d != NONE {
                        residual[d as usize] += t.force[k];
                    }
                }
            }
            if let (Some(vals), Some(k)) = (values.as_mut(), &t.tangent) {
                for j in 0..18 {
                    for i in 0..18 {
                        let p = pos[18 * j + i];
                        if p != NONE {
                            vals[p as usize] += k[(i, j)];
                        }
                    }
                }
            }
        }
        Assembled { energy, residual, values }
    }

    /// Solves K d = rhs (in place) with sparse Cholesky, falling back to LU when K is not
    /// positive definite (buckled or compressed states, pressure load stiffness).
    pub fn solve(&mut self, values: &[f64], rhs: &mut [f64]) -> Result<(), FeError> {
        use faer::linalg::solvers::Solve;
        let n = self.free_count;
        let mat = SparseColMatRef::new(self.pattern.as_ref(), values);
        if self.llt.is_none() {
            self.llt = Some(
                SymbolicLlt::try_new(self.pattern.as_ref(), Side::Lower)
                    .map_err(|e| FeError::LinearSolve(format!("symbolic Cholesky: {e:?}")))?,
            );
        }
        let sym = self.llt.clone().ok_or_else(|| FeError::LinearSolve("no symbolic factor".into()))?;
        let mut x = faer::MatMut::from_column_major_slice_mut(rhs, n, 1);
        if let Ok(llt) = Llt::try_new_with_symbolic(sym, mat, Side::Lower) {
            llt.solve_in_place(&mut x);
        } else {
            if self.lu.is_none() {
                self.lu = Some(
                    SymbolicLu::try_new(self.pattern.as_ref())
                        .map_err(|e| FeError::LinearSolve(format!("symbolic LU: {e:?}")))?,
                );
            }
            let sym = self.lu.clone().ok_or_else(|| FeError::LinearSolve("no symbolic LU".into()))?;
            let lu = Lu::try_new_with_symbolic(sym, mat)
                .map_err(|e| FeError::LinearSolve(format!("tangent is singular: {e:?}")))?;
            lu.solve_in_place(&mut x);
        }
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(FeError::LinearSolve("solution is not finite (singular tangent)".into()))
        }
    }

    /// Adds `diag(global DOF)` to the diagonal entries of the tangent values.
    pub fn add_diagonal(&self, values: &mut [f64], diag: impl Fn(usize) -> f64) {
        let col_ptr = self.pattern.col_ptr();
        let row_idx = self.pattern.row_idx();
        for (g, &f) in self.dof_to_free.iter().enumerate() {
            if f != NONE {
                let c = f as usize;
                if let Ok(k) = row_idx[col_ptr[c]..col_ptr[c + 1]].binary_search(&c) {
                    values[col_ptr[c] + k] += diag(g);
                }
            }
        }
    }

    /// Adds a free-DOF vector to the positions of the free DOFs.
    pub fn add_free(&self, x: &mut [Vector3<f64>], d: &[f64], scale: f64) {
        for (g, &f) in self.dof_to_free.iter().enumerate() {
            if f != NONE {
                x[g / 3][g % 3] += scale * d[f as usize];
            }
        }
    }
}

/// The CSC pattern of the face stencils plus the contact couplings, and the value position of
/// every (i, j) stencil entry of every face.
fn build_pattern(
    model: &ShellModel,
    dof_to_free: &[u32],
    free_count: usize,
    couplings: &BTreeSet<(usize, usize)>,
) -> (SymbolicSparseColMat<usize>, Vec<[u32; 324]>) {
    let stencil_dofs = |face: &crate::model::Face| -> [u32; 18] {
        std::array::from_fn(|k| face.stencil[k / 3].map_or(NONE, |v| dof_to_free[3 * v + k % 3]))
    };
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    let mut add_all = |dofs: &[u32]| {
        for &c in dofs.iter().filter(|&&d| d != NONE) {
            for &r in dofs.iter().filter(|&&d| d != NONE) {
                pairs.push((c, r));
            }
        }
    };
    for face in &model.faces {
        add_all(&stencil_dofs(face));
    }
    for &(a, b) in couplings {
        let dofs: [u32; 6] = std::array::from_fn(|k| dof_to_free[3 * [a, b][k / 3] + k % 3]);
        add_all(&dofs);
    }
    pairs.sort_unstable();
    pairs.dedup();
    let mut col_ptr = vec![0usize; free_count + 1];
    for &(c, _) in &pairs {
        col_ptr[c as usize + 1] += 1;
    }
    for c in 0..free_count {
        col_ptr[c + 1] += col_ptr[c];
    }
    let row_idx: Vec<usize> = pairs.iter().map(|&(_, r)| r as usize).collect();
    let positions = model
        .faces
        .iter()
        .map(|face| {
            let dofs = stencil_dofs(face);
            let mut pos = [NONE; 324];
            for (j, &c) in dofs.iter().enumerate() {
                for (i, &r) in dofs.iter().enumerate() {
                    if c != NONE && r != NONE {
                        let (lo, hi) = (col_ptr[c as usize], col_ptr[c as usize + 1]);
                        let k = row_idx[lo..hi].binary_search(&(r as usize)).map(|k| k + lo);
                        pos[18 * j + i] = k.map_or(NONE, |k| k as u32);
                    }
                }
            }
            pos
        })
        .collect();
    (SymbolicSparseColMat::new_checked(free_count, free_count, col_ptr, None, row_idx), positions)
}
