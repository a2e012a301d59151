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

use crate::hyperdual::HyperDual;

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
///
/// II = φ(y) with y = (v, N_f, N_g) (9 numbers) and φ = U (2A + 2W √(A/B))^{-1/2} in the four
/// quadratic forms U = v·N_g, W = N_f·N_g, A = N_g·N_g, B = N_f·N_f. The derivatives of the
/// scalar function of (U, W, A, B) come from 4-variable forward differentiation; those of the
/// quadratic forms are constant, so ∇²φ = Σ Φ_kl ∇q_k ∇q_lᵀ + Σ Φ_k ∇²q_k exactly.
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
    let forms = [v.dot(&ng), nf.dot(&ng), ng.dot(&ng), nf.dot(&nf)];
    let [u, w, big_a, big_b]: [HyperDual<4, H>; 4] = std::array::from_fn(|k| HyperDual::variable(k, forms[k]));
    let phi = u / ((big_a + w * (big_a / big_b).sqrt()) * 2.0).sqrt();

    // Gradients of the quadratic forms over y = (v, N_f, N_g), as the columns of gq.
    let mut gq = SMatrix::<f64, 9, 4>::zeros();
    gq.fixed_view_mut::<3, 1>(0, 0).copy_from(&ng);
    gq.fixed_view_mut::<3, 1>(6, 0).copy_from(&v);
    gq.fixed_view_mut::<3, 1>(3, 1).copy_from(&ng);
    gq.fixed_view_mut::<3, 1>(6, 1).copy_from(&nf);
    gq.fixed_view_mut::<3, 1>(6, 2).copy_from(&(ng * 2.0));
    gq.fixed_view_mut::<3, 1>(3, 3).copy_from(&(nf * 2.0));
    let phi_q = nalgebra::Vector4::from_fn(|k, _| phi.g[k]);
    let grad_y = gq * phi_q;

    // Jacobian of y with respect to x = (A, B, C, P), 3×3 blocks.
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
    let gradient = jac.transpose() * grad_y;
    if !H {
        return (phi.v, gradient, SMatrix::zeros());
    }
    let phi_qq = nalgebra::Matrix4::from_fn(|k, l| phi.h[k][l]);
    let mut hess_y = gq * phi_qq * gq.transpose();
    // Constant second derivatives of the quadratic forms.
    for k in 0..3 {
        hess_y[(k, 6 + k)] += phi.g[0];
        hess_y[(6 + k, k)] += phi.g[0];
        hess_y[(3 + k, 6 + k)] += phi.g[1];
        hess_y[(6 + k, 3 + k)] += phi.g[1];
        hess_y[(6 + k, 6 + k)] += 2.0 * phi.g[2];
        hess_y[(3 + k, 3 + k)] += 2.0 * phi.g[3];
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

/// II of one edge with its derivatives over the edge's four stencil slots.
struct EdgeTerms {
    value: f64,
    gradient: SVector<f64, 12>,
    hessian: SMatrix<f64, 12, 12>,
    /// Stencil slot of local vertex k = A, B, C, P.
    slots: [usize; 4],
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
        r.reference_ii = std::array::from_fn(|i| r.edge(i, x, false).map_or(0.0, |e| e.value));
        Some(r)
    }

    /// II of edge i with its derivatives (`None` for a free edge, whose II is condensed out).
    /// The Hessian is zero unless `with_hessian`.
    fn edge(&self, i: usize, x: &[Vector3<f64>; 6], with_hessian: bool) -> Option<EdgeTerms> {
        let (a, b, c) = (&x[i], &x[(i + 1) % 3], &x[(i + 2) % 3]);
        let general = |nb: Neighbour| {
            if with_hessian {
                edge_form::<true>(a, b, c, nb)
            } else {
                edge_form::<false>(a, b, c, nb)
            }
        };
        let (value, gradient, hessian) = match &self.edges[i] {
            EdgeKind::Interior => general(Neighbour::Vertex(&x[3 + i])),
            EdgeKind::Clamped { ghost } => clamped_form(a, b, c, ghost),
            EdgeKind::Mirror { plane_normal } => {
                let m = plane_normal.normalize();
                general(Neighbour::Reflected(Matrix3::identity() - m * m.transpose() * 2.0))
            }
            EdgeKind::Free => return None,
        };
        Some(EdgeTerms { value, gradient, hessian, slots: [i, (i + 1) % 3, (i + 2) % 3, 3 + i] })
    }

    /// Energy, gradient and Hessian at the current stencil positions:
    /// ∇W = Σ_i (QΔII)_i ∇II_i, ∇²W = Σ_i (QΔII)_i ∇²II_i + G Q Gᵀ with G = [∇II_0 ∇II_1 ∇II_2].
    pub fn evaluate(&self, x: &[Vector3<f64>; 6], with_hessian: bool) -> BendingEval {
        let edges: [Option<EdgeTerms>; 3] = std::array::from_fn(|i| self.edge(i, x, with_hessian));
        let d = Vector3::from_fn(|i, _| edges[i].as_ref().map_or(0.0, |e| e.value) - self.reference_ii[i]);
        let qd = self.q * d;
        // G: the gradients of II scattered to the 18 stencil coordinates.
        let mut g = SMatrix::<f64, 18, 3>::zeros();
        for (i, e) in edges.iter().enumerate() {
            if let Some(e) = e {
                for (k, &slot) in e.slots.iter().enumerate() {
                    g.fixed_view_mut::<3, 1>(3 * slot, i).copy_from(&e.gradient.fixed_rows::<3>(3 * k));
                }
            }
        }
        let gradient = g * qd;
        let hessian = with_hessian.then(|| {
            let mut h = g * self.q * g.transpose();
            for (i, e) in edges.iter().enumerate() {
                let Some(e) = e else { continue };
                for (k, &sk) in e.slots.iter().enumerate() {
                    for (l, &sl) in e.slots.iter().enumerate() {
                        let mut view = h.fixed_view_mut::<3, 3>(3 * sk, 3 * sl);
                        view += e.hessian.fixed_view::<3, 3>(3 * k, 3 * l) * qd[i];
                    }
                }
            }
            h
        });
        BendingEval { energy: 0.5 * d.dot(&qd), gradient, hessian }
    }
}
