//! Affine / rigid registration (Greedy `-a`, GREEDY_NOTES §1.6): multi-resolution, L-BFGS
//! capped at `iterations[level]` metric + gradient evaluations, analytic gradient w.r.t.
//! the physical-space parameters. The moving image keeps its own pyramid (it is not
//! resampled to the fixed grid); the transform is carried between levels as the RAS matrix.

use std::sync::Mutex;

use nalgebra::{Matrix3, Matrix4, Point3, Vector3};
use rayon::prelude::*;
use vt_observe::{Observer, Stage};
use vt_transform::Affine;
use vt_volume::{Geometry, GrayVolume};

use crate::grid::{ordered_sum, sample_with_gradient, Image};
use crate::lbfgs::{minimize, LbfgsSettings};
use crate::metric::{evaluate_into, ncc_noise_variances, MetricKind, MetricScratch};
use crate::mutual_info::{evaluate_mi, jitter, quantile_bins, BinnedMoving};
use crate::pyramid::{downsample, downsample_mask, pyramid_factors};
use crate::rigid::AffineModel;
use crate::{AffineInit, AffineParams, Metric, RegistrationError};

/// What one pyramid level did.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelReport {
    /// Downsampling factor of the level.
    pub factor: usize,
    /// Metric evaluations (affine) or iterations (deformable) actually run.
    pub iterations: usize,
    /// Cost at the end of the level (lower is better; NCC: −mean signed squared correlation;
    /// MI / NMI: −MI / −NMI).
    pub final_cost: f64,
    /// The convergence criterion ended the level before its iteration count.
    pub converged_early: bool,
}

/// The result of [`register_affine`].
#[derive(Debug, Clone)]
pub struct AffineResult {
    /// Fixed RAS point → moving RAS point (Greedy's `.mat`).
    pub transform: Affine,
    pub levels: Vec<LevelReport>,
}

/// Greedy's image centre: world position of the continuous voxel index `size / 2`.
fn greedy_center(g: &Geometry) -> Point3<f64> {
    g.voxel_to_world(&Point3::new(g.dims[0] as f64 / 2.0, g.dims[1] as f64 / 2.0, g.dims[2] as f64 / 2.0))
}

/// The starting RAS matrix for `init`.
pub(crate) fn initial_matrix(init: &AffineInit, fixed: &Geometry, moving: &Geometry) -> Matrix4<f64> {
    match init {
        AffineInit::Identity => Matrix4::identity(),
        AffineInit::ImageCenters => {
            let t = greedy_center(moving) - greedy_center(fixed);
            Matrix4::new_translation(&t)
        }
        AffineInit::Matrix(rows) => Matrix4::from_fn(|r, c| rows[r][c]),
    }
}

/// One pyramid level of the problem.
struct AffineLevel<'a> {
    fixed: &'a Image,
    fixed_geometry: &'a Geometry,
    moving: &'a Image,
    moving_geometry: &'a Geometry,
    mask: Option<&'a [f64]>,
    metric: &'a Metric,
    /// MI / NMI: the binned fixed and moving images (`level_bins`).
    bins: Option<(&'a [u8], &'a [u8])>,
    /// NCC: the noise variances [fixed, moving] (`ncc_noise_variances`).
    noise: [f64; 2],
    /// Buffers reused by every evaluation of the level.
    scratch: Mutex<SampleScratch>,
}

/// Per-level buffers of the sample metrics (SSD, NCC).
#[derive(Debug, Default)]
pub(crate) struct SampleScratch {
    metric: MetricScratch,
    m: Vec<f64>,
    gradients: Vec<Vector3<f64>>,
    dcost_dm: Vec<f64>,
}

/// Greedy's MI binning of a level's fixed and moving images (`None` for SSD / NCC).
pub(crate) fn level_bins(metric: &Metric, fixed: &Image, moving: &Image) -> Option<(Vec<u8>, Vec<u8>)> {
    match metric.kind() {
        MetricKind::Histogram(_) => Some((quantile_bins(&fixed.data), quantile_bins(&moving.data))),
        MetricKind::Samples(_) => None,
    }
}

impl AffineLevel<'_> {
    /// Cost and (∂C/∂A with lever arm X − c, ∂C/∂b) for the world map X ↦ A X + b.
    fn cost_and_gradient(
        &self,
        a: &Matrix3<f64>,
        b: &Vector3<f64>,
        c: &Vector3<f64>,
    ) -> (f64, Matrix3<f64>, Vector3<f64>) {
        let (lf, of) = (self.fixed_geometry.linear(), self.fixed_geometry.origin);
        let mg = self.moving_geometry;
        let lm_inv = mg.linear().try_inverse().unwrap_or_else(Matrix3::identity);
        // Fixed voxel → moving voxel: y = Q x + q.
        let q_lin = lm_inv * a * lf;
        let q_off = lm_inv * (a * of + b - mg.origin);
        let dims = self.fixed.dims;
        // Fixed sample point of voxel n (voxel units): jittered for MI (see `jitter`).
        let histogram = matches!(self.metric.kind(), MetricKind::Histogram(_));
        let fixed_point = |n: usize| {
            let [i, j, k] = crate::grid::ijk(dims, n);
            let x = Vector3::new(i as f64, j as f64, k as f64);
            if histogram {
                x + jitter(n)
            } else {
                x
            }
        };
        let position = |n: usize| q_lin * fixed_point(n) + q_off;
        // ∂C/∂y per fixed voxel (moving voxel units).
        let (cost, dcost_dy): (f64, Vec<Vector3<f64>>) = match (self.metric.kind(), self.bins) {
            (MetricKind::Histogram(flavor), bins) => {
                // The level binned its images (`level_bins`); bin here otherwise.
                let binned_now;
                let (fixed_bins, moving_bins) = match bins {
                    Some(b) => b,
                    None => {
                        binned_now = (quantile_bins(&self.fixed.data), quantile_bins(&self.moving.data));
                        (binned_now.0.as_slice(), binned_now.1.as_slice())
                    }
                };
                let moving = BinnedMoving { dims: self.moving.dims, bins: moving_bins };
                let e = evaluate_mi(flavor, fixed_bins, &moving, position, self.mask);
                (e.cost, e.gradient)
            }
            (MetricKind::Samples(metric), _) => {
                let mut guard = self.scratch.lock().unwrap_or_else(|p| p.into_inner());
                let SampleScratch { metric: scratch, m, gradients, dcost_dm } = &mut *guard;
                let len = self.fixed.data.len();
                m.resize(len, 0.0);
                gradients.resize(len, Vector3::zeros());
                m.par_iter_mut()
                    .zip(gradients.par_iter_mut())
                    .enumerate()
                    .with_min_len(256)
                    .for_each(|(n, (v, g))| (*v, *g) = sample_with_gradient(self.moving, &position(n)));
                let metric = metric.with_noise(self.noise);
                let cost = evaluate_into(&metric, dims, &self.fixed.data, m, self.mask, scratch, dcost_dm);
                let g = gradients.par_iter().zip(dcost_dm.par_iter()).map(|(s, d)| s * *d).collect();
                (cost, g)
            }
        };
        let lm_inv_t = lm_inv.transpose();
        let sums = ordered_sum::<12>(dcost_dy.len(), |n| {
            let d = dcost_dy[n];
            if d == Vector3::zeros() {
                return [0.0; 12];
            }
            let x = lf * fixed_point(n) + of - c;
            let g = lm_inv_t * d;
            let mut out = [0.0; 12];
            for r in 0..3 {
                for col in 0..3 {
                    out[3 * r + col] = g[r] * x[col];
                }
                out[9 + r] = g[r];
            }
            out
        });
        (cost, Matrix3::from_row_slice(&sums[0..9]), Vector3::new(sums[9], sums[10], sums[11]))
    }
}

fn check_mask(mask: &GrayVolume, fixed: &Geometry) -> Result<(), RegistrationError> {
    if !mask.geometry().same_grid(fixed, vt_volume::GRID_TOLERANCE_MM) {
        return Err(RegistrationError::Grid {
            what: "fixed mask",
            message: format!("grid {:?} differs from the fixed image grid {:?}", mask.geometry().dims, fixed.dims),
        });
    }
    if !mask.data().iter().any(|v| *v >= 0.5) {
        return Err(RegistrationError::EmptyMask { what: "fixed mask", detail: String::new() });
    }
    Ok(())
}

/// Registers `moving` to `fixed` with an affine / similarity / rigid transform.
/// `fixed_mask` (same grid as `fixed`, voxels ≥ 0.5 count) restricts the metric.
/// Reports per evaluation the cost as `Value { name: "cost level L", .. }` and each level
/// start as `Value { name: "level", iteration: L, value: factor }` and a note in stage
/// "affine"; within a level, stage "affine level" counts the evaluations.
pub fn register_affine(
    fixed: &GrayVolume,
    moving: &GrayVolume,
    fixed_mask: Option<&GrayVolume>,
    params: &AffineParams,
    observer: &dyn Observer,
) -> Result<AffineResult, RegistrationError> {
    params.validate()?;
    if let Some(mask) = fixed_mask {
        check_mask(mask, fixed.geometry())?;
    }
    let stage = Stage::start(observer, "affine", params.iterations.len() as u64);
    let mut current = initial_matrix(&params.init, fixed.geometry(), moving.geometry());
    let noise = ncc_noise_variances(&params.metric, params.ncc_noise, fixed.data(), moving.data());
    let mut levels = Vec::new();
    let factors = pyramid_factors(params.iterations.len());
    for (l, (&factor, &max_evaluations)) in factors.iter().zip(&params.iterations).enumerate() {
        stage.value("level", l as u64, factor as f64);
        let f_level = downsample(fixed, factor)?;
        let m_level = downsample(moving, factor)?;
        let mask_level = fixed_mask.map(|m| downsample_mask(m, factor)).transpose()?;
        let fixed_img = Image::from_f32(f_level.geometry().dims, f_level.data());
        let moving_img = Image::from_f32(m_level.geometry().dims, m_level.data());
        let mask_data: Option<Vec<f64>> = mask_level.map(|m| m.data().iter().map(|&v| v as f64).collect());
        let bins = level_bins(&params.metric, &fixed_img, &moving_img);
        let problem = AffineLevel {
            fixed: &fixed_img,
            fixed_geometry: f_level.geometry(),
            moving: &moving_img,
            moving_geometry: m_level.geometry(),
            mask: mask_data.as_deref(),
            metric: &params.metric,
            bins: bins.as_ref().map(|(f, m)| (f.as_slice(), m.as_slice())),
            noise,
            scratch: Mutex::default(),
        };
        let model = level_model(params, &current, f_level.geometry());
        let cost_name = format!("cost level {l}");
        stage.note(&level_note(l, factors.len(), factor, f_level.geometry().dims, max_evaluations, "evaluations"));
        let level_stage = Stage::start(observer, "affine level", max_evaluations as u64);
        let mut evaluations = 0u64;
        let mut objective = |p: &[f64]| -> (f64, Vec<f64>) {
            let (a, b) = model.matrix(p);
            let (cost, g_a, g_t) = problem.cost_and_gradient(&a, &b, &model.c);
            stage.value(&cost_name, evaluations, cost);
            evaluations += 1;
            level_stage.progress(evaluations);
            (cost, model.chain(p, &g_a, &g_t))
        };
        let settings = LbfgsSettings {
            memory: params.lbfgs_memory,
            max_evaluations,
            gradient_tolerance: params.gradient_tolerance,
            cost_tolerance: params.cost_tolerance,
        };
        let outcome = minimize(&mut objective, &vec![0.0; model.n_params()], &settings);
        if outcome.evaluations > 0 {
            let (a, b) = model.matrix(&outcome.x);
            current = Matrix4::identity();
            current.fixed_view_mut::<3, 3>(0, 0).copy_from(&a);
            current.fixed_view_mut::<3, 1>(0, 3).copy_from(&b);
        }
        levels.push(LevelReport {
            factor,
            iterations: outcome.evaluations,
            final_cost: outcome.cost,
            converged_early: outcome.evaluations < max_evaluations,
        });
        stage.progress(l as u64 + 1);
    }
    Ok(AffineResult { transform: Affine { matrix: current }, levels })
}

/// The line shown at the start of a pyramid level: which level, its grid, its budget.
pub(crate) fn level_note(
    l: usize,
    levels: usize,
    factor: usize,
    dims: [usize; 3],
    budget: usize,
    unit: &str,
) -> String {
    format!("level {}/{levels} (factor {factor}, {}x{}x{} voxels): {budget} {unit}", l + 1, dims[0], dims[1], dims[2])
}

/// The parameterisation about the current matrix, scaled for the level grid.
fn level_model(params: &AffineParams, current: &Matrix4<f64>, g: &Geometry) -> AffineModel {
    let m0: Matrix3<f64> = current.fixed_view::<3, 3>(0, 0).into_owned();
    let b0: Vector3<f64> = current.fixed_view::<3, 1>(0, 3).into_owned();
    let c = g.center().coords;
    let spacing = g.spacing.mean();
    let radius = 0.5 * (0..3).map(|a| g.dims[a] as f64 * g.spacing[a]).sum::<f64>() / 3.0;
    AffineModel { dof: params.dof, m0, c, c0: m0 * c + b0, kappa: spacing / radius.max(spacing), tscale: spacing }
}

#[cfg(test)]
#[path = "affine_tests.rs"]
mod tests;
