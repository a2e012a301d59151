//! Image similarity metrics as costs to minimise, with their exact derivative with
//! respect to every sampled moving intensity.
//!
//! Both registrations sample the moving image `m(x) = M(p(x))` at fixed voxels x; the
//! derivative of the cost with respect to the sample position is then
//! `dcost_dm(x) · ∇M(p(x))`, so a metric only has to return `dcost_dm` (GREEDY_NOTES §1.5).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::grid::{box_sum_z_slice, box_sums, box_sums_xy_into, ordered_sum};
use crate::mutual_info::{quantile_range, Flavor};

/// The similarity metric.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// Mean squared difference over the fixed mask (Greedy `-m SSD`).
    Ssd,
    /// Greedy's NCC (`-m NCC r x r x r`): mean over the mask of the signed squared local
    /// correlation in (2r+1)³ windows; the cost is its negative (−1 … 1).
    Ncc { radius: [usize; 3] },
    /// Greedy's mutual information (`-m MI`): 128 quantile bins, partial-volume joint
    /// histogram over the overlap; the cost is −MI (see `mutual_info`).
    Mi,
    /// Greedy's normalised mutual information (`-m NMI`, Studholme: (H(F) + H(M)) / H(F, M),
    /// 1 … 2); the cost is −NMI.
    Nmi,
}

/// A metric of the sampled moving intensities (the derivative is `dcost_dm · ∇M`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum SampleMetric {
    Ssd,
    /// `noise`: per-voxel variances [fixed, moving] of the white noise whose expected effect
    /// the window variances include ([`ncc_noise_variance`]).
    Ncc {
        radius: [usize; 3],
        noise: [f64; 2],
    },
}

impl SampleMetric {
    /// The same metric with NCC's noise variances set (SSD has none).
    pub(crate) fn with_noise(self, noise: [f64; 2]) -> Self {
        match self {
            SampleMetric::Ncc { radius, .. } => SampleMetric::Ncc { radius, noise },
            SampleMetric::Ssd => SampleMetric::Ssd,
        }
    }
}

/// Greedy's `-noise` without the noise. Against 0/0 in flat windows Greedy adds white
/// Gaussian noise of sd σ = `factor` × (99th − 1st percentile of the image) to both NCC
/// images at every pyramid level (GREEDY_NOTES §1.4), seeded by `-seed` or the clock. For a
/// window of N voxels the expectation of its variance term is then
/// E[N Σ(f+e)² − (Σ(f+e))²] = N Σf² − (Σf)² + N(N−1)σ², while the covariance term keeps its
/// expectation (the two images' noise is independent). Adding N(N−1)σ² to the variances is
/// therefore Greedy's damping of near-flat windows — a window flat to within the noise gives
/// little force — with the same result on every run. On the full-size TEE phantom pair
/// (47 % of the voxels exactly 0 outside the sector, where the bare 1e-2 regulariser let
/// faint texture at a flat window's edge give the largest forces and so set the step
/// normalisation) the propagated segmentation's MSD went 1.88 → 1.81 mm (Greedy over three
/// seeds: 1.79–1.85). Greedy resamples the moving image's noise with the image at every
/// iteration (trilinear, which lowers its variance by up to 8×); here it counts in full.
/// Returns σ².
pub(crate) fn ncc_noise_variance(data: &[f32], factor: f64) -> f64 {
    if factor == 0.0 {
        return 0.0;
    }
    match quantile_range(data.iter().map(|&v| v as f64)) {
        Some((lo, hi)) => (factor * (hi - lo)).powi(2),
        None => 0.0,
    }
}

/// [`ncc_noise_variance`] of the fixed and the moving image when `metric` is NCC (Greedy
/// adds noise for NCC only), zeros otherwise.
pub(crate) fn ncc_noise_variances(metric: &Metric, factor: f64, fixed: &[f32], moving: &[f32]) -> [f64; 2] {
    match metric {
        Metric::Ncc { .. } => [ncc_noise_variance(fixed, factor), ncc_noise_variance(moving, factor)],
        _ => [0.0; 2],
    }
}

/// How a metric is evaluated: from moving samples, or from a partial-volume histogram of
/// the sample positions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum MetricKind {
    Samples(SampleMetric),
    Histogram(Flavor),
}

impl Metric {
    pub(crate) fn kind(&self) -> MetricKind {
        match *self {
            Metric::Ssd => MetricKind::Samples(SampleMetric::Ssd),
            Metric::Ncc { radius } => MetricKind::Samples(SampleMetric::Ncc { radius, noise: [0.0; 2] }),
            Metric::Mi => MetricKind::Histogram(Flavor::Mutual),
            Metric::Nmi => MetricKind::Histogram(Flavor::Normalized),
        }
    }
}

/// Variance regulariser of Greedy's NCC (`var + 1e-2`), avoids 0/0 in flat windows.
const NCC_VARIANCE_EPSILON: f64 = 1e-2;

/// A cost value and its derivative with respect to each moving sample.
#[cfg(test)]
#[derive(Debug, Clone)]
pub(crate) struct MetricEval {
    pub cost: f64,
    pub dcost_dm: Vec<f64>,
}

/// Buffers of the NCC evaluation, kept between evaluations: reusing them avoids mapping and
/// faulting in ~100 bytes per voxel of fresh memory at every iteration. One scratch serves
/// one fixed image (a pyramid level): the fixed image's window sums are computed at the
/// first evaluation and kept.
#[derive(Debug, Default)]
pub(crate) struct MetricScratch {
    /// Flat in-plane box sums: first of [m, m², fm], then of the coefficients. Free
    /// between evaluations: the deformable field smoothing borrows it (`buffer`).
    sums: Vec<f64>,
    /// Per window: the three adjoint coefficients.
    coefficients: Vec<[f64; 3]>,
    /// The fixed image's window sums [Σf, Σf²] for this radius (they do not change between
    /// evaluations; the same arithmetic as the moving channels, so the same bits as summing
    /// all five channels together).
    fixed_windows: Option<FixedWindows>,
}

/// Per voxel, the sums [Σf, Σf²] of the fixed image over the (2r+1)³ window centred there.
#[derive(Debug)]
struct FixedWindows {
    radius: [usize; 3],
    sums: Vec<[f64; 2]>,
}

impl MetricScratch {
    /// The flat buffer, for other work between evaluations (its contents are not kept).
    pub(crate) fn buffer(&mut self) -> &mut Vec<f64> {
        &mut self.sums
    }
}

/// Evaluates `metric` for fixed `f` and sampled moving `m` on a grid of `dims`;
/// `mask` (0/1 values) selects the voxels the cost averages over.
#[cfg(test)]
pub(crate) fn evaluate(
    metric: &SampleMetric,
    dims: [usize; 3],
    f: &[f64],
    m: &[f64],
    mask: Option<&[f64]>,
) -> MetricEval {
    let mut dcost_dm = Vec::new();
    let cost = evaluate_into(metric, dims, f, m, mask, &mut MetricScratch::default(), &mut dcost_dm);
    MetricEval { cost, dcost_dm }
}

/// [`evaluate`] with reused buffers: writes the derivative into `dcost_dm` (resized) and
/// returns the cost.
pub(crate) fn evaluate_into(
    metric: &SampleMetric,
    dims: [usize; 3],
    f: &[f64],
    m: &[f64],
    mask: Option<&[f64]>,
    scratch: &mut MetricScratch,
    dcost_dm: &mut Vec<f64>,
) -> f64 {
    match metric {
        SampleMetric::Ssd => ssd(f, m, mask, dcost_dm),
        SampleMetric::Ncc { radius, noise } => ncc(dims, f, m, mask, *radius, *noise, scratch, dcost_dm),
    }
}

fn mask_at(mask: Option<&[f64]>, n: usize) -> f64 {
    mask.map_or(1.0, |w| w[n])
}

fn ssd(f: &[f64], m: &[f64], mask: Option<&[f64]>, dcost_dm: &mut Vec<f64>) -> f64 {
    let [sum, count] = ordered_sum(f.len(), |n| {
        let w = mask_at(mask, n);
        [w * (f[n] - m[n]).powi(2), w]
    });
    dcost_dm.resize(f.len(), 0.0);
    if count <= 0.0 {
        dcost_dm.fill(0.0);
        return 0.0;
    }
    dcost_dm.par_iter_mut().enumerate().for_each(|(n, d)| *d = -2.0 * mask_at(mask, n) * (f[n] - m[n]) / count);
    sum / count
}

/// Greedy's NCC with the three-pass box-sum gradient: box sums of f, m, f², m², fm give
/// each window's statistics; per window the derivatives of ncc with respect to one
/// sample are `2(N q_fm f − N q_m m + Σm q_m − Σf q_fm)`; a box sum of those three
/// coefficients (the box filter is its own adjoint) collects all windows containing a voxel.
/// The z part of each box sum is fused with what consumes it, slice by slice, so neither
/// the full statistics nor the full adjoint sums are ever stored.
#[allow(clippy::too_many_arguments)]
fn ncc(
    dims: [usize; 3],
    f: &[f64],
    m: &[f64],
    mask: Option<&[f64]>,
    radius: [usize; 3],
    noise: [f64; 2],
    scratch: &mut MetricScratch,
    dcost_dm: &mut Vec<f64>,
) -> f64 {
    let len = f.len();
    let slice = dims[0] * dims[1];
    let n_win = radius.iter().map(|r| (2 * r + 1) as f64).product::<f64>();
    let [reg_f, reg_m] = noise.map(|v| NCC_VARIANCE_EPSILON + n_win * (n_win - 1.0) * v);
    let MetricScratch { sums, coefficients, fixed_windows } = scratch;
    let windows = match fixed_windows.take() {
        Some(w) if w.radius == radius && w.sums.len() == len => w,
        _ => FixedWindows { radius, sums: box_sums(dims, radius, |n| [f[n], f[n] * f[n]], sums) },
    };
    let fixed_sums = &*fixed_windows.insert(windows).sums;
    box_sums_xy_into(dims, radius, |n| [m[n], m[n] * m[n], f[n] * m[n]], sums);
    // Per window (z-slice by z-slice): ncc summed in voxel order, the mask count, and the
    // three adjoint coefficients (zero outside the mask).
    coefficients.resize(len, [0.0; 3]);
    let stats = &*sums;
    let slice_sums: Vec<[f64; 2]> = coefficients
        .par_chunks_mut(slice)
        .enumerate()
        .map_init(
            || vec![0.0; 3 * slice],
            |window, (k, coef)| {
                box_sum_z_slice(stats, dims, radius[2], k, window);
                let fixed = &fixed_sums[k * slice..][..slice];
                let mut acc = [0.0; 2];
                for (e, ((c, s), &[sf, sff])) in coef.iter_mut().zip(window.chunks_exact(3)).zip(fixed).enumerate() {
                    let w = mask_at(mask, k * slice + e);
                    if w == 0.0 {
                        *c = [0.0; 3];
                        continue;
                    }
                    let (sm, smm, sfm) = (s[0], s[1], s[2]);
                    let cov = n_win * sfm - sf * sm;
                    let var_f = n_win * sff - sf * sf + reg_f;
                    let var_m = n_win * smm - sm * sm + reg_m;
                    let q_fm = cov.abs() / (var_f * var_m);
                    let value = cov * q_fm;
                    let q_m = value / var_m;
                    *c = [n_win * q_fm, n_win * q_m, sm * q_m - sf * q_fm];
                    acc[0] += value;
                    acc[1] += w;
                }
                acc
            },
        )
        .collect();
    let [total, count] = slice_sums.iter().fold([0.0; 2], |a, s| [a[0] + s[0], a[1] + s[1]]);
    dcost_dm.resize(len, 0.0);
    if count <= 0.0 {
        dcost_dm.fill(0.0);
        return 0.0;
    }
    let coef = &*coefficients;
    box_sums_xy_into(dims, radius, |n| coef[n], sums);
    let adjoint = &*sums;
    dcost_dm.par_chunks_mut(slice).enumerate().for_each_init(
        || vec![0.0; 3 * slice],
        |z, (k, out)| {
            box_sum_z_slice(adjoint, dims, radius[2], k, z);
            for (e, (o, z)) in out.iter_mut().zip(z.chunks_exact(3)).enumerate() {
                let n = k * slice + e;
                *o = -2.0 * (z[0] * f[n] - z[1] * m[n] + z[2]) / count;
            }
        },
    );
    -total / count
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
    fn check_gradient(metric: SampleMetric, mask: Option<&[f64]>) {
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
        check_gradient(SampleMetric::Ssd, None);
        let mask: Vec<f64> = (0..504).map(|n| if n % 3 == 0 { 0.0 } else { 1.0 }).collect();
        check_gradient(SampleMetric::Ssd, Some(&mask));
    }

    #[test]
    fn ncc_gradient_matches_finite_differences_with_border_windows_and_mask() {
        check_gradient(SampleMetric::Ncc { radius: [2, 2, 2], noise: [0.0; 2] }, None);
        check_gradient(SampleMetric::Ncc { radius: [1, 2, 0], noise: [0.0; 2] }, None);
        let mask: Vec<f64> = (0..504).map(|n| if (n / 9) % 2 == 0 { 1.0 } else { 0.0 }).collect();
        check_gradient(SampleMetric::Ncc { radius: [2, 1, 1], noise: [0.0; 2] }, Some(&mask));
    }

    #[test]
    fn ncc_gradient_with_the_noise_regulariser_matches_finite_differences() {
        check_gradient(SampleMetric::Ncc { radius: [2, 2, 2], noise: [0.3, 0.7] }, None);
    }

    #[test]
    fn noise_variance_is_the_fraction_of_the_1_to_99_percent_range_squared() {
        // 0, 1, …, 1000: the 1st and 99th percentiles are 10 and 990.
        let data: Vec<f32> = (0..=1000).rev().map(|v| v as f32).collect();
        let v = ncc_noise_variance(&data, 0.001);
        assert!((v - 0.98f64.powi(2)).abs() < 1e-12, "{v}");
        assert_eq!(ncc_noise_variance(&data, 0.0), 0.0);
        assert_eq!(ncc_noise_variances(&Metric::Ssd, 0.001, &data, &data), [0.0; 2]);
    }

    /// Where the moving image is flat but for faint texture (1e-3 of elsewhere), NCC is
    /// scale-free: without noise the force there (dcost_dm × the moving image's gradient,
    /// here × its amplitude) is as large as in well-textured windows. With Greedy's noise
    /// level it is damped well below them, and the textured windows are barely touched.
    #[test]
    fn the_noise_regulariser_damps_near_flat_windows() {
        let dims = [16, 8, 8];
        let f = pattern(dims, 0.3);
        let texture = pattern(dims, 1.1);
        let amplitude = |n: usize| if n % dims[0] >= 8 { 1e-3 } else { 1.0 };
        let m: Vec<f64> = (0..f.len()).map(|n| amplitude(n) * texture[n]).collect();
        let largest_force = |e: &MetricEval, faint: bool| {
            (0..f.len())
                .filter(|&n| (amplitude(n) < 1.0) == faint)
                .map(|n| (e.dcost_dm[n] * amplitude(n)).abs())
                .fold(0.0, f64::max)
        };
        let bare = evaluate(&SampleMetric::Ncc { radius: [2; 3], noise: [0.0; 2] }, dims, &f, &m, None);
        let as_f32 = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
        let noise = ncc_noise_variances(&Metric::Ncc { radius: [2; 3] }, 0.001, &as_f32(&f), &as_f32(&m));
        let damped = evaluate(&SampleMetric::Ncc { radius: [2; 3], noise }, dims, &f, &m, None);
        let (bare_faint, bare_textured) = (largest_force(&bare, true), largest_force(&bare, false));
        let (damped_faint, damped_textured) = (largest_force(&damped, true), largest_force(&damped, false));
        assert!(bare_faint > 0.3 * bare_textured, "bare: faint {bare_faint}, textured {bare_textured}");
        assert!(damped_faint < 0.1 * damped_textured, "damped: faint {damped_faint}, textured {damped_textured}");
        assert!((damped_textured / bare_textured - 1.0).abs() < 0.01, "{damped_textured} vs {bare_textured}");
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
        let e = evaluate(&SampleMetric::Ncc { radius: [2; 3], noise: [0.0; 2] }, dims, &f, &m, Some(&mask));
        // Exactly −1 but for the 1e-2 variance regulariser (relative effect ≪ 1e-3 here).
        assert!((e.cost + 1.0).abs() < 1e-3, "cost {}", e.cost);
        let neg: Vec<f64> = f.iter().map(|v| -v).collect();
        let e2 = evaluate(&SampleMetric::Ncc { radius: [2; 3], noise: [0.0; 2] }, dims, &f, &neg, Some(&mask));
        assert!((e2.cost - 1.0).abs() < 1e-3, "anti-correlated cost {}", e2.cost);
        let s = evaluate(&SampleMetric::Ssd, dims, &f, &f, None);
        assert_eq!(s.cost, 0.0);
    }
}
