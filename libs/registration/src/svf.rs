//! Stationary velocity field operations in voxel units (GREEDY_NOTES §1.3): exponentiation
//! by scaling and squaring and the Lie bracket.

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

use crate::grid::{compose_into, Field};

/// `exp(u) = (Id + u)^(2^steps)` for the root `u` (Greedy's `vimg_exp`: `steps`
/// squarings `w ← w + w∘(Id + w)` from `w = u`, no division inside). Fields are
/// extended constantly beyond the border (see `grid::sample_field`).
pub(crate) fn exp_root(u: &[Vector3<f64>], dims: [usize; 3], steps: u32) -> Field {
    let (mut w, mut next) = (Vec::new(), Vec::new());
    exp_root_into(u, dims, steps, &mut w, &mut next);
    w
}

/// [`exp_root`] into `w` with `next` as the second buffer of the squarings (both kept by
/// the caller between calls, so no field is allocated per step or per iteration).
pub(crate) fn exp_root_into(u: &[Vector3<f64>], dims: [usize; 3], steps: u32, w: &mut Field, next: &mut Field) {
    w.clear();
    w.extend_from_slice(u);
    next.resize(u.len(), Vector3::zeros());
    for _ in 0..steps {
        compose_into(w, w, dims, next);
        std::mem::swap(w, next);
    }
}

/// Jacobian of a field (voxel units) at voxel `n` = (i, j, k) by central differences,
/// one-sided at the border (Greedy uses `itk::GradientImageFilter`: central, spacing ignored).
fn jacobian(u: &[Vector3<f64>], dims: [usize; 3], n: usize, c: [usize; 3]) -> Matrix3<f64> {
    let stride = [1, dims[0], dims[0] * dims[1]];
    let mut jac = Matrix3::zeros();
    for axis in 0..3 {
        if dims[axis] < 2 {
            continue;
        }
        let back = usize::from(c[axis] > 0);
        let ahead = usize::from(c[axis] + 1 < dims[axis]);
        let d = (u[n + ahead * stride[axis]] - u[n - back * stride[axis]]) / (back + ahead) as f64;
        jac.set_column(axis, &d);
    }
    jac
}

/// The Lie bracket `[u, v] = (Du) v − (Dv) u`, row by row (no index division per voxel).
#[cfg(test)]
pub(crate) fn lie_bracket(u: &[Vector3<f64>], v: &[Vector3<f64>], dims: [usize; 3]) -> Field {
    let mut out = vec![Vector3::zeros(); u.len()];
    out.par_chunks_mut(dims[0]).enumerate().for_each(|(row, o)| {
        let (j, k) = (row % dims[1], row / dims[1]);
        for (i, b) in o.iter_mut().enumerate() {
            let n = row * dims[0] + i;
            let c = [i, j, k];
            *b = jacobian(u, dims, n, c) * v[n] - jacobian(v, dims, n, c) * u[n];
        }
    });
    out
}

/// The `-svlb` update `out = u + v + ½ [u, v]` in one pass (no bracket field stored).
/// Interior voxels take a fast path with the same arithmetic as [`jacobian`] and nalgebra's
/// matrix–vector product (central differences `/ 2`, columns summed in axis order), so the
/// result has the same bits as the general path.
pub(crate) fn lie_bracket_update(u: &[Vector3<f64>], v: &[Vector3<f64>], dims: [usize; 3], out: &mut Field) {
    out.resize(u.len(), Vector3::zeros());
    let (nx, sy, sz) = (dims[0], dims[0], dims[0] * dims[1]);
    out.par_chunks_mut(nx).enumerate().for_each(|(row, o)| {
        let (j, k) = (row % dims[1], row / dims[1]);
        let inner_row = j > 0 && j + 1 < dims[1] && k > 0 && k + 1 < dims[2];
        for (i, b) in o.iter_mut().enumerate() {
            let n = row * nx + i;
            let bracket = if inner_row && i > 0 && i + 1 < nx {
                let d = |f: &[Vector3<f64>], s: usize| (f[n + s] - f[n - s]) / 2.0;
                let (un, vn) = (u[n], v[n]);
                let du_v = d(u, 1) * vn.x + d(u, sy) * vn.y + d(u, sz) * vn.z;
                let dv_u = d(v, 1) * un.x + d(v, sy) * un.y + d(v, sz) * un.z;
                du_v - dv_u
            } else {
                let c = [i, j, k];
                jacobian(u, dims, n, c) * v[n] - jacobian(v, dims, n, c) * u[n]
            };
            *b = u[n] + v[n] + bracket * 0.5;
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{ijk, index};

    fn field(dims: [usize; 3], f: impl Fn(f64, f64, f64) -> Vector3<f64>) -> Field {
        (0..dims[0] * dims[1] * dims[2])
            .map(|n| {
                let c = ijk(dims, n);
                f(c[0] as f64, c[1] as f64, c[2] as f64)
            })
            .collect()
    }

    #[test]
    fn exp_of_a_constant_root_is_the_scaled_translation() {
        let dims = [8, 7, 6];
        let u = field(dims, |_, _, _| Vector3::new(0.01, -0.02, 0.005));
        let w = exp_root(&u, dims, 6);
        assert!(w.iter().all(|v| (v - Vector3::new(0.64, -1.28, 0.32)).norm() < 1e-12));
    }

    #[test]
    fn exp_of_a_linear_root_approaches_the_matrix_exponential() {
        // u(x) = B x / 2^N: exp is x ↦ exp(B) x for a small linear field, away from the border.
        let dims = [21, 21, 21];
        let b = Matrix3::new(0.0, -0.1, 0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.05);
        let centre = Vector3::new(10.0, 10.0, 10.0);
        let steps = 8;
        let u = field(dims, |x, y, z| b * (Vector3::new(x, y, z) - centre) / f64::powi(2.0, steps));
        let w = exp_root(&u, dims, steps as u32);
        let e = b.exp() - Matrix3::identity();
        let n = index(dims, 13, 8, 11);
        let x = Vector3::new(13.0, 8.0, 11.0) - centre;
        assert!((w[n] - e * x).norm() < 1e-3, "{} vs {}", w[n], e * x);
    }

    #[test]
    fn fused_bracket_update_has_the_bits_of_the_general_formula() {
        let dims = [7, 6, 5];
        let u = field(dims, |x, y, z| Vector3::new((0.3 * x + y).sin(), (0.2 * z - x).cos(), (x * y * 0.1).sin()));
        let v = field(dims, |x, y, z| Vector3::new((y - 0.4 * z).cos(), (x + 0.7 * y).sin(), (0.5 * z).cos() * 0.3));
        let mut fused = Vec::new();
        lie_bracket_update(&u, &v, dims, &mut fused);
        let br = lie_bracket(&u, &v, dims);
        for n in 0..u.len() {
            let want = u[n] + v[n] + br[n] * 0.5;
            assert!(fused[n].iter().zip(want.iter()).all(|(a, b)| a.to_bits() == b.to_bits()), "voxel {n}");
        }
    }

    #[test]
    fn bracket_of_linear_fields_is_the_commutator() {
        let dims = [9, 9, 9];
        let a = Matrix3::new(0.1, 0.2, 0.0, -0.3, 0.0, 0.1, 0.0, 0.05, 0.2);
        let b = Matrix3::new(0.0, 0.1, -0.2, 0.1, 0.3, 0.0, 0.2, 0.0, -0.1);
        let u = field(dims, |x, y, z| a * Vector3::new(x, y, z));
        let v = field(dims, |x, y, z| b * Vector3::new(x, y, z));
        let br = lie_bracket(&u, &v, dims);
        // [Ax, Bx] = A B x − B A x, exact for linear fields also with one-sided differences.
        for n in [0, 100, 400, 728] {
            let c = ijk(dims, n);
            let x = Vector3::new(c[0] as f64, c[1] as f64, c[2] as f64);
            assert!((br[n] - (a * b - b * a) * x).norm() < 1e-12);
        }
    }
}
