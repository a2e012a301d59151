//! Image similarity metrics as costs to minimise, with their exact derivative with
//! respect to every sampled moving intensity.
//!
//! Both registrations sample the moving image `m(x) = M(p(x))` at fixed voxels x; the
//! derivative of the cost with respect to the sample position is then
//! `dcost_dm(x) · ∇M(p(x))`, so a metric only has to return `dcost_dm` (GREEDY_NOTES §1.5).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::grid::{box_sums, ordered_sum};

/// The similarity metric.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// Mean squared difference over the fixed mask (Greedy `-m SSD`).
    Ssd,
    /// Greedy's NCC (`-m NCC r x r x r`): mean over the mask of the signed squared local
    /// correlation in (2r+1)³ windows; the cost is its negative (−1 … 1).
    Ncc { radius: [usize; 3] },
}

/// Variance regulariser of Greedy's NCC (`var + 1e-2`), avoids 0/0 in flat windows.
const NCC_VARIANCE_EPSILON: f64 = 1e-2;

/// A cost value and its derivative with respect to each moving sample.
#[derive(Debug, Clone)]
pub(crate) struct MetricEval {
    pub cost: f64,
    pub dcost_dm: Vec<f64>,
}

/// Evaluates `metric` for fixed `f` and sampled moving `m` on a grid of `dims`;
/// `mask` (0/1 values) selects the voxels the cost averages over.
pub(crate) fn evaluate(metric: &Metric, dims: [usize; 3], f: &[f64], m: &[f64], mask: Option<&[f64]>) -> MetricEval {
    match metric {
        Metric::Ssd => ssd(f, m, mask),
        Metric::Ncc { radius } => ncc(dims, f, m, mask, *radius),
    }
}

fn mask_at(mask: Option<&[f64]>, n: usize) -> f64 {
    mask.map_or(1.0, |w| w[n])
}

fn ssd(f: &[f64], m: &[f64], mask: Option<&[f64]>) -> MetricEval {
    let [sum, count] = ordered_sum(f.len(), |n| {
        let w = mask_at(mask, n);
        [w * (f[n] - m[n]).powi(2), w]
    });
    if count <= 0.0 {
        return MetricEval { cost: 0.0, dcost_dm: vec![0.0; f.len()] };
    }
    let dcost_dm = (0..f.len()).into_par_iter().map(|n| -2.0 * mask_at(mask, n) * (f[n] - m[n]) / count).collect();
    MetricEval { cost: sum / count, dcost_dm }
}

/// Greedy's NCC with the three-pass box-sum gradient: box sums of f, m, f², m², fm give
/// each window's statistics; per window the derivatives of ncc with respect to one
/// sample are `2(N q_fm f − N q_m m + Σm q_m − Σf q_fm)`; a box sum of those three
/// coefficients (the box filter is its own adjoint) collects all windows containing a voxel.
fn ncc(dims: [usize; 3], f: &[f64], m: &[f64], mask: Option<&[f64]>, radius: [usize; 3]) -> MetricEval {
    let len = f.len();
    let n_win = radius.iter().map(|r| (2 * r + 1) as f64).product::<f64>();
    let sums = box_sums(dims, radius, |n| [f[n], m[n], f[n] * f[n], m[n] * m[n], f[n] * m[n]]);
    // Per window: ncc and the three adjoint coefficients (zero outside the mask); cheap
    // enough to evaluate twice rather than store.
    let window = |n: usize| -> [f64; 4] {
        let w = mask_at(mask, n);
        if w == 0.0 {
            return [0.0; 4];
        }
        let [sf, sm, sff, smm, sfm] = sums[n];
        let cov = n_win * sfm - sf * sm;
        let var_f = n_win * sff - sf * sf + NCC_VARIANCE_EPSILON;
        let var_m = n_win * smm - sm * sm + NCC_VARIANCE_EPSILON;
        let q_fm = cov.abs() / (var_f * var_m);
        let value = cov * q_fm;
        let q_m = value / var_m;
        [value, n_win * q_fm, n_win * q_m, sm * q_m - sf * q_fm]
    };
    let [total, count] = ordered_sum(len, |n| [window(n)[0], mask_at(mask, n)]);
    if count <= 0.0 {
        return MetricEval { cost: 0.0, dcost_dm: vec![0.0; len] };
    }
    let z = box_sums(dims, radius, |n| {
        let [_, a, b, c] = window(n);
        [a, b, c]
    });
    drop(sums);
    let dcost_dm =
        (0..len).into_par_iter().map(|n| -2.0 * (z[n][0] * f[n] - z[n][1] * m[n] + z[n][2]) / count).collect();
    MetricEval { cost: -total / count, dcost_dm }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pattern(dims: [usize; 3], seed: f64) -> Vec<f64> {
        (0..dims[0] * dims[1] * dims[2])
            .map(|n| {
                let (i, j, k) = (n % dims[0], (n / dims[0]) % dims[1], n / (dims[0] * dims[1]));
                ((i as f64 * 0.7 + seed).sin() + (j as f64 * 1.3 - seed).cos() * (k as f64 * 0.4 + 0.2 * seed).sin())
                    * 3.0
            })
            .collect()
    }

    /// Central finite differences of the cost with respect to single samples.
    fn check_gradient(metric: Metric, mask: Option<&[f64]>) {
        let dims = [9, 8, 7];
        let f = pattern(dims, 0.0);
        let m = pattern(dims, 0.9);
        let e = evaluate(&metric, dims, &f, &m, mask);
        let h = 1e-5;
        for n in [0, 5, 77, 200, 311, 503] {
            let mut mp = m.clone();
            mp[n] += h;
            let mut mm = m.clone();
            mm[n] -= h;
            let fd =
                (evaluate(&metric, dims, &f, &mp, mask).cost - evaluate(&metric, dims, &f, &mm, mask).cost) / (2.0 * h);
            let scale = e.dcost_dm.iter().map(|v| v.abs()).fold(0.0, f64::max);
            assert!(
                (fd - e.dcost_dm[n]).abs() < 1e-6 * scale.max(1e-12),
                "{metric:?} voxel {n}: analytic {} vs finite difference {fd}",
                e.dcost_dm[n]
            );
        }
    }

    #[test]
    fn ssd_gradient_matches_finite_differences() {
        check_gradient(Metric::Ssd, None);
        let mask: Vec<f64> = (0..504).map(|n| if n % 3 == 0 { 0.0 } else { 1.0 }).collect();
        check_gradient(Metric::Ssd, Some(&mask));
    }

    #[test]
    fn ncc_gradient_matches_finite_differences_with_border_windows_and_mask() {
        check_gradient(Metric::Ncc { radius: [2, 2, 2] }, None);
        check_gradient(Metric::Ncc { radius: [1, 2, 0] }, None);
        let mask: Vec<f64> = (0..504).map(|n| if (n / 9) % 2 == 0 { 1.0 } else { 0.0 }).collect();
        check_gradient(Metric::Ncc { radius: [2, 1, 1] }, Some(&mask));
    }

    #[test]
    fn ncc_of_an_affine_intensity_map_is_minus_one_inside() {
        let dims = [10, 10, 10];
        let f = pattern(dims, 0.3);
        let m: Vec<f64> = f.iter().map(|v| 4.0 * v - 2.0).collect();
        // A mask away from the border: every window full.
        let mask: Vec<f64> = (0..1000)
            .map(|n| {
                let c = [n % 10, (n / 10) % 10, n / 100];
                if c.iter().all(|&x| (2..8).contains(&x)) {
                    1.0
                } else {
                    0.0
                }
            })
            .collect();
        let e = evaluate(&Metric::Ncc { radius: [2; 3] }, dims, &f, &m, Some(&mask));
        // Exactly −1 but for the 1e-2 variance regulariser (relative effect ≪ 1e-3 here).
        assert!((e.cost + 1.0).abs() < 1e-3, "cost {}", e.cost);
        let neg: Vec<f64> = f.iter().map(|v| -v).collect();
        let e2 = evaluate(&Metric::Ncc { radius: [2; 3] }, dims, &f, &neg, Some(&mask));
        assert!((e2.cost - 1.0).abs() < 1e-3, "anti-correlated cost {}", e2.cost);
        let s = evaluate(&Metric::Ssd, dims, &f, &f, None);
        assert_eq!(s.cost, 0.0);
    }
}
