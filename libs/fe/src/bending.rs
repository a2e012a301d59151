//! Bending of the rotation-free Kirchhoff–Love triangle: a discrete second fundamental
//! form from mid-edge normals on the 6-vertex stencil (the face and the three vertices
//! opposite its edges), with a Koiter energy relative to the curved reference.
//!
//! For face (q0, q1, q2) and edge i (opposite q_i, shared with the neighbour whose unit
//! normal is n_i): II_i = (q_{i+1} + q_{i+2} − 2 q_i)·n_i / |n_i + n_f| (the projection on the
//! mid-edge normal), b = [[II0+II1, II0], [II0, II0+II2]] in the basis (q1−q0, q2−q0),
//! M = ā⁻¹(b − b̄), W = (h³/12) Ā [½ α (tr M)² + β tr M²] with the plane-stress Lamé moduli
//! (α, β) of the material at small strain. W is a quadratic form ½ ΔIIᵀ Q ΔII.
//!
//! Mesh requirement (measured, see the tests): averaging the two face normals of an edge gives
//! the exact mid-edge normal of a quadratic surface only when the two vertices opposite the edge
//! are point-symmetric about its midpoint (parallelogram pairs: uniform-diagonal grids,
//! equilateral meshes). On other meshes the twist part of the curvature is misread: on an
//! alternating-diagonal ("union jack") grid a cylinder bent at 45° to the grid has 1.75× its
//! bending energy, on a 25 %-jittered grid about 1.2×. Cylinders aligned with the grid are exact.
//! (A per-face quadratic fit over the 6-vertex patch removes this bias but admits near-zero-energy
//! zigzag modes, so it is not used.)
//!
//! Boundary edges: a free (moment-free) edge leaves its mid-edge normal free; since W is
//! quadratic in ΔII, minimising over the free ΔII_i condenses Q exactly (Schur complement),
//! so free edges carry no moment. A clamped edge uses a ghost neighbour whose normal stays
//! at the reference face normal, so rotations about that edge cost energy.
//!
//! Derivatives: II_i = φ(v, N_f, N_g) with v, N_f, N_g polynomial in the 4 vertices involved;
//! φ's gradient and Hessian come from exact forward differentiation ([`crate::hyperdual`]),
//! the polynomial layer by the chain rule in closed form.

use nalgebra::{Matrix2, Matrix3, SMatrix, SVector, Vector3};

use crate::hyperdual::{dot, HyperDual};

/// How edge i of a face is closed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EdgeKind {
    /// Shared with a neighbour face; its opposite vertex is stencil entry 3 + i.
    Interior,
    /// Boundary edge without moment (free edge, or hinged support).
    Free,
    /// Boundary edge whose rotation is clamped to the reference normal `ghost`.
    Clamped { ghost: Vector3<f64> },
    /// Boundary edge on a symmetry plane with unit normal `plane_normal`: the ghost neighbour
    /// is the mirror image of the face, so its normal is the reflected current face normal.
    Mirror { plane_normal: Vector3<f64> },
}

/// How the neighbour normal of an edge is obtained.
enum Neighbour<'a> {
    Vertex(&'a Vector3<f64>),
    Reflected(Matrix3<f64>),
}

/// Clamped edge: the mid-edge normal is the prescribed unit normal ĝ itself (not an average
/// with the face normal), so II = (q_{i+1} + q_{i+2} − 2 q_i)·ĝ is linear in (A, B, C).
fn clamped_form(
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
    ghost: &Vector3<f64>,
) -> (f64, SVector<f64, 12>, SMatrix<f64, 12, 12>) {
    let g = ghost.normalize();
    let v = b + c - a * 2.0;
    let mut gradient = SVector::<f64, 12>::zeros();
    gradient.fixed_rows_mut::<3>(0).copy_from(&(g * -2.0));
    gradient.fixed_rows_mut::<3>(3).copy_from(&g);
    gradient.fixed_rows_mut::<3>(6).copy_from(&g);
    (v.dot(&g), gradient, SMatrix::zeros())
}

/// Reference data of one bending face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BendingReference {
    pub edges: [EdgeKind; 3],
    pub reference_ii: [f64; 3],
    /// Condensed quadratic form of the energy in ΔII.
    pub q: Matrix3<f64>,
}

/// Energy, gradient and Hessian over the 6-vertex stencil (18 DOF, unused entries zero).
#[derive(Debug, Clone, PartialEq)]
pub struct BendingEval {
    pub energy: f64,
    pub gradient: SVector<f64, 18>,
    pub hessian: Option<SMatrix<f64, 18, 18>>,
}

fn skew(u: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -u[2], u[1], u[2], 0.0, -u[0], -u[1], u[0], 0.0)
}

/// II of one edge and its derivatives with respect to (A, B, C, P) = (q_i, q_{i+1}, q_{i+2},
/// opposite vertex). For a mirrored ghost neighbour P is unused.
fn edge_form<const H: bool>(
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    c: &Vector3<f64>,
    neighbour: Neighbour,
) -> (f64, SVector<f64, 12>, SMatrix<f64, 12, 12>) {
    let e1 = b - a;
    let e2 = c - a;
    let p = match neighbour {
        Neighbour::Vertex(p) => *p,
        Neighbour::Reflected(_) => *a,
    };
    let f1 = b - c;
    let f2 = p - c;
    let v = b + c - a * 2.0;
    let nf = e1.cross(&e2);
    let ng = match &neighbour {
        Neighbour::Vertex(_) => f1.cross(&f2),
        Neighbour::Reflected(r) => r * nf,
    };
    let var = |k: usize, x: &Vector3<f64>| -> [HyperDual<9, H>; 3] {
        std::array::from_fn(|j| HyperDual::variable(3 * k + j, x[j]))
    };
    let (hv, hf, hg) = (var(0, &v), var(1, &nf), var(2, &ng));
    let s = dot(&hg, &hg).sqrt();
    let t = dot(&hf, &hf).sqrt();
    let phi = dot(&hv, &hg) / ((s * (s + dot(&hf, &hg) / t)) * 2.0).sqrt();

    // Jacobian of y = (v, N_f, N_g) with respect to x = (A, B, C, P), 3×3 blocks.
    let mut jac = SMatrix::<f64, 9, 12>::zeros();
    let id = Matrix3::identity();
    let mut put = |row: usize, col: usize, m: Matrix3<f64>| jac.fixed_view_mut::<3, 3>(3 * row, 3 * col).copy_from(&m);
    put(0, 0, -id * 2.0);
    put(0, 1, id);
    put(0, 2, id);
    put(1, 0, skew(&e2) - skew(&e1));
    put(1, 1, -skew(&e2));
    put(1, 2, skew(&e1));
    match &neighbour {
        Neighbour::Vertex(_) => {
            put(2, 1, -skew(&f2));
            put(2, 2, skew(&f2) - skew(&f1));
            put(2, 3, skew(&f1));
        }
        Neighbour::Reflected(r) => {
            put(2, 0, r * (skew(&e2) - skew(&e1)));
            put(2, 1, -r * skew(&e2));
            put(2, 2, r * skew(&e1));
        }
    }
    let grad_y = SVector::<f64, 9>::from_fn(|i, _| phi.g[i]);
    let hess_y = SMatrix::<f64, 9, 9>::from_fn(|i, j| phi.h[i][j]);
    let gradient = jac.transpose() * grad_y;
    if !H {
        return (phi.v, gradient, SMatrix::zeros());
    }
    let mut hessian = jac.transpose() * hess_y * jac;
    // Second derivatives of the bilinear normals: g·(u × w) has ∂²/∂u∂w = −[g]×.
    let mut add_bilinear = |g: Vector3<f64>, cu: [f64; 4], cw: [f64; 4]| {
        let k = skew(&g);
        for x in 0..4 {
            for y in 0..4 {
                let coef_uw = cu[x] * cw[y];
                let coef_wu = cw[x] * cu[y];
                if coef_uw != 0.0 || coef_wu != 0.0 {
                    let block = -k * coef_uw + k * coef_wu;
                    let mut view = hessian.fixed_view_mut::<3, 3>(3 * x, 3 * y);
                    view += block;
                }
            }
        }
    };
    let g_nf: Vector3<f64> = grad_y.fixed_rows::<3>(3).into();
    let g_ng: Vector3<f64> = grad_y.fixed_rows::<3>(6).into();
    match &neighbour {
        Neighbour::Vertex(_) => {
            add_bilinear(g_nf, [-1.0, 1.0, 0.0, 0.0], [-1.0, 0.0, 1.0, 0.0]);
            add_bilinear(g_ng, [0.0, 1.0, -1.0, 0.0], [0.0, 0.0, -1.0, 1.0]);
        }
        // N_g = R N_f: its bilinear second derivatives fold into those of N_f.
        Neighbour::Reflected(r) => {
            add_bilinear(g_nf + r.transpose() * g_ng, [-1.0, 1.0, 0.0, 0.0], [-1.0, 0.0, 1.0, 0.0])
        }
    }
    (phi.v, gradient, hessian)
}

impl BendingReference {
    /// Reference data from the reference stencil `x` (face vertices 0..3, opposite vertices
    /// 3..6), edge kinds and plane-stress Lamé moduli (α, β) of the bending law.
    pub fn new(x: &[Vector3<f64>; 6], edges: [EdgeKind; 3], thickness: f64, alpha: f64, beta: f64) -> Option<Self> {
        let e1 = x[1] - x[0];
        let e2 = x[2] - x[0];
        let abar = Matrix2::new(e1.dot(&e1), e1.dot(&e2), e1.dot(&e2), e2.dot(&e2));
        let abar_inv = abar.try_inverse()?;
        let area = 0.5 * abar.determinant().max(0.0).sqrt();
        let energy = |d: [f64; 3]| {
            let b = Matrix2::new(d[0] + d[1], d[0], d[0], d[0] + d[2]);
            let m = abar_inv * b;
            let tr = m.trace();
            thickness.powi(3) / 12.0 * area * (0.5 * alpha * tr * tr + beta * (m * m).trace())
        };
        let unit = |i: usize| std::array::from_fn(|k| if k == i { 1.0 } else { 0.0 });
        let mut q = Matrix3::from_fn(|i, j| {
            if i == j {
                2.0 * energy(unit(i))
            } else {
                let mut d: [f64; 3] = unit(i);
                d[j] = 1.0;
                energy(d) - energy(unit(i)) - energy(unit(j))
            }
        });
        for (i, kind) in edges.iter().enumerate() {
            if *kind == EdgeKind::Free {
                let pivot = q[(i, i)];
                if pivot > 1e-14 * q.norm() {
                    let col = q.column(i).into_owned();
                    q -= col * col.transpose() / pivot;
                }
                q.row_mut(i).fill(0.0);
                q.column_mut(i).fill(0.0);
            }
        }
        let mut r = BendingReference { edges, reference_ii: [0.0; 3], q };
        r.reference_ii = r.forms(x, false).map(|(v, _, _)| v);
        Some(r)
    }

    /// II of each edge with its gradient and Hessian over the 18 stencil coordinates.
    /// (The Hessians are zero unless `with_hessian`.)
    fn forms(&self, x: &[Vector3<f64>; 6], with_hessian: bool) -> [(f64, SVector<f64, 18>, SMatrix<f64, 18, 18>); 3] {
        std::array::from_fn(|i| {
            let (a, b, c) = (&x[i], &x[(i + 1) % 3], &x[(i + 2) % 3]);
            let general = |nb: Neighbour| {
                if with_hessian {
                    edge_form::<true>(a, b, c, nb)
                } else {
                    edge_form::<false>(a, b, c, nb)
                }
            };
            let (value, g12, h12) = match &self.edges[i] {
                EdgeKind::Interior => general(Neighbour::Vertex(&x[3 + i])),
                EdgeKind::Clamped { ghost } => clamped_form(a, b, c, ghost),
                EdgeKind::Mirror { plane_normal } => {
                    let m = plane_normal.normalize();
                    general(Neighbour::Reflected(Matrix3::identity() - m * m.transpose() * 2.0))
                }
                EdgeKind::Free => return (0.0, SVector::zeros(), SMatrix::zeros()),
            };
            // Stencil slot of local vertex k of edge i: A, B, C, P.
            let slot = |k: usize| if k < 3 { (i + k) % 3 } else { 3 + i };
            let mut g = SVector::<f64, 18>::zeros();
            let mut h = SMatrix::<f64, 18, 18>::zeros();
            for k in 0..4 {
                g.fixed_rows_mut::<3>(3 * slot(k)).copy_from(&g12.fixed_rows::<3>(3 * k));
                for l in (0..4).filter(|_| with_hessian) {
                    h.fixed_view_mut::<3, 3>(3 * slot(k), 3 * slot(l)).copy_from(&h12.fixed_view::<3, 3>(3 * k, 3 * l));
                }
            }
            (value, g, h)
        })
    }

    /// Energy, gradient and Hessian at the current stencil positions.
    pub fn evaluate(&self, x: &[Vector3<f64>; 6], with_hessian: bool) -> BendingEval {
        let forms = self.forms(x, with_hessian);
        let d = Vector3::from_fn(|i, _| forms[i].0 - self.reference_ii[i]);
        let qd = self.q * d;
        let mut gradient = SVector::<f64, 18>::zeros();
        for (i, form) in forms.iter().enumerate() {
            gradient += form.1 * qd[i];
        }
        let hessian = with_hessian.then(|| {
            let mut h = SMatrix::<f64, 18, 18>::zeros();
            for (i, fi) in forms.iter().enumerate() {
                h += fi.2 * qd[i];
                for (j, fj) in forms.iter().enumerate() {
                    let qij = self.q[(i, j)];
                    if qij != 0.0 {
                        h += fi.1 * fj.1.transpose() * qij;
                    }
                }
            }
            h
        });
        BendingEval { energy: 0.5 * d.dot(&qd), gradient, hessian }
    }
}
