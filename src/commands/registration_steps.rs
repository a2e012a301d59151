//! The steps `register` and `greedy` share: reading transform chains, running the
//! registrations, reslicing images and meshes, writing Greedy-compatible files.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use vt_observe::Observer;
use vt_registration::{AffineParams, DeformableInputs, DeformableParams};
use vt_transform::{Affine, Chain, DisplacementField, Transform};
use vt_volume::{GrayVolume, Sigma};

use super::greedy_args::{Interpolation, SigmaArg, TransformArg};

fn is_nifti(path: &Path) -> bool {
    let name = path.to_string_lossy().to_ascii_lowercase();
    name.ends_with(".nii") || name.ends_with(".nii.gz")
}

/// A chain from files in application order: NIfTI files are warps, anything else a
/// matrix (`.mat` RAS text or an ITK transform file); `inverse` inverts a matrix.
pub fn read_chain(list: &[TransformArg]) -> Result<Chain> {
    let mut transforms = Vec::with_capacity(list.len());
    for t in list {
        if is_nifti(&t.path) {
            if t.inverse {
                bail!("{}: ',-1' inverts matrices only; give the inverse warp (-oinv) instead", t.path.display());
            }
            transforms.push(Transform::field(vt_transform::read_warp(&t.path)?));
        } else {
            let a = vt_transform::read_affine(&t.path)?;
            transforms.push(if t.inverse { Transform::InverseAffine(a) } else { Transform::Affine(a) });
        }
    }
    Ok(Chain::new(transforms)?)
}

/// The single affine of an `-it` list (what the deformable stage pre-applies).
pub fn initial_affine(list: &[TransformArg]) -> Result<Option<Affine>> {
    match list {
        [] => Ok(None),
        [t] if !is_nifti(&t.path) => {
            let a = vt_transform::read_affine(&t.path)?;
            Ok(Some(if t.inverse { a.inverse()? } else { a }))
        }
        _ => bail!("the initial transform (-it) must be one affine matrix file"),
    }
}

pub fn read_mask(path: Option<&PathBuf>) -> Result<Option<GrayVolume>> {
    path.map(|p| vt_volume::read_gray(p, None).with_context(|| format!("reading mask {}", p.display()))).transpose()
}

/// Affine registration of `moving` to `fixed`, written as a RAS `.mat`.
pub fn affine(
    fixed: &Path,
    moving: &Path,
    fixed_mask: Option<&PathBuf>,
    params: &AffineParams,
    output: &Path,
    observer: &dyn Observer,
) -> Result<Affine> {
    let (f, m) = (vt_volume::read_gray(fixed, None)?, vt_volume::read_gray(moving, None)?);
    let mask = read_mask(fixed_mask)?;
    let result = vt_registration::register_affine(&f, &m, mask.as_ref(), params, observer)
        .with_context(|| format!("affine registration of {} to {}", moving.display(), fixed.display()))?;
    vt_transform::write_mat(output, &result.transform)?;
    Ok(result.transform)
}

/// Where the deformable stage writes its results.
pub struct DeformableOutputs<'a> {
    pub warp: &'a Path,
    pub inverse: Option<&'a Path>,
    /// Written warps are rounded to multiples of this many voxels (Greedy `-wp`; 0: exact).
    pub precision: f64,
}

/// Deformable registration of `moving` to `fixed` after `initial` (fixed → moving
/// affine), written as Greedy warps (LPS displacement NIfTI) on the fixed grid.
#[allow(clippy::too_many_arguments)]
pub fn deformable(
    fixed: &Path,
    moving: &Path,
    initial: Option<&Affine>,
    masks: (Option<&PathBuf>, Option<&PathBuf>),
    params: &DeformableParams,
    outputs: DeformableOutputs,
    observer: &dyn Observer,
) -> Result<DisplacementField> {
    let (f, m) = (vt_volume::read_gray(fixed, None)?, vt_volume::read_gray(moving, None)?);
    let (fixed_mask, moving_mask) = (read_mask(masks.0)?, read_mask(masks.1)?);
    let inputs = DeformableInputs {
        fixed: &f,
        moving: &m,
        affine: initial,
        fixed_mask: fixed_mask.as_ref(),
        moving_mask: moving_mask.as_ref(),
    };
    let result = vt_registration::register_deformable(&inputs, params, observer)
        .with_context(|| format!("deformable registration of {} to {}", moving.display(), fixed.display()))?;
    write_warp(outputs.warp, &result.warp, outputs.precision)?;
    if let Some(path) = outputs.inverse {
        write_warp(path, &result.inverse_warp()?, outputs.precision)?;
    }
    Ok(result.warp)
}

/// Writes `field`, rounded to `precision` voxels when that is positive (no copy otherwise).
fn write_warp(path: &Path, field: &DisplacementField, precision: f64) -> Result<()> {
    if precision > 0.0 {
        vt_transform::write_warp(path, &field.rounded_in_voxels(precision))?;
    } else {
        vt_transform::write_warp(path, field)?;
    }
    Ok(())
}

fn sigma(s: SigmaArg) -> Sigma {
    match s {
        SigmaArg::Voxels(v) => Sigma::Voxels([v; 3]),
        SigmaArg::Mm(v) => Sigma::Mm([v; 3]),
    }
}

/// What to reslice through a chain onto a reference grid.
pub struct Reslice<'a> {
    pub reference: &'a Path,
    pub chain: &'a Chain,
    pub images: &'a [(Interpolation, PathBuf, PathBuf)],
    pub meshes: &'a [(PathBuf, PathBuf)],
    pub composed: Option<&'a Path>,
    pub jacobian: Option<&'a Path>,
}

/// Reslices images (keeping their stored type), moves meshes (fixed space points to
/// moving space, as Greedy's `-rs`), and writes the composed warp and its Jacobian.
pub fn reslice(job: &Reslice) -> Result<()> {
    let reference = vt_volume::read_header(job.reference)?.geometry;
    for (interpolation, input, output) in job.images {
        let dtype = vt_volume::read_header(input)?.datatype;
        match interpolation {
            Interpolation::Linear => {
                let moving = vt_volume::read_gray(input, None)?;
                let out = vt_transform::reslice_linear(&moving, job.chain, &reference, 0.0);
                vt_volume::write_gray(output, &out, dtype)?;
            }
            Interpolation::Nearest => {
                let moving = vt_volume::read_gray(input, None)?;
                let out = vt_transform::reslice_nearest(&moving, job.chain, &reference, 0.0);
                vt_volume::write_gray(output, &out, dtype)?;
            }
            Interpolation::Label(s) => {
                let labels = vt_volume::read_labels(input, None)?;
                let out = vt_transform::reslice_labels(&labels, job.chain, &reference, sigma(*s));
                vt_volume::write_labels(output, &out, dtype)?;
            }
        }
    }
    // Greedy gives mesh vertices outside a warp's grid zero displacement.
    let point_chain = job.chain.clone().with_outside(vt_transform::Outside::Zero);
    for (input, output) in job.meshes {
        let mesh = vt_mesh::read_mesh(input)?;
        vt_mesh::write_mesh_auto(output, &vt_transform::move_mesh(&mesh, &point_chain))?;
    }
    if job.composed.is_some() || job.jacobian.is_some() {
        let composed = job.chain.to_field(&reference);
        if let Some(path) = job.composed {
            vt_transform::write_warp(path, &composed)?;
        }
        if let Some(path) = job.jacobian {
            let det = composed.jacobian_determinant().map(|&d| d as f32);
            vt_volume::write_gray(path, &det, vt_volume::VoxelType::F32)?;
        }
    }
    Ok(())
}
