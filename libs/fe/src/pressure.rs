//! Uniform follower pressure on a linear triangle.
//!
//! The triangle's normal N = (x2 − x1) × (x3 − x1) points to the aortic side (DESIGN §3);
//! the pressure p acts on that side, so the force −p n dA lumps to f_a = −(p/6) N on each
//! vertex (exact for a uniform load on a linear triangle). Its load stiffness
//! ∂f_a/∂x_b = −(p/6) ∂N/∂x_b with ∂N/∂x1 = [x3 − x2]×, ∂N/∂x2 = [x1 − x3]×, ∂N/∂x3 = [x2 − x1]×
//! is not symmetric per element. Assembled over a surface it is symmetric except along free
//! edges, where the load is not conservative; FEBio keeps only the symmetric part (and Newton
//! then converges linearly: 8 iterations per step of a held closed valve against 2), valvetrack
//! keeps it whole (see `System::factorize`).

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

fn skew(u: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -u[2], u[1], u[2], 0.0, -u[0], -u[1], u[0], 0.0)
}

/// External nodal forces (3 vertices × 3 components).
pub fn pressure_force(p: f64, x: &[Vector3<f64>; 3]) -> SVector<f64, 9> {
    let n = (x[1] - x[0]).cross(&(x[2] - x[0]));
    let f = n * (-p / 6.0);
    SVector::<f64, 9>::from_fn(|i, _| f[i % 3])
}

/// Exact (non-symmetric) derivative ∂f/∂x of [`pressure_force`].
pub fn pressure_stiffness(p: f64, x: &[Vector3<f64>; 3]) -> SMatrix<f64, 9, 9> {
    let dn = [skew(&(x[2] - x[1])), skew(&(x[0] - x[2])), skew(&(x[1] - x[0]))];
    let mut k = SMatrix::<f64, 9, 9>::zeros();
    for a in 0..3 {
        for (b, d) in dn.iter().enumerate() {
            k.fixed_view_mut::<3, 3>(3 * a, 3 * b).copy_from(&(d * (-p / 6.0)));
        }
    }
    k
}
