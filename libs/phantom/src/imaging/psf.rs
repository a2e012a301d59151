//! Separable Gaussian point-spread functions on the TEE beam-space (polar) grid.
//!
//! On a grid of (range, azimuth, elevation) the PSF of a focused beam is separable:
//! axial along range, lateral along each angle. The lateral width in angle is
//! σ_lat(r)/r, so each range sample gets its own angular kernel; a depth-dependent
//! lateral resolution costs nothing extra.

use rayon::prelude::*;

use super::sector::PolarGrid;

/// A value the passes can filter: real (power fields) or complex (echo fields).
pub(crate) trait Sample: Copy + Default + Send + Sync {
    /// self += w · s
    fn add_scaled(&mut self, w: f32, s: &Self);
}

impl Sample for f32 {
    #[inline]
    fn add_scaled(&mut self, w: f32, s: &Self) {
        *self += w * s;
    }
}

impl Sample for [f32; 2] {
    #[inline]
    fn add_scaled(&mut self, w: f32, s: &Self) {
        self[0] += w * s[0];
        self[1] += w * s[1];
    }
}

/// How a kernel is normalised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Norm {
    /// Σ w² = 1: white noise keeps its variance, so uniform speckle keeps its power.
    Energy,
    /// Σ w = 1: a local mean (for power fields).
    Mean,
}

/// Gaussian of standard deviation `sigma` samples, sampled at integer offsets over
/// ±ceil(3σ), normalised. σ ≤ 0 gives the identity kernel.
pub(crate) fn gaussian_kernel(sigma: f64, half: usize, norm: Norm) -> Vec<f32> {
    let mut w: Vec<f64> = (0..=2 * half)
        .map(|t| {
            let x = t as f64 - half as f64;
            if sigma > 0.0 {
                (-0.5 * (x / sigma).powi(2)).exp()
            } else if x == 0.0 {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    let total = match norm {
        Norm::Energy => w.iter().map(|v| v * v).sum::<f64>().sqrt(),
        Norm::Mean => w.iter().sum::<f64>(),
    };
    w.iter_mut().for_each(|v| *v /= total);
    w.into_iter().map(|v| v as f32).collect()
}

pub(crate) fn half_width(sigma: f64) -> usize {
    (3.0 * sigma.max(0.0)).ceil() as usize
}

/// One angular kernel per range sample, stored offset-major (`weights[t·nr + ir]`)
/// so the inner loop over range is contiguous. Per offset, the span of range samples
/// with a non-zero weight: wide kernels near the apex then cost nothing farther out.
pub(crate) struct AngularKernels {
    half: usize,
    nr: usize,
    weights: Vec<f32>,
    spans: Vec<(usize, usize)>,
}

impl AngularKernels {
    /// `sigma_samples[ir]`: the kernel width in angular samples at range sample `ir`.
    pub fn new(sigma_samples: &[f64], norm: Norm) -> Self {
        let nr = sigma_samples.len();
        let half = sigma_samples.iter().map(|&s| half_width(s)).max().unwrap_or(0);
        let taps = 2 * half + 1;
        let mut weights = vec![0.0f32; taps * nr];
        for (ir, &s) in sigma_samples.iter().enumerate() {
            for (t, w) in gaussian_kernel(s, half, norm).into_iter().enumerate() {
                weights[t * nr + ir] = w;
            }
        }
        let spans = (0..taps)
            .map(|t| {
                let row = &weights[t * nr..(t + 1) * nr];
                match (row.iter().position(|&w| w != 0.0), row.iter().rposition(|&w| w != 0.0)) {
                    (Some(lo), Some(hi)) => (lo, hi + 1),
                    _ => (0, 0),
                }
            })
            .collect();
        AngularKernels { half, nr, weights, spans }
    }

    fn taps(&self) -> usize {
        2 * self.half + 1
    }

    /// The range span with non-zero weights at offset `t`, and those weights.
    fn row(&self, t: usize) -> (std::ops::Range<usize>, &[f32]) {
        let (lo, hi) = self.spans[t];
        (lo..hi, &self.weights[t * self.nr + lo..t * self.nr + hi])
    }
}

/// Convolves every ray along range with `kernel` (zero beyond the ends).
pub(crate) fn convolve_range<S: Sample>(field: &[S], grid: &PolarGrid, kernel: &[f32]) -> Vec<S> {
    let half = kernel.len() / 2;
    let nr = grid.nr;
    let mut out = vec![S::default(); field.len()];
    out.par_chunks_mut(nr).zip(field.par_chunks(nr)).for_each(|(o, ray)| {
        for (ir, value) in o.iter_mut().enumerate() {
            let mut acc = S::default();
            for (t, &w) in kernel.iter().enumerate() {
                let src = ir as isize + t as isize - half as isize;
                if src >= 0 && (src as usize) < nr {
                    acc.add_scaled(w, &ray[src as usize]);
                }
            }
            *value = acc;
        }
    });
    out
}

/// Convolves along azimuth θ with a range-dependent kernel.
pub(crate) fn convolve_theta<S: Sample>(field: &[S], grid: &PolarGrid, kernels: &AngularKernels) -> Vec<S> {
    let (nr, nt) = (grid.nr, grid.ntheta);
    let slab = nr * nt;
    let mut out = vec![S::default(); field.len()];
    out.par_chunks_mut(slab).zip(field.par_chunks(slab)).for_each(|(o, input)| {
        for it in 0..nt {
            let dst = &mut o[it * nr..(it + 1) * nr];
            for t in 0..kernels.taps() {
                let src_t = it as isize + t as isize - kernels.half as isize;
                if src_t < 0 || src_t as usize >= nt {
                    continue;
                }
                let (span, w) = kernels.row(t);
                let src = &input[src_t as usize * nr..(src_t as usize + 1) * nr];
                accumulate(&mut dst[span.clone()], &src[span], w);
            }
        }
    });
    out
}

/// Convolves along elevation φ with a range-dependent kernel.
pub(crate) fn convolve_phi<S: Sample>(field: &[S], grid: &PolarGrid, kernels: &AngularKernels) -> Vec<S> {
    let (nr, nt, np) = (grid.nr, grid.ntheta, grid.nphi);
    let slab = nr * nt;
    let mut out = vec![S::default(); field.len()];
    out.par_chunks_mut(slab).enumerate().for_each(|(ip, o)| {
        for t in 0..kernels.taps() {
            let src_p = ip as isize + t as isize - kernels.half as isize;
            if src_p < 0 || src_p as usize >= np {
                continue;
            }
            let input = &field[src_p as usize * slab..(src_p as usize + 1) * slab];
            let (span, w) = kernels.row(t);
            for it in 0..nt {
                let row = it * nr;
                accumulate(&mut o[row + span.start..row + span.end], &input[row + span.start..row + span.end], w);
            }
        }
    });
    out
}

/// dst[ir] += w[ir] · src[ir] along a row of range samples.
fn accumulate<S: Sample>(dst: &mut [S], src: &[S], w: &[f32]) {
    for ((d, s), &w) in dst.iter_mut().zip(src).zip(w) {
        d.add_scaled(w, s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(nr: usize, nt: usize, np: usize) -> PolarGrid {
        PolarGrid { r0: 10.0, dr: 1.0, nr, theta0: -0.1, dtheta: 0.01, ntheta: nt, phi0: -0.1, dphi: 0.01, nphi: np }
    }

    #[test]
    fn kernels_are_normalised() {
        let e = gaussian_kernel(1.7, half_width(1.7), Norm::Energy);
        let m = gaussian_kernel(1.7, half_width(1.7), Norm::Mean);
        assert!((e.iter().map(|w| w * w).sum::<f32>() - 1.0).abs() < 1e-6);
        assert!((m.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert_eq!(gaussian_kernel(0.0, 2, Norm::Mean), vec![0.0, 0.0, 1.0, 0.0, 0.0]);
    }

    #[test]
    fn impulse_response_has_the_requested_width_per_axis() {
        // An impulse in the middle; a σ of 2 samples in θ, 1 in φ, 1.5 in range.
        let g = grid(31, 31, 31);
        let mut f = vec![[0.0f32; 2]; g.len()];
        f[15 + 31 * (15 + 31 * 15)] = [1.0, 0.0];
        let f = convolve_range(&f, &g, &gaussian_kernel(1.5, half_width(1.5), Norm::Mean));
        let f = convolve_theta(&f, &g, &AngularKernels::new(&[2.0; 31], Norm::Mean));
        let f = convolve_phi(&f, &g, &AngularKernels::new(&[1.0; 31], Norm::Mean));
        let second_moment = |axis: usize| {
            let mut s = 0.0f64;
            for ip in 0..31 {
                for it in 0..31 {
                    for ir in 0..31 {
                        let x = [ir, it, ip][axis] as f64 - 15.0;
                        s += f[ir + 31 * (it + 31 * ip)][0] as f64 * x * x;
                    }
                }
            }
            s.sqrt()
        };
        assert!((second_moment(0) - 1.5).abs() < 0.01, "{}", second_moment(0));
        assert!((second_moment(1) - 2.0).abs() < 0.02, "{}", second_moment(1));
        assert!((second_moment(2) - 1.0).abs() < 0.01, "{}", second_moment(2));
    }
}
