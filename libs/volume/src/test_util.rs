//! Helpers shared by the unit tests.

use crate::{BinaryVolume, Geometry};

/// SplitMix64: a tiny deterministic generator, enough for test masks.
pub(crate) struct SplitMix(pub u64);

impl SplitMix {
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub(crate) fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A random mask with about `density` of its voxels set, never empty.
pub(crate) fn random_mask(g: Geometry, density: f64, seed: u64) -> BinaryVolume {
    let mut rng = SplitMix(seed);
    let mut m = BinaryVolume::filled(g, 0);
    for v in m.data_mut() {
        *v = (rng.next_f64() < density) as u8;
    }
    m.data_mut()[0] = 1;
    m
}

/// Runs `f` in a 1-thread and in a 4-thread rayon pool.
pub(crate) fn run_in_pools<R: Send>(f: impl Fn() -> R + Sync) -> (R, R) {
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let four = rayon::ThreadPoolBuilder::new().num_threads(4).build().unwrap();
    (one.install(&f), four.install(&f))
}
