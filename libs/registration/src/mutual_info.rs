//! Mutual information and normalised mutual information as Greedy defines them
//! (`-m MI`, `-m NMI`; `MultiComponentMutualInfoImageMetric`, GREEDY_NOTES §1.5):
//!
//! - each image of a pyramid level is binned by its own quantiles: the 1 % quantile → bin 1,
//!   the 99 % quantile → bin 127, linear (truncated) in between, values above → 127 and
//!   values below the 1 % quantile → bin 0, which is left out of the histogram;
//! - 128 × 128 joint histogram by partial-volume interpolation: a fixed voxel whose sample
//!   position falls in a moving cell adds each of the cell's 8 trilinear weights to the bin
//!   (fixed bin, bin of that corner); corners outside the moving grid go to the excluded bin 0,
//!   so the metric only counts the overlap;
//! - MI = Σ P log(P / (P_f P_m)); NMI (Studholme) = (Σ P_f log P_f + Σ P_m log P_m) / Σ P log P;
//! - the gradient is exact: ∂cost/∂H per bin, then the derivative of the trilinear weights
//!   with respect to the sample position.
//!
//! The cost is −MI or −NMI (lower is better). Histograms are accumulated in fixed blocks of
//! voxels, each block sequentially, and the blocks summed in order: the same bits for any
//! number of threads.

use nalgebra::Vector3;
use rayon::prelude::*;

/// Bins per image, as Greedy (bin 0 is the excluded "outside / below range" bin).
pub(crate) const BINS: usize = 128;
/// Voxels per histogram block (a block's histogram is 128 KB; ~64 blocks at 160³).
const BLOCK: usize = 1 << 16;
/// Lower and upper quantile of the binning.
const QUANTILES: (f64, f64) = (0.01, 0.99);

/// Greedy's 1 % and 99 % quantiles of an image's values, NaN left out (`None` when nothing
/// is left): the range its MI binning and its NCC noise level are taken from.
pub(crate) fn quantile_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let mut finite: Vec<f64> = values.filter(|v| !v.is_nan()).collect();
    if finite.is_empty() {
        return None;
    }
    let n = finite.len();
    // Greedy's heaps keep 1 + ⌊q·n⌋ extreme values and take the innermost of them.
    let lower_rank = ((QUANTILES.0 * n as f64) as usize).min(n - 1);
    let upper_rank = n - 1 - (((1.0 - QUANTILES.1) * n as f64) as usize).min(n - 1);
    let lo = *finite.select_nth_unstable_by(lower_rank, f64::total_cmp).1;
    let hi = *finite.select_nth_unstable_by(upper_rank, f64::total_cmp).1;
    Some((lo, hi))
}

/// Greedy's quantile binning of one image (see the module doc); NaN → bin 0.
pub(crate) fn quantile_bins(data: &[f64]) -> Vec<u8> {
    let Some((lo, hi)) = quantile_range(data.iter().copied()) else {
        return vec![0; data.len()];
    };
    let top = (BINS - 1) as f64;
    let scale = if hi > lo { (top - 1.0) / (hi - lo) } else { 0.0 };
    data.par_iter()
        .map(|&v| {
            if v.is_nan() || v < lo {
                0
            } else if v >= hi {
                (BINS - 1) as u8
            } else {
                (1.0 + (v - lo) * scale).min(top) as u8
            }
        })
        .collect()
}

/// A fixed sub-voxel offset of fixed voxel `n`, uniform in [−½, ½)³ voxels, from a hash of
/// the index (splitmix64): the same for every run and thread count. The affine MI samples the
/// moving image at A(x + jitter(x)), as Greedy's `-jitter` (Gaussian σ 0.5 there, drawn from a
/// clock-seeded generator): partial-volume MI has a kink (a spurious optimum) wherever the two
/// grids align, e.g. at the identity on equal grids, and scattered offsets smooth it away.
pub(crate) fn jitter(n: usize) -> Vector3<f64> {
    let mut z = (n as u64).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    let unit = |bits: u64| (bits & 0x1F_FFFF) as f64 / (1u64 << 21) as f64 - 0.5;
    Vector3::new(unit(z), unit(z >> 21), unit(z >> 42))
}

/// Which of the two metrics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Flavor {
    Mutual,
    Normalized,
}

/// A binned moving image on its grid.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BinnedMoving<'a> {
    pub dims: [usize; 3],
    pub bins: &'a [u8],
}

/// The 8 corners of the moving cell containing `p` (voxel units): their bins (0 outside
/// the grid) and, per corner, the trilinear weight and its gradient with respect to `p`.
#[inline]
fn corners(moving: &BinnedMoving, p: &Vector3<f64>) -> Option<[(u8, f64, Vector3<f64>); 8]> {
    let d = moving.dims;
    let floor = |v: f64| -> (isize, f64) {
        let f = v.floor();
        (f as isize, v - f)
    };
    let (i, fx) = floor(p.x);
    let (j, fy) = floor(p.y);
    let (k, fz) = floor(p.z);
    if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite())
        || i < -1
        || j < -1
        || k < -1
        || i >= d[0] as isize
        || j >= d[1] as isize
        || k >= d[2] as isize
    {
        return None;
    }
    let wx = [(1.0 - fx, -1.0), (fx, 1.0)];
    let wy = [(1.0 - fy, -1.0), (fy, 1.0)];
    let wz = [(1.0 - fz, -1.0), (fz, 1.0)];
    Some(std::array::from_fn(|c| {
        let (a, b, e) = (c & 1, (c >> 1) & 1, c >> 2);
        let (x, y, z) = (i + a as isize, j + b as isize, k + e as isize);
        let inside = x >= 0 && y >= 0 && z >= 0 && x < d[0] as isize && y < d[1] as isize && z < d[2] as isize;
        let bin = if inside { moving.bins[x as usize + d[0] * (y as usize + d[1] * z as usize)] } else { 0 };
        let ((ux, dx), (uy, dy), (uz, dz)) = (wx[a], wy[b], wz[e]);
        (bin, ux * uy * uz, Vector3::new(dx * uy * uz, ux * dy * uz, ux * uy * dz))
    }))
}

/// Cost (−MI or −NMI) and its gradient with respect to every sample position.
#[derive(Debug, Clone)]
pub(crate) struct MiEval {
    pub cost: f64,
    /// ∂cost/∂p(n) in voxel units of the moving grid (zero for voxels left out).
    pub gradient: Vec<Vector3<f64>>,
}

/// Evaluates the metric for fixed bins `fixed` (one per fixed voxel), moving samples at
/// `position(n)` (moving voxel units) and an optional 0/1 weight per fixed voxel.
pub(crate) fn evaluate_mi(
    flavor: Flavor,
    fixed: &[u8],
    moving: &BinnedMoving,
    position: impl Fn(usize) -> Vector3<f64> + Sync,
    mask: Option<&[f64]>,
) -> MiEval {
    let len = fixed.len();
    let weight = |n: usize| mask.map_or(1.0, |m| m[n]);
    let blocks: Vec<Vec<f64>> = (0..len.div_ceil(BLOCK))
        .into_par_iter()
        .map(|b| {
            let mut h = vec![0.0; BINS * BINS];
            let start = b * BLOCK;
            for (n, &fb) in fixed.iter().enumerate().take((start + BLOCK).min(len)).skip(start) {
                let (fb, w) = (fb as usize, weight(n));
                if fb == 0 || w == 0.0 {
                    continue;
                }
                let Some(cs) = corners(moving, &position(n)) else { continue };
                let row = &mut h[fb * BINS..][..BINS];
                for (mb, wc, _) in cs {
                    if mb != 0 {
                        row[mb as usize] += w * wc;
                    }
                }
            }
            h
        })
        .collect();
    let mut hist = vec![0.0; BINS * BINS];
    for h in &blocks {
        hist.iter_mut().zip(h).for_each(|(a, b)| *a += b);
    }
    drop(blocks);
    let Some((value, dcost_dh)) = histogram_derivative(flavor, &hist) else {
        return MiEval { cost: 0.0, gradient: vec![Vector3::zeros(); len] };
    };
    let gradient = (0..len)
        .into_par_iter()
        .with_min_len(1024)
        .map(|n| {
            let (fb, w) = (fixed[n] as usize, weight(n));
            if fb == 0 || w == 0.0 {
                return Vector3::zeros();
            }
            let Some(cs) = corners(moving, &position(n)) else { return Vector3::zeros() };
            let row = &dcost_dh[fb * BINS..][..BINS];
            let mut g = Vector3::zeros();
            for (mb, _, dw) in cs {
                if mb != 0 {
                    g += dw * row[mb as usize];
                }
            }
            g * w
        })
        .collect();
    MiEval { cost: -value, gradient }
}

/// The metric value of a joint count histogram (bins ≥ 1 only) and ∂(−value)/∂count per
/// bin; `None` when the histogram is empty.
fn histogram_derivative(flavor: Flavor, hist: &[f64]) -> Option<(f64, Vec<f64>)> {
    let total: f64 = hist.iter().sum();
    if total.is_nan() || total <= 0.0 {
        return None;
    }
    let p: Vec<f64> = hist.iter().map(|h| h / total).collect();
    let mut pf = [0.0; BINS];
    let mut pm = [0.0; BINS];
    for f in 0..BINS {
        for m in 0..BINS {
            pf[f] += p[f * BINS + m];
            pm[m] += p[f * BINS + m];
        }
    }
    let xlogx = |x: f64| if x > 0.0 { x * x.ln() } else { 0.0 };
    // dvalue/dP per bin (0 for empty bins, as Greedy: the one-sided derivative is infinite).
    let (value, dv_dp): (f64, Vec<f64>) = match flavor {
        Flavor::Mutual => {
            let mut value = 0.0;
            let d = (0..BINS * BINS)
                .map(|n| {
                    let (f, m) = (n / BINS, n % BINS);
                    if p[n] > 0.0 {
                        let q = (p[n] / (pf[f] * pm[m])).ln();
                        value += p[n] * q;
                        q - 1.0
                    } else {
                        0.0
                    }
                })
                .collect();
            (value, d)
        }
        Flavor::Normalized => {
            let hf: f64 = pf.iter().map(|&x| xlogx(x)).sum();
            let hm: f64 = pm.iter().map(|&x| xlogx(x)).sum();
            let hfm: f64 = p.iter().map(|&x| xlogx(x)).sum();
            if hfm == 0.0 {
                // One occupied bin: both images constant over the overlap; NMI = 2 by continuity.
                return Some((2.0, vec![0.0; BINS * BINS]));
            }
            let value = (hf + hm) / hfm;
            let d = (0..BINS * BINS)
                .map(|n| {
                    let (f, m) = (n / BINS, n % BINS);
                    if p[n] > 0.0 {
                        (2.0 + pf[f].ln() + pm[m].ln() - value * (p[n].ln() + 1.0)) / hfm
                    } else {
                        0.0
                    }
                })
                .collect();
            (value, d)
        }
    };
    // P = H / ΣH: ∂/∂H_b = (∂/∂P_b − Σ ∂/∂P · P) / ΣH; the cost is −value.
    let dot: f64 = dv_dp.iter().zip(&p).map(|(d, q)| d * q).sum();
    Some((value, dv_dp.iter().map(|d| -(d - dot) / total).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pattern(dims: [usize; 3], seed: f64) -> Vec<f64> {
        (0..dims[0] * dims[1] * dims[2])
            .map(|n| {
                let (i, j, k) = (n % dims[0], (n / dims[0]) % dims[1], n / (dims[0] * dims[1]));
                (i as f64 * 0.7 + seed).sin() + (j as f64 * 1.3 - seed).cos() * (k as f64 * 0.4 + 0.2 * seed).sin()
            })
            .collect()
    }

    /// Sample positions away from the voxel lattice (all 8 weights > 0), some near the border.
    fn positions(dims: [usize; 3]) -> Vec<Vector3<f64>> {
        (0..dims[0] * dims[1] * dims[2])
            .map(|n| {
                let (i, j, k) = (n % dims[0], (n / dims[0]) % dims[1], n / (dims[0] * dims[1]));
                let s = (n as f64 * 0.37).sin();
                Vector3::new(i as f64 * 0.97 + 0.31 + 0.1 * s, j as f64 * 1.02 - 0.27, k as f64 + 0.43 - 0.05 * s)
            })
            .collect()
    }

    #[test]
    fn quantile_binning_follows_greedy() {
        let data: Vec<f64> = (0..1000).map(|n| n as f64).collect();
        let b = quantile_bins(&data);
        // 1 % quantile = value 10 (rank ⌊0.01·1000⌋), 99 % = value 989.
        assert_eq!((b[9], b[10], b[11]), (0, 1, 1));
        assert_eq!((b[989], b[999]), (127, 127));
        assert_eq!(b[500], (1.0 + 490.0 * 126.0 / 979.0) as u8);
        assert!(b.windows(2).all(|w| w[0] <= w[1] || w[0] == 0));
        assert!(quantile_bins(&[3.0; 50]).iter().all(|&v| v == 127));
    }

    #[test]
    fn gradient_matches_finite_differences_of_the_positions() {
        let dims = [11, 9, 8];
        let len = dims.iter().product::<usize>();
        let fixed = quantile_bins(&pattern(dims, 0.0));
        let moving_bins = quantile_bins(&pattern(dims, 0.8).iter().map(|v| (2.0 * v).cos()).collect::<Vec<_>>());
        let moving = BinnedMoving { dims, bins: &moving_bins };
        let pos = positions(dims);
        let mask: Vec<f64> = (0..len).map(|n| if n % 5 == 0 { 0.0 } else { 1.0 }).collect();
        for flavor in [Flavor::Mutual, Flavor::Normalized] {
            for mask in [None, Some(mask.as_slice())] {
                let e = evaluate_mi(flavor, &fixed, &moving, |n| pos[n], mask);
                assert!(e.cost < 0.0, "{flavor:?}: cost {}", e.cost);
                let scale = e.gradient.iter().map(|g| g.amax()).fold(0.0, f64::max);
                for n in [3, 50, 101, 333, 500, 790] {
                    for axis in 0..3 {
                        let h = 1e-6;
                        let moved = |d: f64| {
                            let at = |m: usize| if m == n { pos[m] + Vector3::ith(axis, d) } else { pos[m] };
                            evaluate_mi(flavor, &fixed, &moving, at, mask).cost
                        };
                        let fd = (moved(h) - moved(-h)) / (2.0 * h);
                        let got = e.gradient[n][axis];
                        assert!(
                            (fd - got).abs() < 1e-5 * scale,
                            "{flavor:?} voxel {n} axis {axis}: analytic {got} vs finite difference {fd}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn mi_of_an_image_with_itself_is_its_entropy_and_nmi_is_two() {
        let dims = [10, 10, 10];
        let data = pattern(dims, 0.3);
        let bins = quantile_bins(&data);
        let moving = BinnedMoving { dims, bins: &bins };
        let grid = |n: usize| Vector3::new((n % 10) as f64, ((n / 10) % 10) as f64, (n / 100) as f64);
        let e = evaluate_mi(Flavor::Mutual, &bins, &moving, grid, None);
        // At voxel centres the histogram is diagonal: MI = H(F) over the bins ≥ 1.
        let mut counts = [0.0; BINS];
        bins.iter().filter(|&&b| b > 0).for_each(|&b| counts[b as usize] += 1.0);
        let total: f64 = counts.iter().sum();
        let entropy: f64 = counts.iter().filter(|&&c| c > 0.0).map(|c| -(c / total) * (c / total).ln()).sum();
        assert!((-e.cost - entropy).abs() < 1e-12, "MI {} vs entropy {entropy}", -e.cost);
        let nmi = evaluate_mi(Flavor::Normalized, &bins, &moving, grid, None);
        assert!((nmi.cost + 2.0).abs() < 1e-12, "NMI {}", -nmi.cost);
        // Half a voxel along x: each voxel splats ½ to its own bin and ½ to its +x neighbour's
        // (bin 0 beyond the last plane, left out); MI from that histogram directly.
        let half = |n: usize| grid(n) + Vector3::new(0.5, 0.0, 0.0);
        let mut h = vec![vec![0.0; BINS]; BINS];
        for n in 0..1000 {
            for (m, w) in [(n, 0.5), (n + 1, 0.5)] {
                if bins[n] > 0 && n % 10 + (m - n) < 10 && bins[m] > 0 {
                    h[bins[n] as usize][bins[m] as usize] += w;
                }
            }
        }
        let s: f64 = h.iter().flatten().sum();
        let pf: Vec<f64> = h.iter().map(|r| r.iter().sum::<f64>() / s).collect();
        let pm: Vec<f64> = (0..BINS).map(|m| h.iter().map(|r| r[m]).sum::<f64>() / s).collect();
        let mut want = 0.0;
        for f in 0..BINS {
            for m in 0..BINS {
                let p = h[f][m] / s;
                if p > 0.0 {
                    want += p * (p / (pf[f] * pm[m])).ln();
                }
            }
        }
        let got = -evaluate_mi(Flavor::Mutual, &bins, &moving, half, None).cost;
        assert!((got - want).abs() < 1e-12 && want < entropy, "MI {got} vs {want} (entropy {entropy})");
    }

    #[test]
    fn jitter_fills_the_cell_evenly() {
        let offsets: Vec<Vector3<f64>> = (0..20_000).map(jitter).collect();
        assert!(offsets.iter().all(|o| o.iter().all(|v| (-0.5..0.5).contains(v))));
        for axis in 0..3 {
            let mean = offsets.iter().map(|o| o[axis]).sum::<f64>() / 20_000.0;
            let var = offsets.iter().map(|o| o[axis].powi(2)).sum::<f64>() / 20_000.0;
            // Uniform on [−½, ½): mean 0, variance 1/12.
            assert!(mean.abs() < 0.01 && (var - 1.0 / 12.0).abs() < 0.003, "axis {axis}: {mean} {var}");
        }
        assert_eq!(jitter(17), jitter(17));
    }

    #[test]
    fn same_bits_with_one_and_two_threads() {
        let dims = [70, 60, 40];
        let fixed = quantile_bins(&pattern(dims, 0.1));
        let mb = quantile_bins(&pattern(dims, 0.6));
        let moving = BinnedMoving { dims, bins: &mb };
        let pos = positions(dims);
        let run = || evaluate_mi(Flavor::Normalized, &fixed, &moving, |n| pos[n], None);
        let pool = |n| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
        let (a, b) = (pool(1).install(run), pool(2).install(run));
        assert_eq!(a.cost.to_bits(), b.cost.to_bits());
        assert!(a.gradient.iter().zip(&b.gradient).all(|(x, y)| x.iter().zip(y.iter()).all(|(p, q)| p == q)));
        assert!(len_blocks(dims) > 2);
    }

    fn len_blocks(dims: [usize; 3]) -> usize {
        (dims[0] * dims[1] * dims[2]).div_ceil(BLOCK)
    }
}
