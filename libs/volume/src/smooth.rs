//! Separable Gaussian smoothing.
//!
//! The kernel is sampled at integer voxel offsets, truncated at ⌈4σ⌉ voxels
//! (so < 1e-4 of the mass is dropped) and normalised to sum 1. At the grid
//! boundary the edge voxel is replicated (index clamping), so a constant volume
//! stays exactly constant and no mass leaks out. Sums are taken in f64 in a fixed
//! order per voxel: results do not depend on the thread count.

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

/// Kernel truncation in standard deviations.
const TRUNCATE_SIGMAS: f64 = 4.0;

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

/// Normalised half kernel `w[0..=r]` for σ in voxels; empty when σ is not a
/// positive finite number (that axis is left unsmoothed). The radius is also
/// capped at the line length, beyond which replicated taps add nothing new.
fn half_kernel(sigma: f64, line_len: usize) -> Vec<f64> {
    if !(sigma.is_finite() && sigma > 0.0) || line_len < 2 {
        return Vec::new();
    }
    let radius = ((TRUNCATE_SIGMAS * sigma).ceil() as usize).clamp(1, line_len);
    let mut w: Vec<f64> = (0..=radius).map(|d| (-(d as f64).powi(2) / (2.0 * sigma * sigma)).exp()).collect();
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

/// Gaussian smoothing of a volume (f32 grayscale or f64 fields), axis by axis.
/// A σ that is zero, negative or not finite leaves its axis unsmoothed.
pub fn gaussian_smooth<T: Smoothable>(v: &Volume<T>, sigma: Sigma) -> Volume<T> {
    let g = v.geometry();
    let sigma_voxels = match sigma {
        Sigma::Mm(s) => [s[0] / g.spacing.x, s[1] / g.spacing.y, s[2] / g.spacing.z],
        Sigma::Voxels(s) => s,
    };
    let mut data = v.data().to_vec();
    for (axis, &sigma_axis) in sigma_voxels.iter().enumerate() {
        let w = half_kernel(sigma_axis, g.dims[axis]);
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
        let w = half_kernel(1.0, 12);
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
