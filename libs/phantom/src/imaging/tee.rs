//! TEE-like rendering: a mid-esophageal 3D-zoom acquisition of the valve.
//!
//! **Method (and why).** A scanner acquires in beam space and scan-converts to a
//! Cartesian grid; this renderer does the same, which makes the beam-aligned PSF exact
//! instead of approximated:
//! 1. Tissue fractions on the output grid ([`sample_tissue`]) become a backscatter
//!    power per voxel: Σ fraction × reflectivity, with the leaflet echo amplitude scaled
//!    by the specular dropout factor ε + (1−ε)|n̂·b̂|^k (b̂ the beam direction at the voxel).
//! 2. That power is sampled on a polar grid (range, azimuth, elevation) around the probe
//!    apex, times the round-trip attenuation integrated along each ray (tissue vs blood)
//!    and a TGC gain that compensates a fixed share of the tissue attenuation; strong
//!    echoes add a loss in proportion to their power (shadowing).
//! 3. Side-lobe/reverberation haze: a small fraction of the power blurred widely is
//!    added, so blood next to bright walls is not black.
//! 4. Complex circular Gaussian scatterers (one ChaCha stream per ray) × √power are
//!    convolved with a separable Gaussian PSF in beam space: axial along range, lateral
//!    along both angles with a width σ_lat(r)/r per range sample, so the lateral FWHM
//!    grows with depth (∝ depth, clamped to a range) and the axial one stays fixed.
//!    Kernels are energy-normalised, so uniform speckle keeps its mean power.
//! 5. Scan conversion: the complex field is interpolated trilinearly at each voxel
//!    (zero outside the pyramid) and the envelope |·| taken. Interpolating correlated
//!    samples lowers the variance between samples; that known factor
//!    Π_axes[(1−f)² + f² + 2f(1−f)ρ₁] (ρ₁ the kernel's lag-1 correlation) is divided
//!    out, so fully developed speckle is exactly Rayleigh everywhere.
//! 6. Log compression over the dynamic range to 0..255 integers.
//!
//! **Accuracy.** The PSF is exact in beam coordinates up to two approximations: the
//! lateral distance of an angular step is taken as r·Δangle (it is r·Δangle·cos of the
//! other angle, ≤ 18 % wider at the corners of a ±35° pyramid), and tissue is sampled at
//! the output voxel size (partial volume over one voxel) before the PSF. The polar grid
//! samples each axis at about one PSF σ (axial ≈ 0.21 mm); finer axial detail than the
//! output voxel is then lost in scan conversion, as on a scanner.

use nalgebra::Point3;
use rayon::prelude::*;
use vt_volume::{Geometry, GrayVolume};

use super::noise::{complex_normal, Domain};
use super::psf::{convolve_phi, convolve_range, convolve_theta, gaussian_kernel, half_width, AngularKernels, Norm};
use super::sampling::{sample_tissue, TissueVolumes};
use super::sector::{PolarGrid, Sector};
use super::{check_range, ImagingError};
use crate::anatomy::Anatomy;

const FWHM_PER_SIGMA: f64 = 2.354_820_045;
/// Refuse polar grids beyond this many samples (each costs ~40 bytes over the pipeline).
const MAX_POLAR_SAMPLES: usize = 40_000_000;

/// Parameters of the TEE appearance. Reflectivities are backscatter power in dB
/// relative to the leaflet; the defaults follow PHANTOM.md §3.1.
#[derive(Debug, Clone, PartialEq)]
pub struct TeeParams {
    /// Probe apex distance posterior of the valve axis (esophagus), mm. Default 40.
    pub apex_distance_mm: f64,
    /// Height above the nadir-plane centre, along the valve axis, of the point the
    /// central beam aims at, mm. Default 8 (mid-sinus).
    pub apex_axial_offset_mm: f64,
    /// Half opening angles of the pyramid: azimuth (along the valve axis), elevation; degrees. Default [35, 35].
    pub sector_half_angles_deg: [f64; 2],
    /// Maximum imaging depth from the apex, mm. Default 120.
    pub depth_mm: f64,
    /// Axial PSF FWHM, mm. Default 0.5.
    pub axial_fwhm_mm: f64,
    /// Lateral (and elevational) PSF FWHM at `lateral_reference_depth_mm`, mm; ∝ depth. Default 2.0.
    pub lateral_fwhm_mm: f64,
    /// Default 50 mm.
    pub lateral_reference_depth_mm: f64,
    /// Clamp of the lateral FWHM, mm. Default [1.5, 3.0].
    pub lateral_fwhm_range_mm: [f64; 2],
    /// Default 0 dB (the reference).
    pub leaflet_db: f64,
    /// Default −3 dB.
    pub wall_db: f64,
    /// Default −15 dB.
    pub myocardium_db: f64,
    /// Periaortic fat, echogenic: default −12 dB.
    pub fat_db: f64,
    /// Default −50 dB (35 dB below myocardium).
    pub blood_db: f64,
    /// Dropout floor ε: the leaflet echo amplitude when the beam runs along the leaflet. Default 0.1.
    pub dropout_floor: f64,
    /// Dropout exponent k. Default 1.5.
    pub dropout_exponent: f64,
    /// Centre frequency, MHz. Default 5.
    pub frequency_mhz: f64,
    /// Soft-tissue attenuation, dB/cm/MHz (one way). Default 0.5.
    pub tissue_attenuation_db_cm_mhz: f64,
    /// Blood attenuation, dB/cm/MHz. Default 0.15.
    pub blood_attenuation_db_cm_mhz: f64,
    /// Share of the tissue attenuation the TGC gives back, 0..1. Default 0.7.
    pub tgc_compensation: f64,
    /// Shadowing: extra round-trip loss per mm of path through a 0 dB (leaflet-strength)
    /// reflector, scaled by the local echo power. Default 1 dB/mm: a native leaflet
    /// shadows ≈ 1.2 dB, the 2 mm root wall ≈ 1 dB; a calcified reflector would shadow more.
    pub shadow_db_per_mm: f64,
    /// Haze power relative to the locally blurred echo power, dB. Default −30.
    pub haze_db: f64,
    /// Width (FWHM) of the haze blur, mm. Default 5.
    pub haze_fwhm_mm: f64,
    /// Log-compression dynamic range, dB. Default 55.
    pub dynamic_range_db: f64,
    /// Echo level (dB re leaflet) shown as 255. Default +8: the mean leaflet sits near 200.
    pub top_db: f64,
}

impl Default for TeeParams {
    fn default() -> Self {
        TeeParams {
            apex_distance_mm: 40.0,
            apex_axial_offset_mm: 8.0,
            sector_half_angles_deg: [35.0, 35.0],
            depth_mm: 120.0,
            axial_fwhm_mm: 0.5,
            lateral_fwhm_mm: 2.0,
            lateral_reference_depth_mm: 50.0,
            lateral_fwhm_range_mm: [1.5, 3.0],
            leaflet_db: 0.0,
            wall_db: -3.0,
            myocardium_db: -15.0,
            fat_db: -12.0,
            blood_db: -50.0,
            dropout_floor: 0.1,
            dropout_exponent: 1.5,
            frequency_mhz: 5.0,
            tissue_attenuation_db_cm_mhz: 0.5,
            blood_attenuation_db_cm_mhz: 0.15,
            tgc_compensation: 0.7,
            shadow_db_per_mm: 1.0,
            haze_db: -30.0,
            haze_fwhm_mm: 5.0,
            dynamic_range_db: 55.0,
            top_db: 8.0,
        }
    }
}

impl TeeParams {
    fn validate(&self) -> Result<(), ImagingError> {
        check_range("apex_distance_mm", self.apex_distance_mm, 0.0, 500.0, "a distance in mm, 0..500")?;
        check_range("apex_axial_offset_mm", self.apex_axial_offset_mm, -200.0, 200.0, "a finite offset in mm")?;
        for &a in &self.sector_half_angles_deg {
            check_range("sector_half_angles_deg", a, 1.0, 80.0, "half angles in degrees, 1..80")?;
        }
        check_range("depth_mm", self.depth_mm, 1.0, 500.0, "a depth in mm, 1..500")?;
        check_range("axial_fwhm_mm", self.axial_fwhm_mm, 0.05, 10.0, "a FWHM in mm, 0.05..10")?;
        check_range("lateral_fwhm_mm", self.lateral_fwhm_mm, 0.05, 20.0, "a FWHM in mm, 0.05..20")?;
        check_range("lateral_reference_depth_mm", self.lateral_reference_depth_mm, 1.0, 500.0, "a depth in mm")?;
        let [lo, hi] = self.lateral_fwhm_range_mm;
        check_range("lateral_fwhm_range_mm[0]", lo, 0.05, 20.0, "a FWHM in mm, 0.05..20")?;
        check_range("lateral_fwhm_range_mm[1]", hi, lo, 20.0, "a FWHM in mm ≥ the lower bound")?;
        for (name, v) in [
            ("leaflet_db", self.leaflet_db),
            ("wall_db", self.wall_db),
            ("myocardium_db", self.myocardium_db),
            ("fat_db", self.fat_db),
            ("blood_db", self.blood_db),
            ("haze_db", self.haze_db),
            ("top_db", self.top_db),
        ] {
            check_range(name, v, -200.0, 100.0, "a level in dB, −200..100")?;
        }
        check_range("dropout_floor", self.dropout_floor, 0.0, 1.0, "a fraction 0..1")?;
        check_range("dropout_exponent", self.dropout_exponent, 0.0, 10.0, "an exponent 0..10")?;
        check_range("frequency_mhz", self.frequency_mhz, 0.1, 50.0, "MHz, 0.1..50")?;
        check_range("tissue_attenuation_db_cm_mhz", self.tissue_attenuation_db_cm_mhz, 0.0, 10.0, "dB/cm/MHz, 0..10")?;
        check_range("blood_attenuation_db_cm_mhz", self.blood_attenuation_db_cm_mhz, 0.0, 10.0, "dB/cm/MHz, 0..10")?;
        check_range("tgc_compensation", self.tgc_compensation, 0.0, 1.0, "a fraction 0..1")?;
        check_range("shadow_db_per_mm", self.shadow_db_per_mm, 0.0, 100.0, "dB/mm, 0..100")?;
        check_range("haze_fwhm_mm", self.haze_fwhm_mm, 0.0, 50.0, "a FWHM in mm, 0..50")?;
        check_range("dynamic_range_db", self.dynamic_range_db, 1.0, 200.0, "dB, 1..200")
    }

    fn lateral_sigma_mm(&self, r: f64) -> f64 {
        let [lo, hi] = self.lateral_fwhm_range_mm;
        (self.lateral_fwhm_mm * r / self.lateral_reference_depth_mm).clamp(lo, hi) / FWHM_PER_SIGMA
    }

    fn sector(&self, anatomy: &dyn Anatomy) -> Sector {
        let (centre, axis) = anatomy.valve_axis();
        Sector::place(
            &centre,
            &axis,
            self.apex_axial_offset_mm,
            self.apex_distance_mm,
            self.sector_half_angles_deg.map(f64::to_radians),
            self.depth_mm,
        )
    }
}

/// A TEE-like image, 0..255 integers (store as uint8), zero outside the sector.
/// Same `seed` → same bits on any number of threads.
pub fn render_tee(
    anatomy: &dyn Anatomy,
    grid: &Geometry,
    params: &TeeParams,
    seed: u64,
) -> Result<GrayVolume, ImagingError> {
    let envelope = render_tee_envelope(anatomy, grid, params, seed)?;
    let floor_db = params.top_db - params.dynamic_range_db;
    let range = params.dynamic_range_db;
    Ok(envelope.map(|&e| {
        if e > 0.0 {
            let level = 20.0 * (e as f64).log10();
            (255.0 * ((level - floor_db) / range).clamp(0.0, 1.0)).round() as f32
        } else {
            0.0
        }
    }))
}

/// The linear echo envelope before log compression (amplitude; a uniform leaflet
/// region at zero net gain has E[env²] = 10^(leaflet_db/10)), zero outside the sector.
/// This is what [`render_tee`] compresses; exposed for speckle analysis.
pub fn render_tee_envelope(
    anatomy: &dyn Anatomy,
    grid: &Geometry,
    params: &TeeParams,
    seed: u64,
) -> Result<GrayVolume, ImagingError> {
    params.validate()?;
    let sector = params.sector(anatomy);
    let tissue = sample_tissue(anatomy, grid);
    let (power, soft) = backscatter_power(&tissue, &sector, params);
    let polar = polar_grid(grid, &sector, params)?;
    let mut ray_power = polar_power(&power, &soft, grid, &sector, &polar, params);
    drop((power, soft));
    add_haze(&mut ray_power, &polar, params);
    let mut scatterers = complex_normal(polar.len(), polar.nr, seed, Domain::TeeScatterers);
    for (z, p) in scatterers.iter_mut().zip(&ray_power) {
        let amplitude = p.max(0.0).sqrt();
        *z = [amplitude * z[0], amplitude * z[1]];
    }
    drop(ray_power);
    let psf = BeamPsf::new(&polar, params);
    let field = psf.apply(scatterers, &polar);
    Ok(scan_convert(&field, &polar, &psf, grid, &sector))
}

/// Backscatter power and soft-tissue fraction per output voxel.
fn backscatter_power(tissue: &TissueVolumes, sector: &Sector, params: &TeeParams) -> (Vec<f32>, Vec<f32>) {
    let grid = tissue.geometry();
    let lin = |db: f64| 10f64.powf(db / 10.0);
    let (pl, pw, pm, pf, pb) = (
        lin(params.leaflet_db),
        lin(params.wall_db),
        lin(params.myocardium_db),
        lin(params.fat_db),
        lin(params.blood_db),
    );
    let power = (0..grid.len())
        .into_par_iter()
        .map(|idx| {
            let x = grid.index_to_world(idx);
            let n = tissue.leaflet_normal[idx];
            let dropout = if n == [0.0; 3] {
                1.0
            } else {
                let b = sector.beam_direction(&x);
                let cos = (n[0] as f64 * b.x + n[1] as f64 * b.y + n[2] as f64 * b.z).abs().min(1.0);
                params.dropout_floor + (1.0 - params.dropout_floor) * cos.powf(params.dropout_exponent)
            };
            let p = tissue.leaflet.data()[idx] as f64 * pl * dropout * dropout
                + tissue.wall.data()[idx] as f64 * pw
                + tissue.myocardium.data()[idx] as f64 * pm
                + tissue.fat.data()[idx] as f64 * pf
                + tissue.blood(idx) as f64 * pb;
            p as f32
        })
        .collect();
    let soft = (0..grid.len()).into_par_iter().map(|idx| tissue.soft_tissue(idx)).collect();
    (power, soft)
}

/// The polar grid that covers the sector part of the output grid, plus PSF margins.
/// Samples about one PSF σ apart on every axis (the smallest angular σ is at the far end).
fn polar_grid(grid: &Geometry, sector: &Sector, params: &TeeParams) -> Result<PolarGrid, ImagingError> {
    let apex_vox = grid.world_to_voxel(&sector.apex);
    let hi = grid.dims.map(|d| (d - 1) as f64);
    let nearest = Point3::new(apex_vox.x.clamp(0.0, hi[0]), apex_vox.y.clamp(0.0, hi[1]), apex_vox.z.clamp(0.0, hi[2]));
    let r_near = (grid.voxel_to_world(&nearest) - sector.apex).norm();
    let mut r_far: f64 = 0.0;
    for corner in 0..8usize {
        let c = Point3::new(
            ((corner & 1) * (grid.dims[0] - 1)) as f64,
            (((corner >> 1) & 1) * (grid.dims[1] - 1)) as f64,
            (((corner >> 2) & 1) * (grid.dims[2] - 1)) as f64,
        );
        r_far = r_far.max((grid.voxel_to_world(&c) - sector.apex).norm());
    }
    if r_near > params.depth_mm {
        return Err(ImagingError::Grid(format!(
            "the grid lies {r_near:.1} mm from the probe apex, beyond the imaging depth {} mm",
            params.depth_mm
        )));
    }
    let r_far = r_far.min(params.depth_mm).max(r_near);
    let sigma_axial = params.axial_fwhm_mm / FWHM_PER_SIGMA;
    let dr = sigma_axial;
    let margin_r = 4.0 * sigma_axial + params.haze_fwhm_mm;
    let r0 = (r_near - margin_r).max(0.0);
    let r1 = r_far + margin_r;
    let min_angle_sigma = params.lateral_sigma_mm(r1) / r1;
    // Speckle needs scatterers ~3σ beyond the sector edge. σ_angle is largest near the
    // apex; within 10 mm of it the edge may darken slightly, rather than widen the grid.
    let r_edge = r_near.max(10.0);
    let margin_angle = (3.0 * params.lateral_sigma_mm(r_edge) / r_edge).min(0.15);
    let span = |half: f64| {
        let h = (half + margin_angle).min(89f64.to_radians());
        let n = (2.0 * h / min_angle_sigma).ceil() as usize + 1;
        (-h, 2.0 * h / (n - 1) as f64, n)
    };
    let (theta0, dtheta, ntheta) = span(sector.half_angles[0]);
    let (phi0, dphi, nphi) = span(sector.half_angles[1]);
    let nr = ((r1 - r0) / dr).ceil() as usize + 1;
    let polar = PolarGrid { r0, dr, nr, theta0, dtheta, ntheta, phi0, dphi, nphi };
    if polar.len() > MAX_POLAR_SAMPLES {
        return Err(ImagingError::Grid(format!(
            "beam-space grid of {nr}×{ntheta}×{nphi} samples is too large (limit {MAX_POLAR_SAMPLES}); \
             lower depth_mm or the sector angles, or widen the PSF"
        )));
    }
    Ok(polar)
}

/// Power on the polar grid: the voxel power interpolated at each sample, times the
/// loss along the ray (attenuation by tissue type, shadowing by echo power) and the TGC gain.
fn polar_power(
    power: &[f32],
    soft: &[f32],
    grid: &Geometry,
    sector: &Sector,
    polar: &PolarGrid,
    params: &TeeParams,
) -> Vec<f32> {
    // Round-trip attenuation per mm: 2 · f · α[dB/cm/MHz] / 10.
    let per_mm = |alpha: f64| 2.0 * params.frequency_mhz * alpha / 10.0;
    let (tissue_loss, blood_loss) =
        (per_mm(params.tissue_attenuation_db_cm_mhz), per_mm(params.blood_attenuation_db_cm_mhz));
    let tgc = params.tgc_compensation * tissue_loss;
    let nr = polar.nr;
    let mut out = vec![0.0f32; polar.len()];
    out.par_chunks_mut(nr).enumerate().for_each(|(ray, samples)| {
        let (it, ip) = (ray % polar.ntheta, ray / polar.ntheta);
        let dir = sector.ray_direction(polar.theta(it), polar.phi(ip));
        // Between the apex and the first sample: soft tissue (esophageal wall, mediastinum).
        let mut loss_db = polar.r0 * tissue_loss;
        for (ir, s) in samples.iter_mut().enumerate() {
            let r = polar.r(ir);
            let voxel = grid.world_to_voxel(&(sector.apex + dir * r));
            let p = trilinear_clamped(power, grid.dims, &voxel);
            let t = trilinear_clamped(soft, grid.dims, &voxel) as f64;
            let gain_db = tgc * r - loss_db;
            *s = (p as f64 * 10f64.powf(gain_db / 10.0)) as f32;
            let shadow = params.shadow_db_per_mm * p as f64;
            loss_db += (blood_loss + (tissue_loss - blood_loss) * t + shadow) * polar.dr;
        }
    });
    out
}

/// Adds side-lobe/reverberation haze: `haze_db` of the power blurred with `haze_fwhm_mm`.
fn add_haze(power: &mut [f32], polar: &PolarGrid, params: &TeeParams) {
    if params.haze_fwhm_mm <= 0.0 {
        return;
    }
    let sigma_mm = params.haze_fwhm_mm / FWHM_PER_SIGMA;
    let s_r = sigma_mm / polar.dr;
    let angular = |d: f64| {
        let s: Vec<f64> = (0..polar.nr).map(|ir| (sigma_mm / (polar.r(ir).max(1.0) * d)).min(30.0)).collect();
        AngularKernels::new(&s, Norm::Mean)
    };
    let along_range = convolve_range(power, polar, &gaussian_kernel(s_r, half_width(s_r), Norm::Mean));
    let along_theta = convolve_theta(&along_range, polar, &angular(polar.dtheta));
    drop(along_range);
    let blurred = convolve_phi(&along_theta, polar, &angular(polar.dphi));
    drop(along_theta);
    let h = 10f32.powf(params.haze_db as f32 / 10.0);
    for (p, b) in power.iter_mut().zip(&blurred) {
        *p += h * b;
    }
}

/// The beam-space PSF: kernels per axis and their lag-1 correlations (for the
/// interpolation variance correction).
struct BeamPsf {
    range: Vec<f32>,
    theta: AngularKernels,
    phi: AngularKernels,
    rho_range: f64,
    rho_theta: Vec<f64>,
    rho_phi: Vec<f64>,
}

impl BeamPsf {
    fn new(polar: &PolarGrid, params: &TeeParams) -> BeamPsf {
        let s_r = params.axial_fwhm_mm / FWHM_PER_SIGMA / polar.dr;
        let range = gaussian_kernel(s_r, half_width(s_r), Norm::Energy);
        let sig = |d: f64| -> Vec<f64> {
            (0..polar.nr)
                .map(|ir| {
                    let r = polar.r(ir).max(1.0);
                    (params.lateral_sigma_mm(r) / (r * d)).min(30.0)
                })
                .collect()
        };
        let (s_t, s_p) = (sig(polar.dtheta), sig(polar.dphi));
        let rho = |s: f64| lag1(&gaussian_kernel(s, half_width(s), Norm::Energy));
        BeamPsf {
            rho_range: lag1(&range),
            range,
            theta: AngularKernels::new(&s_t, Norm::Energy),
            phi: AngularKernels::new(&s_p, Norm::Energy),
            rho_theta: s_t.iter().map(|&s| rho(s)).collect(),
            rho_phi: s_p.iter().map(|&s| rho(s)).collect(),
        }
    }

    /// Consumes the scatterers; at most two fields are alive at a time.
    fn apply(&self, scatterers: Vec<[f32; 2]>, polar: &PolarGrid) -> Vec<[f32; 2]> {
        let along_range = convolve_range(&scatterers, polar, &self.range);
        drop(scatterers);
        let along_theta = convolve_theta(&along_range, polar, &self.theta);
        drop(along_range);
        convolve_phi(&along_theta, polar, &self.phi)
    }

    /// Variance of a trilinear interpolation of unit-variance speckle at fractional
    /// offsets `frac`, relative to a sample.
    fn interpolation_variance(&self, ir: usize, frac: [f64; 3]) -> f64 {
        let factor = |f: f64, rho: f64| (1.0 - f).powi(2) + f * f + 2.0 * f * (1.0 - f) * rho;
        factor(frac[0], self.rho_range) * factor(frac[1], self.rho_theta[ir]) * factor(frac[2], self.rho_phi[ir])
    }
}

/// Lag-1 autocorrelation of white noise filtered by an energy-normalised kernel.
fn lag1(kernel: &[f32]) -> f64 {
    kernel.windows(2).map(|w| w[0] as f64 * w[1] as f64).sum()
}

/// Envelope on the output grid: zero outside the sector.
fn scan_convert(field: &[[f32; 2]], polar: &PolarGrid, psf: &BeamPsf, grid: &Geometry, sector: &Sector) -> GrayVolume {
    GrayVolume::from_index_fn(grid.clone(), |idx| {
        let x = grid.index_to_world(idx);
        let p = sector.beam_point(&x);
        if !sector.contains(&p) {
            return 0.0;
        }
        let f = polar.fractional_index(&p);
        let z = polar.interpolate(field, f);
        let ir = (f[0].round().max(0.0) as usize).min(polar.nr - 1);
        let frac = f.map(|v| v - v.floor());
        let variance = psf.interpolation_variance(ir, frac);
        ((z[0] as f64).hypot(z[1] as f64) / variance.sqrt()) as f32
    })
}

/// Trilinear interpolation on a voxel grid, clamping to the edge voxels.
fn trilinear_clamped(data: &[f32], dims: [usize; 3], v: &Point3<f64>) -> f32 {
    let mut base = [0usize; 3];
    let mut frac = [0f64; 3];
    for a in 0..3 {
        let hi = (dims[a] - 1) as f64;
        let c = if v[a].is_finite() { v[a].clamp(0.0, hi) } else { 0.0 };
        let b = (c.floor() as usize).min(dims[a].saturating_sub(2));
        base[a] = b;
        frac[a] = (c - b as f64).clamp(0.0, 1.0);
    }
    let mut acc = 0.0f64;
    for corner in 0..8usize {
        let mut w = 1.0;
        let mut idx = [0usize; 3];
        for a in 0..3 {
            let up = (corner >> a) & 1;
            w *= if up == 1 { frac[a] } else { 1.0 - frac[a] };
            idx[a] = (base[a] + up).min(dims[a] - 1);
        }
        if w > 0.0 {
            acc += w * data[idx[0] + dims[0] * (idx[1] + dims[1] * idx[2])] as f64;
        }
    }
    acc as f32
}

#[cfg(test)]
#[path = "tee_tests.rs"]
mod tests;
