//! Deformable registration with Greedy's scheme (GREEDY_NOTES §1.2–1.4), in voxel units of
//! each pyramid level's fixed grid. The moving image is first resampled onto the fixed grid
//! through the initial affine (Greedy `-it`), so the result `u` composes as
//! `ψ(x) = A(x + u(x))` (the warp acts first).

use nalgebra::{Matrix3, Point3, Vector3};
use rayon::prelude::*;
use vt_observe::{Observer, Stage};
use vt_transform::{reslice_linear, Affine, Chain, DisplacementField, Transform};
use vt_volume::{Geometry, GrayVolume, GRID_TOLERANCE_MM};

use crate::affine::{level_bins, level_note};
use crate::grid::{compose_into, ijk, max_norm, sample_field, sample_with_gradient, smooth_field_into, Field, Image};
use crate::metric::{evaluate_into, ncc_noise_variances, MetricKind, MetricScratch};
use crate::mutual_info::{evaluate_mi, quantile_bins, BinnedMoving};
use crate::pyramid::{downsample, downsample_mask, pyramid_factors};
use crate::svf::{exp_root, exp_root_into, lie_bracket_update};
use crate::{DeformableMode, DeformableParams, LevelReport, Metric, RegistrationError};

/// The images of a deformable registration. Masks: voxels ≥ 0.5 count.
#[derive(Debug, Clone, Copy)]
pub struct DeformableInputs<'a> {
    pub fixed: &'a GrayVolume,
    pub moving: &'a GrayVolume,
    /// Initial affine, fixed RAS → moving RAS (Greedy `-it`); identity if `None`.
    pub affine: Option<&'a Affine>,
    /// On the fixed grid: the metric averages over it (Greedy `-gm`).
    pub fixed_mask: Option<&'a GrayVolume>,
    /// On the moving grid: fixed voxels mapped outside it are left out (Greedy `-mm`).
    pub moving_mask: Option<&'a GrayVolume>,
}

/// The result of [`register_deformable`], on the fixed grid, RAS mm.
#[derive(Debug, Clone)]
pub struct DeformableResult {
    /// φ(x) = x + u(x); the full fixed → moving map is `affine(φ(x))` (Greedy `-o`).
    pub warp: DisplacementField,
    /// Velocity modes: the exact inverse exp(−root), φ⁻¹ (Greedy `-oinv`); `None` in greedy mode.
    pub inverse: Option<DisplacementField>,
    /// Velocity modes: the root v / 2^exp_steps (Greedy `-oroot`).
    pub root: Option<DisplacementField>,
    pub levels: Vec<LevelReport>,
}

impl DeformableResult {
    /// φ⁻¹: the velocity modes' exact inverse, or in greedy mode the fixed-point inverse of
    /// the warp (vt-transform's `inverse` with its default options), on the warp's grid.
    pub fn inverse_warp(&self) -> Result<DisplacementField, RegistrationError> {
        match &self.inverse {
            Some(inverse) => Ok(inverse.clone()),
            None => Ok(self.warp.inverse(self.warp.geometry(), &vt_transform::InverseOptions::default())?.0),
        }
    }
}

/// One pyramid level: fixed, moving (already in fixed space), masks, all on `geometry`.
struct DeformLevel {
    geometry: Geometry,
    fixed: Image,
    moving: Image,
    fixed_mask: Option<Vec<f64>>,
    moving_mask: Option<Image>,
    /// MI / NMI: the binned fixed and moving level images.
    bins: Option<(Vec<u8>, Vec<u8>)>,
    /// NCC: the noise variances [fixed, moving] of the full-resolution images, the same at
    /// every level as Greedy's noise (`ncc_noise_variances`).
    noise: [f64; 2],
}

/// Resamples `moving` onto the fixed grid through `affine` as Greedy does before a
/// deformable run (`-it`): trilinear, the moving image padded with 0, so the value fades to 0
/// within one voxel outside its grid. (Cutting to 0 at the voxel-centre hull instead puts a
/// step edge along the border that the moving image does not have; its NCC force can be the
/// largest of the field and then sets the step normalisation, shrinking every step inside.)
fn to_fixed_space(moving: &GrayVolume, fixed: &Geometry, affine: &Affine) -> Result<GrayVolume, RegistrationError> {
    let chain = Chain::new(vec![Transform::Affine(affine.clone())])?;
    Ok(reslice_linear(moving, &chain, fixed, 0.0))
}

fn check_mask(mask: &GrayVolume, grid: &Geometry, what: &'static str) -> Result<(), RegistrationError> {
    if !mask.geometry().same_grid(grid, GRID_TOLERANCE_MM) {
        return Err(RegistrationError::Grid {
            what,
            message: format!("grid {:?} differs from its image's grid {:?}", mask.geometry().dims, grid.dims),
        });
    }
    if !mask.data().iter().any(|v| *v >= 0.5) {
        return Err(RegistrationError::EmptyMask { what, detail: String::new() });
    }
    Ok(())
}

fn build_level(
    inputs: &DeformableInputs,
    moving_fixed: &GrayVolume,
    moving_mask_fixed: Option<&GrayVolume>,
    factor: usize,
    metric: &Metric,
    noise: [f64; 2],
) -> Result<DeformLevel, RegistrationError> {
    let f = downsample(inputs.fixed, factor)?;
    let m = downsample(moving_fixed, factor)?;
    let geometry = f.geometry().clone();
    let as_f64 = |v: &GrayVolume| v.data().iter().map(|&x| x as f64).collect::<Vec<f64>>();
    let fixed_mask = inputs.fixed_mask.map(|mask| downsample_mask(mask, factor)).transpose()?.map(|v| as_f64(&v));
    let moving_mask = moving_mask_fixed
        .map(|mask| downsample_mask(mask, factor))
        .transpose()?
        .map(|v| Image { dims: geometry.dims, data: as_f64(&v) });
    if fixed_mask.as_ref().is_some_and(|m| !m.iter().any(|v| *v > 0.0)) {
        return Err(RegistrationError::EmptyMask {
            what: "fixed mask",
            detail: format!(" at pyramid factor {factor}"),
        });
    }
    let (fixed, moving) = (Image::from_f32(geometry.dims, f.data()), Image::from_f32(geometry.dims, m.data()));
    let bins = level_bins(metric, &fixed, &moving);
    Ok(DeformLevel { fixed, moving, geometry, fixed_mask, moving_mask, bins, noise })
}

/// Moves a voxel-unit field from grid `from` to grid `to` (trilinear in physical space,
/// vectors converted through mm), as Greedy's level change but exact for any size ratio.
fn transfer_field(u: &[Vector3<f64>], from: &Geometry, to: &Geometry) -> Field {
    let lin_from = from.linear();
    let to_inv = to.linear().try_inverse().unwrap_or_else(Matrix3::identity);
    (0..to.len())
        .into_par_iter()
        .map(|n| {
            let [i, j, k] = to.ijk(n);
            let p = from.world_to_voxel(&to.voxel_to_world(&Point3::new(i as f64, j as f64, k as f64)));
            to_inv * (lin_from * sample_field(u, from.dims, &p.coords))
        })
        .collect()
}

/// Voxel-unit field → RAS mm displacement field on its grid.
fn to_physical(u: &[Vector3<f64>], g: &Geometry) -> Result<DisplacementField, RegistrationError> {
    let lin = g.linear();
    Ok(DisplacementField::from_vec(g.clone(), u.par_iter().map(|v| lin * v).collect())?)
}

/// The displacement d of the current map x ↦ x + d(x) (voxel units), as the cost pass reads
/// it: a stored field, or in the velocity modes the last squaring of the exponential done
/// on the fly, d = w + w∘(Id + w) from the field w of the squarings before it (the arithmetic
/// of `compose_into`, so the same bits as storing exp(u) first, without writing and rereading
/// a whole field per iteration).
#[derive(Debug, Clone, Copy)]
enum Displacement<'a> {
    Field(&'a [Vector3<f64>]),
    SquareOf(&'a [Vector3<f64>]),
}

impl Displacement<'_> {
    /// d at voxel `n`, whose voxel coordinates are `x`.
    #[inline]
    fn at(&self, dims: [usize; 3], n: usize, x: &Vector3<f64>) -> Vector3<f64> {
        match *self {
            Displacement::Field(u) => u[n],
            Displacement::SquareOf(w) => {
                let b = w[n];
                b + sample_field(w, dims, &(x + b))
            }
        }
    }
}

/// Whether the cost pass reads each voxel's displacement exactly once (a sample metric
/// without masks), so that doing the last squaring there saves a field instead of repeating
/// a gather: the masks' weights and MI's two passes read it again.
fn reads_displacement_once(level: &DeformLevel, params: &DeformableParams) -> bool {
    matches!(params.metric.kind(), MetricKind::Samples(_)) && level.fixed_mask.is_none() && level.moving_mask.is_none()
}

/// The 0/1 weight of every fixed voxel: inside the fixed mask and mapped inside the moving
/// mask (`None` without masks).
fn voxel_weights(level: &DeformLevel, phi: Displacement) -> Option<Vec<f64>> {
    if level.fixed_mask.is_none() && level.moving_mask.is_none() {
        return None;
    }
    let dims = level.geometry.dims;
    let mut mask = vec![0.0; level.geometry.len()];
    mask.par_chunks_mut(dims[0]).enumerate().for_each(|(r, w_row)| {
        let (j, k) = ((r % dims[1]) as f64, (r / dims[1]) as f64);
        for (i, w) in w_row.iter_mut().enumerate() {
            let n = r * dims[0] + i;
            let x = Vector3::new(i as f64, j, k);
            let p = x + phi.at(dims, n, &x);
            let inside_moving_mask =
                level
                    .moving_mask
                    .as_ref()
                    .map_or(1.0, |mm| if sample_with_gradient(mm, &p).0 >= 0.5 { 1.0 } else { 0.0 });
            *w = level.fixed_mask.as_ref().map_or(1.0, |f| f[n]) * inside_moving_mask;
        }
    });
    Some(mask)
}

/// Buffers of one level's iterations, allocated once per level: a fresh full-size buffer per
/// step would be mapped and page-faulted in again at every iteration (a quarter of the run
/// time at full size, all of it in the kernel).
#[derive(Debug, Default)]
struct Scratch {
    metric: MetricScratch,
    /// Moving samples and the metric's derivative per sample.
    m: Vec<f64>,
    dcost_dm: Vec<f64>,
    /// The descent force, then (smoothed, scaled) the update v.
    force: Field,
    update: Field,
    /// The unsmoothed new field u1; before that, the second buffer of the squarings.
    next: Field,
    /// exp(root), or its squarings but the last (see `Displacement::SquareOf`).
    exp: Field,
}

/// Per-iteration work: the cost, and the descent force at every voxel (voxel units) into
/// `scratch.force`. The sampled gradients are stored in the force buffer and scaled in place
/// by the metric's derivative, so the pass needs no per-voxel tuple image.
fn cost_and_force(level: &DeformLevel, phi: Displacement, params: &DeformableParams, scratch: &mut Scratch) -> f64 {
    let dims = level.geometry.dims;
    let mask = voxel_weights(level, phi);
    let metric = match (params.metric.kind(), &level.bins) {
        (MetricKind::Samples(metric), _) => metric.with_noise(level.noise),
        (MetricKind::Histogram(flavor), bins) => {
            // The level binned its images at construction (`level_bins`); bin here otherwise.
            let binned_now;
            let (fixed_bins, moving_bins) = match bins {
                Some(b) => b,
                None => {
                    binned_now = (quantile_bins(&level.fixed.data), quantile_bins(&level.moving.data));
                    &binned_now
                }
            };
            let moving = BinnedMoving { dims, bins: moving_bins };
            let position = |n: usize| {
                let [i, j, k] = ijk(dims, n);
                let x = Vector3::new(i as f64, j as f64, k as f64);
                x + phi.at(dims, n, &x)
            };
            let mut e = evaluate_mi(flavor, fixed_bins, &moving, position, mask.as_deref());
            e.gradient.par_iter_mut().for_each(|g| *g = -*g);
            scratch.force = e.gradient;
            return e.cost;
        }
    };
    let Scratch { metric: metric_scratch, m, dcost_dm, force, .. } = scratch;
    let len = level.geometry.len();
    m.resize(len, 0.0);
    force.resize(len, Vector3::zeros());
    let row = dims[0];
    m.par_chunks_mut(row).zip(force.par_chunks_mut(row)).enumerate().for_each(|(r, (m_row, g_row))| {
        let (j, k) = ((r % dims[1]) as f64, (r / dims[1]) as f64);
        for (i, (mv, g)) in m_row.iter_mut().zip(g_row.iter_mut()).enumerate() {
            let x = Vector3::new(i as f64, j, k);
            (*mv, *g) = sample_with_gradient(&level.moving, &(x + phi.at(dims, r * row + i, &x)));
        }
    });
    let cost = evaluate_into(&metric, dims, &level.fixed.data, m, mask.as_deref(), metric_scratch, dcost_dm);
    force.par_iter_mut().zip(dcost_dm.par_iter()).for_each(|(g, d)| *g *= -d);
    cost
}

/// True when the convergence criterion says the level is done after these costs.
fn converged(params: &DeformableParams, costs: &[f64]) -> bool {
    let Some(c) = &params.convergence else { return false };
    if costs.len() <= c.window {
        return false;
    }
    let last = costs[costs.len() - 1];
    costs[costs.len() - 1 - c.window] - last < c.tolerance * last.abs().max(1e-12)
}

/// One iteration's update of the stored field `u` (greedy: the displacement, SV: the root)
/// from the force in `scratch.force`, in place.
fn update(
    u: &mut Field,
    level: &DeformLevel,
    params: &DeformableParams,
    sigmas: ([f64; 3], [f64; 3]),
    epsilon: f64,
    scratch: &mut Scratch,
) {
    let dims = level.geometry.dims;
    let Scratch { force, update: v, next, metric, .. } = scratch;
    // The metric's flat buffer is free until the next evaluation.
    let planar = metric.buffer();
    smooth_field_into(force, &level.geometry, sigmas.0, planar, v);
    let max = max_norm(v);
    if max > 0.0 {
        let mut scale = epsilon / max;
        if params.mode != DeformableMode::Greedy {
            scale /= f64::powi(2.0, params.exp_steps as i32 + 1);
        }
        v.par_iter_mut().for_each(|x| *x *= scale);
    }
    match params.mode {
        DeformableMode::Greedy => {
            next.resize(u.len(), Vector3::zeros());
            compose_into(u, v, dims, next);
        }
        DeformableMode::Svf => {
            next.resize(u.len(), Vector3::zeros());
            next.par_iter_mut().zip(u.par_iter().zip(v.par_iter())).for_each(|(o, (a, b))| *o = a + b);
        }
        DeformableMode::SvfLieBracket => lie_bracket_update(u, v, dims, next),
    }
    smooth_field_into(next, &level.geometry, sigmas.1, planar, u);
}

/// Registers `inputs.moving` to `inputs.fixed` (deformable), reporting in stage
/// "deformable": `Value { name: "level", iteration: L, value: factor }` and a note at each
/// level start and `Value { name: "cost level L", iteration, value }` every iteration;
/// within a level, stage "deformable level" counts the iterations.
pub fn register_deformable(
    inputs: &DeformableInputs,
    params: &DeformableParams,
    observer: &dyn Observer,
) -> Result<DeformableResult, RegistrationError> {
    params.validate()?;
    let fixed_grid = inputs.fixed.geometry();
    if let Some(mask) = inputs.fixed_mask {
        check_mask(mask, fixed_grid, "fixed mask")?;
    }
    if let Some(mask) = inputs.moving_mask {
        check_mask(mask, inputs.moving.geometry(), "moving mask")?;
    }
    let identity = Affine::identity();
    let affine = inputs.affine.unwrap_or(&identity);
    let moving_fixed = to_fixed_space(inputs.moving, fixed_grid, affine)?;
    let moving_mask_fixed = inputs.moving_mask.map(|m| to_fixed_space(m, fixed_grid, affine)).transpose()?;
    let full_spacing = [fixed_grid.spacing.x, fixed_grid.spacing.y, fixed_grid.spacing.z];
    let sigmas = (params.sigma_update.level_voxels(full_spacing), params.sigma_field.level_voxels(full_spacing));
    let noise = ncc_noise_variances(&params.metric, params.ncc_noise, inputs.fixed.data(), moving_fixed.data());
    let stage = Stage::start(observer, "deformable", params.iterations.len() as u64);
    let mut u: Field = Vec::new();
    let mut previous: Option<Geometry> = None;
    let mut levels = Vec::new();
    for (l, (&factor, &iterations)) in
        pyramid_factors(params.iterations.len()).iter().zip(&params.iterations).enumerate()
    {
        stage.value("level", l as u64, factor as f64);
        let level = build_level(inputs, &moving_fixed, moving_mask_fixed.as_ref(), factor, &params.metric, noise)?;
        u = match &previous {
            None => vec![Vector3::zeros(); level.geometry.len()],
            Some(prev) => transfer_field(&u, prev, &level.geometry),
        };
        let cost_name = format!("cost level {l}");
        let levels_total = params.iterations.len();
        stage.note(&level_note(l, levels_total, factor, level.geometry.dims, iterations, "iterations"));
        let level_stage = Stage::start(observer, "deformable level", iterations as u64);
        let mut costs = Vec::with_capacity(iterations);
        let mut converged_early = false;
        let mut scratch = Scratch::default();
        for it in 0..iterations {
            let cost = if params.mode == DeformableMode::Greedy || params.exp_steps == 0 {
                cost_and_force(&level, Displacement::Field(&u), params, &mut scratch)
            } else {
                let fuse = reads_displacement_once(&level, params);
                let mut w = std::mem::take(&mut scratch.exp);
                exp_root_into(&u, level.geometry.dims, params.exp_steps - u32::from(fuse), &mut w, &mut scratch.next);
                let phi = if fuse { Displacement::SquareOf(&w) } else { Displacement::Field(&w) };
                let cost = cost_and_force(&level, phi, params, &mut scratch);
                scratch.exp = w;
                cost
            };
            stage.value(&cost_name, it as u64, cost);
            level_stage.progress(it as u64 + 1);
            costs.push(cost);
            if converged(params, &costs) {
                converged_early = true;
                break;
            }
            update(&mut u, &level, params, sigmas, params.epsilon_at(l), &mut scratch);
        }
        levels.push(LevelReport {
            factor,
            iterations: costs.len(),
            final_cost: costs.last().copied().unwrap_or(f64::NAN),
            converged_early,
        });
        previous = Some(level.geometry);
        stage.progress(l as u64 + 1);
    }
    let grid = previous.unwrap_or_else(|| fixed_grid.clone());
    finish(&u, &grid, params).map(|(warp, inverse, root)| DeformableResult { warp, inverse, root, levels })
}

type Outputs = (DisplacementField, Option<DisplacementField>, Option<DisplacementField>);

/// The output fields: greedy → u; velocity modes → exp(u), exp(−u), u.
fn finish(u: &[Vector3<f64>], grid: &Geometry, params: &DeformableParams) -> Result<Outputs, RegistrationError> {
    if params.mode == DeformableMode::Greedy {
        return Ok((to_physical(u, grid)?, None, None));
    }
    let dims = grid.dims;
    let forward = exp_root(u, dims, params.exp_steps);
    let negated: Field = u.par_iter().map(|v| -v).collect();
    let backward = exp_root(&negated, dims, params.exp_steps);
    Ok((to_physical(&forward, grid)?, Some(to_physical(&backward, grid)?), Some(to_physical(u, grid)?)))
}

#[cfg(test)]
#[path = "deform_tests.rs"]
mod tests;
