//! Deterministic Gaussian noise: one ChaCha stream per fixed chunk of samples.
//!
//! A chunk's values depend only on (seed, domain, chunk index), so any split of the
//! chunks over threads gives the same bits.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

/// Separates the random streams of different uses of one seed (TEE speckle, CT noise).
#[derive(Debug, Clone, Copy)]
pub(crate) enum Domain {
    TeeScatterers = 1,
    CtNoise = 2,
}

fn chunk_rng(seed: u64, domain: Domain, chunk: usize) -> ChaCha8Rng {
    // The domain goes into the key, the chunk into the stream (2^64 streams per key).
    let key = seed ^ (domain as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let mut rng = ChaCha8Rng::seed_from_u64(key);
    rng.set_stream(chunk as u64);
    rng
}

/// `len` samples of N(0, 1), filled in chunks of `chunk_len`.
pub(crate) fn standard_normal(len: usize, chunk_len: usize, seed: u64, domain: Domain) -> Vec<f32> {
    let mut out = vec![0.0f32; len];
    out.par_chunks_mut(chunk_len.max(1)).enumerate().for_each(|(chunk, values)| {
        let mut rng = chunk_rng(seed, domain, chunk);
        for v in values.iter_mut() {
            *v = StandardNormal.sample(&mut rng);
        }
    });
    out
}

/// `len` circular complex Gaussian samples with E|z|² = 1 (real and imaginary parts
/// N(0, ½)), filled in chunks of `chunk_len`.
pub(crate) fn complex_normal(len: usize, chunk_len: usize, seed: u64, domain: Domain) -> Vec<[f32; 2]> {
    let mut out = vec![[0.0f32; 2]; len];
    let scale = std::f32::consts::FRAC_1_SQRT_2;
    out.par_chunks_mut(chunk_len.max(1)).enumerate().for_each(|(chunk, values)| {
        let mut rng = chunk_rng(seed, domain, chunk);
        for v in values.iter_mut() {
            let re: f32 = StandardNormal.sample(&mut rng);
            let im: f32 = StandardNormal.sample(&mut rng);
            *v = [re * scale, im * scale];
        }
    });
    out
}

/// Mean and standard deviation, summed per fixed chunk in f64 and combined in chunk
/// order: deterministic whatever the thread count.
pub(crate) fn mean_sd(values: &[f32]) -> (f64, f64) {
    if values.is_empty() {
        return (0.0, 0.0);
    }
    let partial: Vec<(f64, f64)> = values
        .par_chunks(1 << 14)
        .map(|c| c.iter().fold((0.0, 0.0), |(s, q), &v| (s + v as f64, q + (v as f64) * (v as f64))))
        .collect();
    let (sum, sq) = partial.iter().fold((0.0, 0.0), |(s, q), &(a, b)| (s + a, q + b));
    let n = values.len() as f64;
    let mean = sum / n;
    (mean, (sq / n - mean * mean).max(0.0).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_noise_has_unit_variance_and_depends_on_seed_and_domain() {
        let a = standard_normal(100_000, 4096, 7, Domain::CtNoise);
        let (m, sd) = mean_sd(&a);
        assert!(m.abs() < 0.02, "mean {m}");
        assert!((sd - 1.0).abs() < 0.02, "sd {sd}");
        assert_eq!(a, standard_normal(100_000, 4096, 7, Domain::CtNoise));
        assert_ne!(a, standard_normal(100_000, 4096, 8, Domain::CtNoise));
        assert_ne!(a[..4096], standard_normal(4096, 4096, 7, Domain::TeeScatterers)[..]);
        let z = complex_normal(100_000, 1000, 7, Domain::TeeScatterers);
        let power: f64 = z.iter().map(|c| (c[0] * c[0] + c[1] * c[1]) as f64).sum::<f64>() / z.len() as f64;
        assert!((power - 1.0).abs() < 0.02, "E|z|^2 = {power}");
    }
}
