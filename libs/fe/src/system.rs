//! Assembly of the face terms into the reduced (free-DOF) residual and a faer sparse
//! tangent, and its solution.
//!
//! Determinism: faces are evaluated in parallel but each face by one task, and the
//! contributions are scattered sequentially in face order into precomputed positions of
//! the CSC value array, so the assembled bits do not depend on the thread count.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, IntranodeLbltRef, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, Par, Side};
use std::collections::BTreeSet;

use nalgebra::{SMatrix, Vector3};

use crate::contact::PairTerms;

use crate::model::{FaceTerms, ShellModel};
use crate::FeError;

const NONE: u32 = u32::MAX;

/// The factorisations run faer's dense kernels on one thread: with rayon inside every
/// supernode (faer's default) the closure benchmark's 4,356-triangle valve took 41.4 s, on one
/// thread 25.8 s (2 cores; the assembly around it stays parallel).
const PAR: Par = Par::Seq;

/// A numeric factor of the tangent.
enum Factor {
    /// The values of the Cholesky factor L (pattern: the symbolic factor).
    Llt(Vec<f64>),
    Lblt(Box<LbltFactor>),
    Lu(Box<Lu<usize, f64>>),
}

/// The numeric part of a supernodal Bunch–Kaufman LBLᵀ factor, with the tangent it factors:
/// the pivoting stays within supernodes (a small pivot cannot be delayed to a later one), so
/// every solve is checked against the tangent (see [`System::solve_lblt`]).
struct LbltFactor {
    l: Vec<f64>,
    subdiag: Vec<f64>,
    forward: Vec<usize>,
    inverse: Vec<usize>,
    tangent: Vec<f64>,
}

/// The tangent the solves are for: its exact values, and whether they are symmetric.
struct Tangent {
    values: Vec<f64>,
    symmetric: bool,
}

/// GMRES stops when the residual of K d = b is below this fraction of ‖b‖ (an inexact Newton
/// step whose error is far below the nonlinear tolerances).
const KRYLOV_TOLERANCE: f64 = 1e-6;
/// Krylov basis vectors kept before a restart.
const KRYLOV_RESTART: usize = 20;
/// The most GMRES iterations (the factor differs from the tangent only by its antisymmetric
/// pressure part: 2–10 iterations in the closure benchmark), after which the best iterate is
/// used.
const KRYLOV_LIMIT: usize = 100;

/// Free/fixed DOF numbering and the sparse pattern of the reduced tangent (both triangles).
pub(crate) struct System {
    /// Free equation number of each global DOF (3 per vertex), `NONE` when fixed.
    pub dof_to_free: Vec<u32>,
    pub free_count: usize,
    pattern: SymbolicSparseColMat<usize>,
    /// Per face, the CSC value index of each (i, j) pair of its 18 stencil DOFs.
    positions: Vec<[u32; 324]>,
    /// Per value index, the index of the transposed entry (the pattern is structurally symmetric).
    transpose: Vec<u32>,
    lu: Option<SymbolicLu<usize>>,
    /// Supernodal symbolic factor (ordering and pattern of L) for LLᵀ and LBLᵀ.
    cholesky: Option<SymbolicCholesky<usize>>,
    /// The last numeric factor (kept for modified-Newton iterations).
    factor: Option<Factor>,
    /// The diagonal shift (per free DOF) the factor carries: it factors S + diag(shift).
    factor_shift: Vec<f64>,
    /// The tangent of the last factorisation (the system the solves are for).
    tangent: Option<Tangent>,
    /// GMRES iterations so far (one preconditioner solve each).
    pub krylov_iterations: usize,
    /// Wall time spent in factorisations and solves [s] (reported, never used in a result).
    pub solve_seconds: f64,
    /// Numeric factorisations so far.
    pub factorizations: usize,
    /// On an indefinite tangent, factorise a diagonally shifted one before falling back to LBLᵀ.
    pub regularise: bool,
    /// Reused buffer of the face tangents.
    pub tangents: Vec<SMatrix<f64, 18, 18>>,
    /// Vertex pairs (lower, higher) coupled by contact, beyond the face stencils.
    couplings: BTreeSet<(usize, usize)>,
}

/// Assembled residual (internal − external forces on free DOFs) and tangent values.
pub(crate) struct Assembled {
    pub energy: f64,
    pub residual: Vec<f64>,
    /// Per free DOF, the sum of the magnitudes of all force contributions (see
    /// [`Assembled::force_scale`]).
    pub magnitude: Vec<f64>,
    pub values: Option<Vec<f64>>,
}

impl Assembled {
    /// ‖Σ|f_e|‖: the size of the forces that cancel in the residual. Round-off in their sum
    /// and in the linear solve keeps ‖R‖ above a small multiple of ε times this.
    pub fn force_scale(&self) -> f64 {
        self.magnitude.iter().map(|m| m * m).sum::<f64>().sqrt()
    }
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
        let (pattern, positions, transpose) = build_pattern(model, &dof_to_free, free_count, &BTreeSet::new());
        Ok(System {
            dof_to_free,
            free_count,
            pattern,
            positions,
            transpose,
            lu: None,
            cholesky: None,
            factor: None,
            factor_shift: Vec::new(),
            tangent: None,
            krylov_iterations: 0,
            tangents: Vec::new(),
            solve_seconds: 0.0,
            factorizations: 0,
            regularise: false,
            couplings: BTreeSet::new(),
        })
    }

    /// Whether every vertex coupling of these contact pairs is already in the sparse pattern.
    pub fn has_couplings(&self, pairs: &[PairTerms]) -> bool {
        pairs.iter().all(|pair| {
            let p = pair.vertices[0];
            pair.vertices[1..].iter().all(|&q| self.couplings.contains(&(p.min(q), p.max(q))))
        })
    }

    /// Adds the vertex couplings of these (vertex, triangle) quadruples to the sparse pattern.
    /// The pattern only grows (couplings are kept once seen), so the symbolic factorisation is
    /// redone only when a new vertex pair comes into contact; callers pass the pairs of a wider
    /// search radius than the contact itself, so that this is rare.
    pub fn grow_pattern(&mut self, model: &ShellModel, quads: impl Iterator<Item = [usize; 4]>) {
        let mut changed = false;
        for v in quads {
            for &q in &v[1..] {
                changed |= self.couplings.insert((v[0].min(q), v[0].max(q)));
            }
        }
        if changed {
            let (pattern, positions, transpose) =
                build_pattern(model, &self.dof_to_free, self.free_count, &self.couplings);
            self.pattern = pattern;
            self.positions = positions;
            self.transpose = transpose;
            self.lu = None;
            self.cholesky = None;
            // The factor and its tangent belong to the old pattern: the next solve needs a
            // new factorisation (the callers grow the pattern only with a new tangent).
            self.factor = None;
            self.tangent = None;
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
                    assembled.magnitude[d as usize] += pair.gradient[k].abs();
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
    pub fn assemble(
        &self,
        model: &ShellModel,
        terms: &[FaceTerms],
        tangents: Option<&[SMatrix<f64, 18, 18>]>,
    ) -> Assembled {
        let mut residual = vec![0.0; self.free_count];
        let mut magnitude = vec![0.0; self.free_count];
        let mut values = tangents.map(|_| vec![0.0; self.pattern.row_idx().len()]);
        let mut energy = 0.0;
        for (f, ((face, t), pos)) in model.faces.iter().zip(terms).zip(&self.positions).enumerate() {
            energy += t.energy;
            for k in 0..18 {
                if let Some(v) = face.stencil[k / 3] {
                    let d = self.dof_to_free[3 * v + k % 3];
                    if d != NONE {
                        residual[d as usize] += t.force[k];
                        magnitude[d as usize] += t.magnitude[k];
                    }
                }
            }
            if let (Some(vals), Some(k)) = (values.as_mut(), tangents.map(|t| &t[f])) {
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
        Assembled { energy, residual, magnitude, values }
    }

    /// Solves K d = rhs (in place); see [`System::factorize`].
    pub fn solve(&mut self, values: Vec<f64>, rhs: &mut [f64]) -> Result<(), FeError> {
        self.factorize(values)?;
        self.solve_factored(rhs)
    }

    /// Factorises the tangent K (numeric only; the symbolic factor is kept per sparsity
    /// pattern) and keeps it for [`System::solve_factored`] until the pattern grows.
    ///
    /// The symmetric part S = (K + Kᵀ)/2 is factorised by sparse Cholesky, falling back to a
    /// diagonally shifted S and then to a symmetric indefinite factor (LBLᵀ, or LU) when S is not
    /// positive definite (buckled or compressed states, pressure load stiffness). When K is not
    /// symmetric (follower pressure on a surface with free edges) the solves run GMRES on K
    /// plus the factor's shift, with the factor as the preconditioner: the Newton step is the
    /// exact one, which converges quadratically where the symmetric part alone converges
    /// linearly (a held closed valve: 2 iterations per step against 8).
    pub fn factorize(&mut self, tangent: Vec<f64>) -> Result<(), FeError> {
        let start = std::time::Instant::now();
        let values = self.symmetric_part(&tangent);
        let symmetric = values == tangent;
        self.tangent = Some(Tangent { values: tangent, symmetric });
        let result = self.factorize_timed(&values);
        self.solve_seconds += start.elapsed().as_secs_f64();
        self.factorizations += 1;
        result
    }

    /// Factorises S = `values` (the symmetric part of the tangent).
    fn factorize_timed(&mut self, values: &[f64]) -> Result<(), FeError> {
        // The last factor's values are reused: L has millions of entries (40 MB at 13.5k DOF),
        // and a fresh allocation per attempt adds its page faults to faer's zero fill.
        let mut l = match self.factor.take() {
            Some(Factor::Llt(l)) => l,
            Some(Factor::Lblt(factor)) => factor.l,
            _ => Vec::new(),
        };
        self.factor_shift = vec![0.0; self.free_count];
        if self.factorize_llt(values, &mut l)? {
            self.factor = Some(Factor::Llt(l));
            return Ok(());
        }
        if self.regularise {
            // Indefinite tangent (compressed, wrinkling membranes): S + μ diag|S| with growing μ
            // is positive definite and gives a descent direction (a modified Newton step).
            let diagonal = self.diagonal_positions();
            let mut shifted = values.to_vec();
            for shift in [1e-3, 1e-2, 1e-1, 1.0] {
                shifted.copy_from_slice(values);
                for &(_, k) in &diagonal {
                    shifted[k] += shift * values[k].abs();
                }
                if self.factorize_llt(&shifted, &mut l)? {
                    self.factor = Some(Factor::Llt(l));
                    for &(c, k) in &diagonal {
                        self.factor_shift[c] = shift * values[k].abs();
                    }
                    return Ok(());
                }
            }
        }
        // Symmetric indefinite: Bunch–Kaufman LBLᵀ costs about a Cholesky (0.2 s at 13.5k DOF)
        // where faer's sparse LU of the same matrix takes 0.8 s and gives the same solution.
        self.factor = Some(Factor::Lblt(Box::new(self.factorize_lblt(values, l)?)));
        Ok(())
    }

    /// Writes the Cholesky factor's values into `l` (resized to fit); false when the tangent is
    /// not positive definite.
    fn factorize_llt(&mut self, values: &[f64], l: &mut Vec<f64>) -> Result<bool, FeError> {
        let pattern = self.pattern.as_ref();
        let symbolic = symbolic_of(pattern, &mut self.cholesky)?;
        l.resize(symbolic.len_val(), 0.0);
        let scratch = symbolic.factorize_numeric_llt_scratch::<f64>(PAR, Default::default());
        let mut buffer = workspace(scratch)?;
        let result = symbolic.factorize_numeric_llt(
            l,
            SparseColMatRef::new(pattern, values),
            Side::Lower,
            Default::default(),
            PAR,
            MemStack::new(&mut buffer),
            Default::default(),
        );
        Ok(result.is_ok())
    }

    /// LU of the tangent: the fallback when an LBLᵀ solve is not accurate.
    fn factorize_lu(&mut self, values: &[f64]) -> Result<Lu<usize, f64>, FeError> {
        if self.lu.is_none() {
            self.lu = Some(
                SymbolicLu::try_new(self.pattern.as_ref())
                    .map_err(|e| FeError::LinearSolve(format!("symbolic LU: {e:?}")))?,
            );
        }
        let sym = self.lu.clone().ok_or_else(|| FeError::LinearSolve("no symbolic LU".into()))?;
        let mat = SparseColMatRef::new(self.pattern.as_ref(), values);
        Lu::try_new_with_symbolic(sym, mat).map_err(|e| FeError::LinearSolve(format!("tangent is singular: {e:?}")))
    }

    fn factorize_lblt(&mut self, values: &[f64], mut l: Vec<f64>) -> Result<LbltFactor, FeError> {
        let pattern = self.pattern.as_ref();
        let n = self.free_count;
        let symbolic = symbolic_of(pattern, &mut self.cholesky)?;
        l.resize(symbolic.len_val(), 0.0);
        let mut factor =
            LbltFactor { l, subdiag: vec![0.0; n], forward: vec![0; n], inverse: vec![0; n], tangent: values.to_vec() };
        let scratch = symbolic.factorize_numeric_intranode_lblt_scratch::<f64>(PAR, Default::default());
        let mut buffer = workspace(scratch)?;
        symbolic.factorize_numeric_intranode_lblt(
            &mut factor.l,
            &mut factor.subdiag,
            &mut factor.forward,
            &mut factor.inverse,
            SparseColMatRef::new(pattern, values),
            Side::Lower,
            PAR,
            MemStack::new(&mut buffer),
            Default::default(),
        );
        Ok(factor)
    }

    /// (K + Kᵀ)/2 of tangent values K on the pattern.
    fn symmetric_part(&self, values: &[f64]) -> Vec<f64> {
        (0..values.len()).map(|k| 0.5 * (values[k] + values[self.transpose[k] as usize])).collect()
    }

    /// Solves K d = rhs (in place) for the tangent K of the last [`System::factorize`]:
    /// directly with its factor when K is symmetric, else by GMRES.
    pub fn solve_factored(&mut self, rhs: &mut [f64]) -> Result<(), FeError> {
        let start = std::time::Instant::now();
        let tangent = self.tangent.take().ok_or_else(|| FeError::LinearSolve("no factorised tangent".into()))?;
        let result = if tangent.symmetric { self.solve_with_factor(rhs) } else { self.gmres(&tangent.values, rhs) };
        self.tangent = Some(tangent);
        self.solve_seconds += start.elapsed().as_secs_f64();
        result
    }

    /// Right-preconditioned restarted GMRES on K + diag(factor shift), K = `tangent` (in place;
    /// `rhs` becomes the solution). Each iteration applies the factor once; the iterate
    /// minimises the residual over its Krylov space, so even when the limit stops it early it
    /// is at least as good as the preconditioner's own solve (the first iterate).
    fn gmres(&mut self, tangent: &[f64], rhs: &mut [f64]) -> Result<(), FeError> {
        let n = self.free_count;
        let b = rhs.to_vec();
        let b_norm = norm(&b);
        let mut x = vec![0.0; n];
        if b_norm == 0.0 {
            return Ok(());
        }
        let mut iterations = 0;
        let mut r = b.clone();
        loop {
            let beta = norm(&r);
            if beta <= KRYLOV_TOLERANCE * b_norm || iterations >= KRYLOV_LIMIT {
                break;
            }
            // Arnoldi basis V, preconditioned directions Z = F⁻¹V, Hessenberg H reduced to R by
            // Givens rotations (cs, sn); g the rotated right-hand side β e₁.
            let mut basis: Vec<Vec<f64>> = vec![r.iter().map(|v| v / beta).collect()];
            let mut directions: Vec<Vec<f64>> = Vec::new();
            let mut h: Vec<Vec<f64>> = Vec::new();
            let (mut cs, mut sn, mut g): (Vec<f64>, Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new(), vec![beta]);
            while directions.len() < KRYLOV_RESTART && iterations < KRYLOV_LIMIT {
                let j = directions.len();
                let mut z = basis[j].clone();
                self.solve_with_factor(&mut z)?;
                let mut w = self.apply_operator(tangent, &z);
                let mut column = vec![0.0; j + 2];
                for (i, v) in basis.iter().enumerate() {
                    column[i] = dot(&w, v);
                    w.iter_mut().zip(v).for_each(|(a, b)| *a -= column[i] * b);
                }
                column[j + 1] = norm(&w);
                for i in 0..j {
                    let (a, b) = (column[i], column[i + 1]);
                    column[i] = cs[i] * a + sn[i] * b;
                    column[i + 1] = -sn[i] * a + cs[i] * b;
                }
                let rho = column[j].hypot(column[j + 1]);
                let (c, s) = if rho == 0.0 { (1.0, 0.0) } else { (column[j] / rho, column[j + 1] / rho) };
                column[j] = rho;
                let subdiagonal = std::mem::replace(&mut column[j + 1], 0.0);
                g.push(-s * g[j]);
                g[j] *= c;
                cs.push(c);
                sn.push(s);
                h.push(column);
                directions.push(z);
                iterations += 1;
                if g[j + 1].abs() <= KRYLOV_TOLERANCE * b_norm || subdiagonal == 0.0 {
                    break;
                }
                basis.push(w.iter().map(|v| v / subdiagonal).collect());
            }
            // Back substitution R y = g, then x += Z y.
            let m = directions.len();
            let mut y = vec![0.0; m];
            for i in (0..m).rev() {
                let tail: f64 = (i + 1..m).map(|k| h[k][i] * y[k]).sum();
                y[i] = (g[i] - tail) / h[i][i];
            }
            for (z, yi) in directions.iter().zip(&y) {
                x.iter_mut().zip(z).for_each(|(a, b)| *a += yi * b);
            }
            let kx = self.apply_operator(tangent, &x);
            r = b.iter().zip(&kx).map(|(b, k)| b - k).collect();
        }
        self.krylov_iterations += iterations;
        rhs.copy_from_slice(&x);
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(FeError::LinearSolve("GMRES solution is not finite (singular tangent)".into()))
        }
    }

    /// The product (K + diag(factor shift)) x.
    fn apply_operator(&self, tangent: &[f64], x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; x.len()];
        self.add_product(tangent, x, &mut y);
        y.iter_mut().zip(&self.factor_shift).zip(x).for_each(|((y, s), x)| *y += s * x);
        y
    }

    /// Solves F x = rhs (in place) with the last factor F.
    fn solve_with_factor(&mut self, rhs: &mut [f64]) -> Result<(), FeError> {
        use faer::linalg::solvers::Solve;
        let mut x = faer::MatMut::from_column_major_slice_mut(rhs, self.free_count, 1);
        match (&self.factor, &self.cholesky) {
            (Some(Factor::Llt(l)), Some(symbolic)) => {
                let mut buffer = workspace(symbolic.solve_in_place_scratch::<f64>(1, PAR))?;
                LltRef::new(symbolic, l).solve_in_place_with_conj(Conj::No, x, PAR, MemStack::new(&mut buffer));
            }
            (Some(Factor::Lu(f)), _) => f.solve_in_place(&mut x),
            (Some(Factor::Lblt(_)), _) => return self.solve_lblt(rhs),
            _ => return Err(FeError::LinearSolve("no factorised tangent".into())),
        }
        if rhs.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(FeError::LinearSolve("solution is not finite (singular tangent)".into()))
        }
    }

    /// Solves with the LBLᵀ factor plus one step of iterative refinement. When the solution
    /// still misses K x = b by more than 1e-8 ‖b‖ (a tiny pivot that intranodal pivoting could
    /// not avoid), the tangent is factorised by LU, which replaces the factor.
    fn solve_lblt(&mut self, rhs: &mut [f64]) -> Result<(), FeError> {
        let (Some(Factor::Lblt(factor)), Some(symbolic)) = (&self.factor, &self.cholesky) else {
            return Err(FeError::LinearSolve("no LBLᵀ factor".into()));
        };
        let perm = PermRef::new_checked(&factor.forward, &factor.inverse, self.free_count);
        let lblt = IntranodeLbltRef::new(symbolic, &factor.l, &factor.subdiag, perm);
        let mut buffer = workspace(symbolic.solve_in_place_scratch::<f64>(1, PAR))?;
        let mut solve = |v: &mut [f64]| {
            let n = v.len();
            lblt.solve_in_place_with_conj(
                Conj::No,
                faer::MatMut::from_column_major_slice_mut(v, n, 1),
                PAR,
                MemStack::new(&mut buffer),
            );
        };
        let b = rhs.to_vec();
        let b_norm = norm(&b);
        solve(rhs);
        let mut miss = self.product_minus(&factor.tangent, rhs, &b);
        solve(&mut miss);
        rhs.iter_mut().zip(&miss).for_each(|(x, d)| *x -= d);
        miss = self.product_minus(&factor.tangent, rhs, &b);
        if rhs.iter().all(|v| v.is_finite()) && norm(&miss) <= 1e-8 * b_norm {
            return Ok(());
        }
        let tangent = factor.tangent.clone();
        self.factor = Some(Factor::Lu(Box::new(self.factorize_lu(&tangent)?)));
        rhs.copy_from_slice(&b);
        self.solve_with_factor(rhs)
    }

    /// K x − b for tangent values on the (both-triangle) pattern.
    fn product_minus(&self, values: &[f64], x: &[f64], b: &[f64]) -> Vec<f64> {
        let mut r: Vec<f64> = b.iter().map(|v| -v).collect();
        self.add_product(values, x, &mut r);
        r
    }

    /// r += K x for tangent values on the (both-triangle) pattern.
    fn add_product(&self, values: &[f64], x: &[f64], r: &mut [f64]) {
        let (col_ptr, row_idx) = (self.pattern.col_ptr(), self.pattern.row_idx());
        for (c, &xc) in x.iter().enumerate() {
            for k in col_ptr[c]..col_ptr[c + 1] {
                r[row_idx[k]] += values[k] * xc;
            }
        }
    }

    /// The value index of the diagonal entry of free column `c`, if the pattern has it.
    fn diagonal_index(&self, c: usize) -> Option<usize> {
        let (col_ptr, row_idx) = (self.pattern.col_ptr(), self.pattern.row_idx());
        row_idx[col_ptr[c]..col_ptr[c + 1]].binary_search(&c).ok().map(|k| col_ptr[c] + k)
    }

    /// The (column, value index) of all diagonal entries present, in column order.
    fn diagonal_positions(&self) -> Vec<(usize, usize)> {
        (0..self.free_count).filter_map(|c| self.diagonal_index(c).map(|k| (c, k))).collect()
    }

    /// Adds `diag(global DOF)` to the diagonal entries of the tangent values.
    pub fn add_diagonal(&self, values: &mut [f64], diag: impl Fn(usize) -> f64) {
        for (g, &f) in self.dof_to_free.iter().enumerate() {
            if let Some(k) = (f != NONE).then(|| self.diagonal_index(f as usize)).flatten() {
                values[k] += diag(g);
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

/// The CSC pattern of the face stencils plus the contact couplings, the value position of
/// every (i, j) stencil entry of every face, and the position of every entry's transpose.
fn build_pattern(
    model: &ShellModel,
    dof_to_free: &[u32],
    free_count: usize,
    couplings: &BTreeSet<(usize, usize)>,
) -> (SymbolicSparseColMat<usize>, Vec<[u32; 324]>, Vec<u32>) {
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
    // Every (c, r) has its (r, c): the stencils and couplings add both.
    let transpose = pairs
        .iter()
        .enumerate()
        .map(|(own, &(c, r))| {
            let (lo, hi) = (col_ptr[r as usize], col_ptr[r as usize + 1]);
            row_idx[lo..hi].binary_search(&(c as usize)).map_or(own, |k| lo + k) as u32
        })
        .collect();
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
    (SymbolicSparseColMat::new_checked(free_count, free_count, col_ptr, None, row_idx), positions, transpose)
}

/// The symbolic factor of `pattern` (AMD ordering, supernodal), made once per pattern in `slot`.
fn symbolic_of<'a>(
    pattern: faer::sparse::SymbolicSparseColMatRef<'_, usize>,
    slot: &'a mut Option<SymbolicCholesky<usize>>,
) -> Result<&'a SymbolicCholesky<usize>, FeError> {
    if slot.is_none() {
        let params = CholeskySymbolicParams {
            // faer's simplicial path factors LDLᵀ without pivoting: always supernodal.
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let symbolic = factorize_symbolic_cholesky(pattern, Side::Lower, SymmetricOrdering::Amd, params)
            .map_err(|e| FeError::LinearSolve(format!("symbolic Cholesky: {e:?}")))?;
        *slot = Some(symbolic);
    }
    slot.as_ref().ok_or_else(|| FeError::LinearSolve("no symbolic Cholesky".into()))
}

/// faer's workspace for one factorisation or solve.
fn workspace(size: faer::dyn_stack::StackReq) -> Result<MemBuffer, FeError> {
    MemBuffer::try_new(size).map_err(|e| FeError::LinearSolve(format!("factorisation workspace: {e:?}")))
}

/// Euclidean norm of a free-DOF vector (residuals, steps).
pub(crate) fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_meshes::rectangle;
    use crate::{ShellModel, ShellSettings};

    /// The system and tangent of a flat plate clamped along two opposite edges.
    fn clamped_plate() -> (System, Vec<f64>) {
        let mesh = rectangle(8, 6, 8.0, 6.0, 0.1, true);
        let model = ShellModel::new(&mesh, ShellSettings::default()).unwrap();
        let x: Vec<Vector3<f64>> = model.reference_positions().to_vec();
        let fixed: Vec<bool> = x.iter().flat_map(|p| [p.x < 1e-9 || p.x > 8.0 - 1e-9; 3]).collect();
        let mut system = System::new(&model, &fixed).unwrap();
        let values = model.assemble(&mut system, &x, 0.0, true).unwrap().values.unwrap();
        (system, values)
    }

    /// A test vector with entries in [−1, 1].
    fn pattern_vector(n: usize) -> Vec<f64> {
        (0..n).map(|i| ((i * 7919) % 101) as f64 / 50.0 - 1.0).collect()
    }

    /// A clamped plate's tangent shifted by −σ I (σ = a third of its mean diagonal) is
    /// symmetric indefinite: Cholesky fails, LBLᵀ solves it to round-off (x known).
    #[test]
    fn indefinite_tangents_are_solved_by_lblt() {
        let (mut system, mut values) = clamped_plate();
        let n = system.free_count;
        let diagonal = system.diagonal_positions();
        assert_eq!(diagonal.len(), n);
        let sigma = diagonal.iter().map(|&(_, k)| values[k]).sum::<f64>() / n as f64 / 3.0;
        diagonal.iter().for_each(|&(_, k)| values[k] -= sigma);
        let truth = pattern_vector(n);
        let mut b: Vec<f64> = system.product_minus(&values, &truth, &vec![0.0; n]);
        system.solve(values, &mut b).unwrap();
        assert!(matches!(system.factor, Some(Factor::Lblt(_))), "the shifted tangent is indefinite");
        let error = norm(&b.iter().zip(&truth).map(|(a, t)| a - t).collect::<Vec<_>>()) / norm(&truth);
        assert!(error < 1e-9, "relative error {error:e}");
    }

    /// A curved, stretched plate clamped along one edge (three edges free) under follower
    /// pressure: the assembled tangent is the exact derivative of the residual (central
    /// differences along a random direction), which its symmetric part alone is not.
    #[test]
    fn the_tangent_with_follower_pressure_is_the_exact_jacobian() {
        let mesh = rectangle(6, 4, 6.0, 4.0, 0.1, true);
        let model = ShellModel::new(&mesh, ShellSettings::default()).unwrap();
        let x: Vec<Vector3<f64>> = model
            .reference_positions()
            .iter()
            .map(|p| Vector3::new(1.05 * p.x, 0.98 * p.y + 0.02 * p.x, 0.3 * (0.5 * p.x).sin() * (0.7 * p.y).cos()))
            .collect();
        let fixed: Vec<bool> = x.iter().flat_map(|p| [p.x < 1e-9; 3]).collect();
        let mut system = System::new(&model, &fixed).unwrap();
        let pressure = 0.01;
        let values = model.assemble(&mut system, &x, pressure, true).unwrap().values.unwrap();
        let n = system.free_count;
        let v = pattern_vector(n);
        let eps = 1e-6;
        let mut residual_at = |scale: f64| {
            let mut y = x.clone();
            system.add_free(&mut y, &v, scale);
            model.assemble(&mut system, &y, pressure, false).unwrap().residual
        };
        let (plus, minus) = (residual_at(eps), residual_at(-eps));
        let numeric: Vec<f64> = plus.iter().zip(&minus).map(|(a, b)| (a - b) / (2.0 * eps)).collect();
        let relative_miss = |values: &[f64]| {
            let kv = system.product_minus(values, &v, &vec![0.0; n]);
            norm(&kv.iter().zip(&numeric).map(|(a, b)| a - b).collect::<Vec<_>>()) / norm(&numeric)
        };
        let symmetric = system.symmetric_part(&values);
        let (exact, symmetric) = (relative_miss(&values), relative_miss(&symmetric));
        assert!(exact < 1e-7, "tangent misses the Jacobian by {exact:e}");
        assert!(symmetric > 1e3 * exact, "symmetric part misses by only {symmetric:e} (exact {exact:e})");
    }

    /// A non-symmetric tangent (the plate's, its upper triangle scaled by 1.05) is solved by
    /// GMRES with the factor of its symmetric part to the Krylov tolerance; the factor alone
    /// misses by far more.
    #[test]
    fn non_symmetric_tangents_are_solved_by_preconditioned_gmres() {
        let (mut system, mut values) = clamped_plate();
        let (col_ptr, row_idx) = (system.pattern.col_ptr().to_vec(), system.pattern.row_idx().to_vec());
        for c in 0..system.free_count {
            (col_ptr[c]..col_ptr[c + 1]).filter(|&k| row_idx[k] < c).for_each(|k| values[k] *= 1.05);
        }
        let n = system.free_count;
        let b = pattern_vector(n);
        let miss = |system: &System, x: &[f64]| norm(&system.product_minus(&values, x, &b)) / norm(&b);
        let mut x = b.clone();
        system.solve(values.clone(), &mut x).unwrap();
        let mut plain = b.clone();
        system.solve_with_factor(&mut plain).unwrap();
        let (gmres, factor_only) = (miss(&system, &x), miss(&system, &plain));
        assert!(gmres <= KRYLOV_TOLERANCE * 1.0001, "GMRES residual {gmres:e}");
        assert!(factor_only > 1e3 * gmres, "the symmetric factor alone misses by {factor_only:e}");
        assert!(
            system.krylov_iterations > 0 && system.krylov_iterations < 30,
            "{} iterations",
            system.krylov_iterations
        );
    }
}
