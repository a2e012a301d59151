//! Separable Gaussian smoothing.
//!
//! Two kernel shapes ([`GaussianKernel`]): the Gaussian sampled at integer voxel offsets,
//! truncated at ⌈4σ⌉ voxels (so < 1e-4 of the mass is dropped), or the impulse response of
//! ITK's recursive Gaussian (what Greedy smooths with), truncated at ⌈6σ⌉. Either is
//! normalised to sum 1. At the grid boundary the edge voxel is replicated (index clamping),
//! so a constant volume stays exactly constant and no mass leaks out. Sums are taken in f64
//! in a fixed order per voxel: results do not depend on the thread count.

use crate::lines::map_lines;
use crate::Volume;

/// Width of the Gaussian, per axis (x, y, z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sigma {
    /// Standard deviation in mm (divided by each axis's spacing).
    Mm([f64; 3]),
    /// Standard deviation in voxels.
    Voxels([f64; 3]),
}

/// The shape of a smoothing kernel of standard deviation σ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GaussianKernel {
    /// exp(−d²/2σ²) at integer offsets d, truncated at ⌈4σ⌉.
    Sampled,
    /// The impulse response of `itk::RecursiveGaussianImageFilter` (zero order), which
    /// Greedy uses for its pyramid and its field smoothing: Deriche's fourth-order recursive
    /// approximation with Farnebäck & Westin's coefficients, whose response in closed form is
    /// h(d) = (a₁cos(w₁x) + b₁sin(w₁x))e^(l₁x) + (a₂cos(w₂x) + b₂sin(w₂x))e^(l₂x), x = |d|/σ.
    /// It has small negative lobes beyond ~4σ, so its variance is only 0.938σ² (0.935σ² at
    /// σ = 0.7): a Greedy `-s σ` smooths less than a sampled Gaussian of that σ. Truncated at
    /// ⌈6σ⌉ voxels, where the taps are within 6e-5 of ITK's and the variance within 0.5 %.
    ItkRecursive,
}

impl GaussianKernel {
    fn truncation_sigmas(self) -> f64 {
        match self {
            GaussianKernel::Sampled => 4.0,
            GaussianKernel::ItkRecursive => 6.0,
        }
    }

    /// The unnormalised tap at offset `d` voxels.
    fn tap(self, d: f64, sigma: f64) -> f64 {
        match self {
            GaussianKernel::Sampled => (-d * d / (2.0 * sigma * sigma)).exp(),
            GaussianKernel::ItkRecursive => {
                // Farnebäck & Westin (2006), Table 3, zero order, as ITK's literals.
                let [a1, b1, w1, l1] = [1.3530, 1.8151, 0.6681, -1.3932];
                let [a2, b2, w2, l2] = [-0.3531, 0.0902, 2.0787, -1.3732];
                let x = d.abs() / sigma;
                (a1 * (w1 * x).cos() + b1 * (w1 * x).sin()) * (l1 * x).exp()
                    + (a2 * (w2 * x).cos() + b2 * (w2 * x).sin()) * (l2 * x).exp()
            }
        }
    }
}

/// Values that can be smoothed: converted to f64 for the sums.
pub trait Smoothable: Copy + Send + Sync {
    fn to_f64(self) -> f64;
    fn from_f64(v: f64) -> Self;
}

impl Smoothable for f32 {
    fn to_f64(self) -> f64 {
        self as f64
    }
    fn from_f64(v: f64) -> Self {
        v as f32
    }
}

impl Smoothable for f64 {
    fn to_f64(self) -> f64 {
        self
    }
    fn from_f64(v: f64) -> Self {
        v
    }
}

/// Normalised half kernel `w[0..=r]` of `kernel` for σ in voxels, on a line of
/// `line_len` voxels; empty when σ is not a positive finite number or the line is trivial
/// (that axis is left unsmoothed). The radius is also capped at the line length, beyond
/// which replicated taps add nothing new.
pub fn half_kernel(kernel: GaussianKernel, sigma: f64, line_len: usize) -> Vec<f64> {
    if !(sigma.is_finite() && sigma > 0.0) || line_len < 2 {
        return Vec::new();
    }
    let radius = ((kernel.truncation_sigmas() * sigma).ceil() as usize).clamp(1, line_len);
    let mut w: Vec<f64> = (0..=radius).map(|d| kernel.tap(d as f64, sigma)).collect();
    let total = w[0] + 2.0 * w[1..].iter().sum::<f64>();
    w.iter_mut().for_each(|x| *x /= total);
    w
}

fn convolve_line<T: Smoothable>(input: &[T], output: &mut [T], w: &[f64]) {
    let last = input.len() as isize - 1;
    let at = |q: isize| input[q.clamp(0, last) as usize].to_f64();
    for (q, out) in output.iter_mut().enumerate() {
        let q = q as isize;
        let mut s = w[0] * at(q);
        for (d, &wd) in w.iter().enumerate().skip(1) {
            let d = d as isize;
            s += wd * (at(q - d) + at(q + d));
        }
        *out = T::from_f64(s);
    }
}

/// Gaussian smoothing of a volume (f32 grayscale or f64 fields), axis by axis, with the
/// sampled kernel. A σ that is zero, negative or not finite leaves its axis unsmoothed.
pub fn gaussian_smooth<T: Smoothable>(v: &Volume<T>, sigma: Sigma) -> Volume<T> {
    gaussian_smooth_with(v, sigma, GaussianKernel::Sampled)
}

/// [`gaussian_smooth`] with the given kernel shape.
pub fn gaussian_smooth_with<T: Smoothable>(v: &Volume<T>, sigma: Sigma, kernel: GaussianKernel) -> Volume<T> {
    let g = v.geometry();
    let sigma_voxels = match sigma {
        Sigma::Mm(s) => [s[0] / g.spacing.x, s[1] / g.spacing.y, s[2] / g.spacing.z],
        Sigma::Voxels(s) => s,
    };
    let mut data = v.data().to_vec();
    for (axis, &sigma_axis) in sigma_voxels.iter().enumerate() {
        let w = half_kernel(kernel, sigma_axis, g.dims[axis]);
        if !w.is_empty() {
            data = map_lines(&data, g.dims, axis, |i, o| convolve_line(i, o, &w));
        }
    }
    Volume::from_sized(g.clone(), data)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::run_in_pools;
    use crate::{Geometry, GrayVolume};

    #[test]
    fn itk_recursive_kernel_is_itks_impulse_response() {
        // SimpleITK 2.5.3 RecursiveGaussianImageFilter (zero order) on a unit impulse,
        // offsets 0..=7, at Greedy's default sigmas 1.7320508 and 0.7071068 voxels.
        let itk: [(f64, [f64; 8]); 2] = [
            (1.7320508, [0.2309849, 0.1955474, 0.1185573, 0.0515490, 0.0159664, 0.0034787, 0.0004944, -0.0001367]),
            (0.7071068, [0.5658295, 0.2081319, 0.0101009, -0.0005661, -0.0005375, -0.0000445, -0.0000008, 0.0000012]),
        ];
        for (sigma, want) in itk {
            let w = half_kernel(GaussianKernel::ItkRecursive, sigma, 100);
            assert_eq!(w.len(), (6.0 * sigma).ceil() as usize + 1);
            for (d, want_d) in want.iter().enumerate().take(w.len()) {
                assert!((w[d] - want_d).abs() < 6e-5, "sigma {sigma}, offset {d}: {} vs ITK {want_d}", w[d]);
            }
            // The negative lobes make its variance 0.935–0.938 σ², not σ² (sampled: 1.000 σ²).
            let variance = |w: &[f64]| 2.0 * w.iter().enumerate().map(|(d, x)| (d * d) as f64 * x).sum::<f64>();
            let ratio = variance(&w) / (sigma * sigma);
            assert!((0.93..0.942).contains(&ratio), "variance ratio {ratio}");
            let sampled = variance(&half_kernel(GaussianKernel::Sampled, sigma, 100)) / (sigma * sigma);
            assert!((sampled - 1.0).abs() < 3e-3, "sampled variance ratio {sampled}");
        }
    }

    #[test]
    fn impulse_gives_the_sampled_gaussian_with_anisotropic_sigma() {
        let g = Geometry::new([41, 31, 21], [0.5, 1.0, 2.0], [0.0; 3]).unwrap();
        let mut v = Volume::<f64>::filled(g, 0.0);
        *v.get_mut(20, 15, 10) = 1.0;
        // 2 mm in every axis: 4, 2 and 1 voxels.
        let s = gaussian_smooth(&v, Sigma::Mm([2.0; 3]));
        let total: f64 = s.data().iter().sum();
        assert!((total - 1.0).abs() < 1e-12, "mass {total}");
        let sig = [4.0f64, 2.0, 1.0];
        let norm = |s: f64| {
            let r = (4.0 * s).ceil() as i32;
            (-r..=r).map(|d| (-(d as f64).powi(2) / (2.0 * s * s)).exp()).sum::<f64>()
        };
        let expect = |d: [i32; 3]| -> f64 {
            (0..3).map(|a| (-(d[a] as f64).powi(2) / (2.0 * sig[a] * sig[a])).exp() / norm(sig[a])).product()
        };
        for d in [[0, 0, 0], [3, -1, 2], [-7, 4, -3], [16, 0, 0]] {
            let got = *s.get((20 + d[0]) as usize, (15 + d[1]) as usize, (10 + d[2]) as usize);
            assert!((got - expect(d)).abs() < 1e-12, "{d:?}: {got} vs {}", expect(d));
        }
        // Second moment along x ≈ σ² (4 voxels = 2 mm) for the truncated kernel.
        let var_x: f64 = (0..41).map(|i| (i as f64 - 20.0).powi(2) * s.get(i, 15, 10)).sum::<f64>()
            / (0..41).map(|i| *s.get(i, 15, 10)).sum::<f64>();
        assert!((var_x - 16.0).abs() < 0.02, "variance {var_x}");
    }

    #[test]
    fn constant_stays_constant_and_linear_stays_linear_inside() {
        let g = Geometry::new([12, 10, 8], [1.0, 0.7, 1.3], [0.0; 3]).unwrap();
        let c = GrayVolume::filled(g.clone(), 42.5);
        assert!(gaussian_smooth(&c, Sigma::Voxels([1.5, 2.0, 0.7])).data().iter().all(|&v| v == 42.5));
        let data = (0..g.len()).map(|n| g.ijk(n)[0] as f32 * 3.0).collect();
        let ramp = GrayVolume::from_vec(g, data).unwrap();
        let s = gaussian_smooth(&ramp, Sigma::Voxels([1.0, 0.0, 0.0]));
        // Symmetric kernel: a linear ramp is unchanged where the kernel fits (radius 4).
        assert!((*s.get(5, 3, 3) - 15.0).abs() < 1e-5);
        // At the edge the replicated 0s and the rising inside values average above 0.
        let edge = *s.get(0, 3, 3) as f64;
        let w = half_kernel(GaussianKernel::Sampled, 1.0, 12);
        let expect: f64 = (1..w.len()).map(|d| w[d] * 3.0 * d as f64).sum();
        assert!((edge - expect).abs() < 1e-5, "{edge} vs {expect}");
    }

    #[test]
    fn same_bits_with_one_and_four_threads() {
        let g = Geometry::new([17, 13, 11], [0.8, 1.0, 1.2], [0.0; 3]).unwrap();
        let data = (0..g.len()).map(|n| ((n * 2654435761) % 997) as f32).collect();
        let v = GrayVolume::from_vec(g, data).unwrap();
        let (a, b) = run_in_pools(|| gaussian_smooth(&v, Sigma::Mm([1.3, 0.9, 2.2])));
        let bits = |v: &GrayVolume| v.data().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
    }
}
