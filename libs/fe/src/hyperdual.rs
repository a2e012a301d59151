//! Second-order forward-mode differentiation over N variables: a value with its exact
//! gradient and Hessian. Used for the small scalar kernel of the bending element, whose
//! hand-derived Hessian would be long and error prone; the cost is O(N²) per operation.
//! With `H = false` only the gradient is propagated (O(N) per operation), for residual-only
//! evaluations.

use std::ops::{Add, Div, Mul, Neg, Sub};

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct HyperDual<const N: usize, const H: bool = true> {
    pub v: f64,
    pub g: [f64; N],
    pub h: [[f64; N]; N],
}

impl<const N: usize, const H: bool> HyperDual<N, H> {
    pub fn constant(v: f64) -> Self {
        HyperDual { v, g: [0.0; N], h: [[0.0; N]; N] }
    }

    /// The independent variable number `i` with value `v`.
    pub fn variable(i: usize, v: f64) -> Self {
        let mut d = Self::constant(v);
        d.g[i] = 1.0;
        d
    }

    /// f(self) given f, f' and f'' at self.v.
    fn chain(self, f: f64, df: f64, ddf: f64) -> Self {
        let mut r = Self::constant(f);
        for i in 0..N {
            r.g[i] = df * self.g[i];
            if H {
                for j in 0..N {
                    r.h[i][j] = df * self.h[i][j] + ddf * self.g[i] * self.g[j];
                }
            }
        }
        r
    }

    pub fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        self.chain(s, 0.5 / s, -0.25 / (s * self.v))
    }

    pub fn recip(self) -> Self {
        let r = 1.0 / self.v;
        self.chain(r, -r * r, 2.0 * r * r * r)
    }
}

impl<const N: usize, const H: bool> Add for HyperDual<N, H> {
    type Output = Self;
    fn add(mut self, o: Self) -> Self {
        self.v += o.v;
        for i in 0..N {
            self.g[i] += o.g[i];
            if H {
                for j in 0..N {
                    self.h[i][j] += o.h[i][j];
                }
            }
        }
        self
    }
}

impl<const N: usize, const H: bool> Neg for HyperDual<N, H> {
    type Output = Self;
    fn neg(self) -> Self {
        self * -1.0
    }
}

impl<const N: usize, const H: bool> Sub for HyperDual<N, H> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        self + (-o)
    }
}

impl<const N: usize, const H: bool> Mul<f64> for HyperDual<N, H> {
    type Output = Self;
    fn mul(mut self, s: f64) -> Self {
        self.v *= s;
        for i in 0..N {
            self.g[i] *= s;
            if H {
                for j in 0..N {
                    self.h[i][j] *= s;
                }
            }
        }
        self
    }
}

impl<const N: usize, const H: bool> Mul for HyperDual<N, H> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let mut r = Self::constant(self.v * o.v);
        for i in 0..N {
            r.g[i] = self.v * o.g[i] + o.v * self.g[i];
            if !H {
                continue;
            }
            for j in 0..N {
                r.h[i][j] = self.v * o.h[i][j] + o.v * self.h[i][j] + self.g[i] * o.g[j] + o.g[i] * self.g[j];
            }
        }
        r
    }
}

#[allow(clippy::suspicious_arithmetic_impl)] // a / b = a · (1/b)
impl<const N: usize, const H: bool> Div for HyperDual<N, H> {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        self * o.recip()
    }
}

/// Dot product of two 3-vectors of hyper-dual numbers.
pub(crate) fn dot<const N: usize, const H: bool>(
    a: &[HyperDual<N, H>; 3],
    b: &[HyperDual<N, H>; 3],
) -> HyperDual<N, H> {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_of_a_rational_function() {
        // f(x, y) = sqrt(x² + y) / (x y), at (1.3, 0.7).
        let (x0, y0) = (1.3, 0.7);
        let x = HyperDual::<2>::variable(0, x0);
        let y = HyperDual::<2>::variable(1, y0);
        let f = (x * x + y).sqrt() / (x * y);
        let fv = |x: f64, y: f64| (x * x + y).sqrt() / (x * y);
        assert!((f.v - fv(x0, y0)).abs() < 1e-15);
        let h = 1e-5;
        let fx = (fv(x0 + h, y0) - fv(x0 - h, y0)) / (2.0 * h);
        let fy = (fv(x0, y0 + h) - fv(x0, y0 - h)) / (2.0 * h);
        let fxy = (fv(x0 + h, y0 + h) - fv(x0 + h, y0 - h) - fv(x0 - h, y0 + h) + fv(x0 - h, y0 - h)) / (4.0 * h * h);
        let fxx = (fv(x0 + h, y0) - 2.0 * fv(x0, y0) + fv(x0 - h, y0)) / (h * h);
        assert!((f.g[0] - fx).abs() < 1e-8 && (f.g[1] - fy).abs() < 1e-8);
        assert!((f.h[0][1] - fxy).abs() < 1e-4 && (f.h[1][0] - fxy).abs() < 1e-4);
        assert!((f.h[0][0] - fxx).abs() < 1e-4);
        // Gradient-only mode gives the same value and gradient.
        let xg = HyperDual::<2, false>::variable(0, x0);
        let yg = HyperDual::<2, false>::variable(1, y0);
        let fg = (xg * xg + yg).sqrt() / (xg * yg);
        assert_eq!((fg.v, fg.g), (f.v, f.g));
        assert_eq!(fg.h, [[0.0; 2]; 2]);
    }
}
