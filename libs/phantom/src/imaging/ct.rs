//! CT-like rendering: a retrospectively gated, contrast-enhanced TAVR-type scan.
//!
//! HU = Σ tissue fraction × tissue HU + blood fraction × blood HU, averaged over the
//! sub-frames of the gantry's temporal window (motion blur), then the system PSF
//! (Gaussian, σ per axis in mm), then reconstruction noise: white Gaussian noise
//! smoothed with σ ≈ 0.5–1 voxel (CT noise is spatially correlated) and rescaled so
//! its measured SD over the volume equals the target. Values are rounded to whole HU
//! and clamped to the int16 range, so they survive int16 storage exactly.

use rayon::prelude::*;
use vt_volume::{gaussian_smooth, Geometry, GrayVolume, Sigma};

use super::noise::{mean_sd, standard_normal, Domain};
use super::sampling::sample_tissue_mean;
use super::{check_range, ImagingError};
use crate::anatomy::Anatomy;

/// Noise chunk length: one ChaCha stream per 4096 voxels.
const NOISE_CHUNK: usize = 4096;

/// Parameters of the CT appearance (PHANTOM.md §3.2). All intensities in HU.
#[derive(Debug, Clone, PartialEq)]
pub struct CtParams {
    /// Contrast-enhanced blood pool. Default 400.
    pub blood_hu: f64,
    /// True leaflet tissue (partial volume makes it look 100–250). Default 70.
    pub leaflet_hu: f64,
    /// Root wall. Default 115.
    pub wall_hu: f64,
    /// Myocardium / surrounding soft tissue. Default 125.
    pub myocardium_hu: f64,
    /// Periaortic fat. Default −100.
    pub fat_hu: f64,
    /// System PSF σ per grid axis, mm. Default [0.3, 0.3, 0.4].
    pub psf_sigma_mm: [f64; 3],
    /// Target noise SD, HU. Default 30 (adult); [`CtParams::pediatric`] uses 45.
    pub noise_sd_hu: f64,
    /// σ of the noise correlation filter, voxels. Default 0.75.
    pub noise_correlation_voxels: f64,
}

impl Default for CtParams {
    fn default() -> Self {
        CtParams {
            blood_hu: 400.0,
            leaflet_hu: 70.0,
            wall_hu: 115.0,
            myocardium_hu: 125.0,
            fat_hu: -100.0,
            psf_sigma_mm: [0.3, 0.3, 0.4],
            noise_sd_hu: 30.0,
            noise_correlation_voxels: 0.75,
        }
    }
}

impl CtParams {
    /// Adult defaults (noise SD 30 HU).
    pub fn adult() -> Self {
        CtParams::default()
    }

    /// Low-dose pediatric scan: noise SD 45 HU (range 30–60).
    pub fn pediatric() -> Self {
        CtParams { noise_sd_hu: 45.0, ..CtParams::default() }
    }

    fn validate(&self) -> Result<(), ImagingError> {
        for (name, v) in [
            ("blood_hu", self.blood_hu),
            ("leaflet_hu", self.leaflet_hu),
            ("wall_hu", self.wall_hu),
            ("myocardium_hu", self.myocardium_hu),
            ("fat_hu", self.fat_hu),
        ] {
            check_range(name, v, -1024.0, 4000.0, "HU in −1024..4000")?;
        }
        for &s in &self.psf_sigma_mm {
            check_range("psf_sigma_mm", s, 0.0, 10.0, "σ in mm, 0..10")?;
        }
        check_range("noise_sd_hu", self.noise_sd_hu, 0.0, 1000.0, "an SD in HU, 0..1000")?;
        check_range("noise_correlation_voxels", self.noise_correlation_voxels, 0.0, 10.0, "σ in voxels, 0..10")
    }
}

/// A CT-like image in HU (whole numbers; store as int16). `anatomies` are sub-frames
/// of the phantom trajectory over the temporal window, in time order; their tissue
/// fractions are averaged (motion blur). One anatomy gives a motion-free frame.
/// Same `seed` → same bits on any number of threads.
pub fn render_ct(
    anatomies: &[&dyn Anatomy],
    grid: &Geometry,
    params: &CtParams,
    seed: u64,
) -> Result<GrayVolume, ImagingError> {
    params.validate()?;
    let tissue = sample_tissue_mean(anatomies, grid).ok_or(ImagingError::Parameter {
        name: "anatomies",
        value: "[]".into(),
        expected: "at least one sub-frame",
    })?;
    let hu: Vec<f32> = (0..grid.len())
        .into_par_iter()
        .map(|idx| {
            (tissue.leaflet.data()[idx] as f64 * params.leaflet_hu
                + tissue.wall.data()[idx] as f64 * params.wall_hu
                + tissue.myocardium.data()[idx] as f64 * params.myocardium_hu
                + tissue.fat.data()[idx] as f64 * params.fat_hu
                + tissue.blood(idx) as f64 * params.blood_hu) as f32
        })
        .collect();
    drop(tissue);
    let sharp = GrayVolume::from_vec(grid.clone(), hu)?;
    let mut image = gaussian_smooth(&sharp, Sigma::Mm(params.psf_sigma_mm));
    drop(sharp);
    if params.noise_sd_hu > 0.0 {
        let noise = correlated_noise(grid, params, seed)?;
        for (v, n) in image.data_mut().iter_mut().zip(noise.data()) {
            *v += n;
        }
    }
    let (lo, hi) = (i16::MIN as f32, i16::MAX as f32);
    Ok(image.map(|&v| v.round().clamp(lo, hi)))
}

/// White Gaussian noise smoothed by `noise_correlation_voxels` and scaled to SD `noise_sd_hu`.
fn correlated_noise(grid: &Geometry, params: &CtParams, seed: u64) -> Result<GrayVolume, ImagingError> {
    let white = GrayVolume::from_vec(grid.clone(), standard_normal(grid.len(), NOISE_CHUNK, seed, Domain::CtNoise))?;
    let s = params.noise_correlation_voxels;
    let mut noise = gaussian_smooth(&white, Sigma::Voxels([s; 3]));
    let (_, sd) = mean_sd(noise.data());
    if sd > 0.0 {
        let scale = (params.noise_sd_hu / sd) as f32;
        noise.data_mut().iter_mut().for_each(|v| *v *= scale);
    }
    Ok(noise)
}

#[cfg(test)]
#[path = "ct_tests.rs"]
mod tests;
