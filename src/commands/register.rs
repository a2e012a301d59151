//! `valvetrack register`: affine then deformable registration with the paper's settings.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::ValueEnum;
use vt_observe::Observer;
use vt_registration::{AffineParams, DeformableMode, DeformableParams, Dof, Metric};
use vt_transform::{Chain, Transform};

use super::greedy_args::{Interpolation, SigmaArg};
use super::registration_steps::{self as steps, DeformableOutputs, Reslice};

/// Register a moving image to a fixed one: affine, then deformable.
///
/// Defaults are the paper's Greedy settings: affine (12 DOF) initialised at the image
/// centres, multi-resolution 100x50x10, NCC radius 2 (SSD for binary images),
/// stationary velocity field with the Lie bracket. Writes into --out:
/// affine.mat (fixed RAS → moving RAS), warp.nii.gz and warp_inv.nii.gz (Greedy's LPS
/// warps on the fixed grid), moved.nii.gz (the moving image in fixed space) and, with
/// --moving-segmentation, moved_segmentation.nii.gz (label interpolation, 0.2 voxel).
/// Every file works with Greedy: `greedy -rf F -rm M out -r warp.nii.gz affine.mat`.
#[derive(clap::Args)]
pub struct Args {
    #[arg(long)]
    fixed: PathBuf,
    #[arg(long)]
    moving: PathBuf,
    /// Output directory (created if needed).
    #[arg(long)]
    out: PathBuf,
    /// Similarity metric: ncc (grayscale), ssd (binary images), mi or nmi (mutual information,
    /// normalised mutual information: for pairs whose intensities differ, e.g. two modalities).
    #[arg(long, value_enum, default_value = "ncc")]
    metric: MetricArg,
    /// NCC window radius r: a (2r+1)³ box.
    #[arg(long, default_value_t = 2)]
    ncc_radius: usize,
    /// NCC: Greedy's `-noise` (relative to the 1–99 % intensity range), taken as its expected
    /// effect on the window variances (no random noise); 0 turns it off.
    #[arg(long, default_value_t = vt_registration::GREEDY_NCC_NOISE)]
    ncc_noise: f64,
    /// Degrees of freedom of the affine stage: 12, 7 or 6.
    #[arg(long, default_value_t = 12)]
    dof: usize,
    /// Iterations per pyramid level, coarsest first.
    #[arg(long, default_value = "100x50x10")]
    iterations: String,
    /// Deformable scheme: greedy (compositive), sv (stationary velocity), svlb (with Lie bracket).
    #[arg(long, value_enum, default_value = "svlb")]
    mode: ModeArg,
    /// Stop after the affine stage.
    #[arg(long)]
    affine_only: bool,
    #[arg(long)]
    fixed_mask: Option<PathBuf>,
    #[arg(long)]
    moving_mask: Option<PathBuf>,
    /// A label map on the moving grid to carry into fixed space.
    #[arg(long)]
    moving_segmentation: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
enum MetricArg {
    Ncc,
    Ssd,
    Mi,
    Nmi,
}

#[derive(Clone, Copy, ValueEnum)]
enum ModeArg {
    Greedy,
    Sv,
    Svlb,
}

pub fn run(args: Args, observer: &dyn Observer) -> Result<()> {
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let iterations: Vec<usize> = args
        .iterations
        .split('x')
        .map(|n| n.parse().with_context(|| format!("--iterations '{}': expected e.g. 100x50x10", args.iterations)))
        .collect::<Result<_>>()?;
    let metric = match args.metric {
        MetricArg::Ncc => Metric::Ncc { radius: [args.ncc_radius; 3] },
        MetricArg::Ssd => Metric::Ssd,
        MetricArg::Mi => Metric::Mi,
        MetricArg::Nmi => Metric::Nmi,
    };
    let dof = match args.dof {
        12 => Dof::Affine12,
        7 => Dof::Similarity7,
        6 => Dof::Rigid6,
        other => anyhow::bail!("--dof {other}: expected 12, 7 or 6"),
    };
    let affine_params = AffineParams {
        dof,
        iterations: iterations.clone(),
        metric,
        ncc_noise: args.ncc_noise,
        ..AffineParams::default()
    };
    let affine_path = args.out.join("affine.mat");
    let affine =
        steps::affine(&args.fixed, &args.moving, args.fixed_mask.as_ref(), &affine_params, &affine_path, observer)?;
    let mut chain = vec![Transform::Affine(affine.clone())];
    if !args.affine_only {
        let params = DeformableParams {
            iterations,
            metric,
            mode: match args.mode {
                ModeArg::Greedy => DeformableMode::Greedy,
                ModeArg::Sv => DeformableMode::Svf,
                ModeArg::Svlb => DeformableMode::SvfLieBracket,
            },
            ncc_noise: args.ncc_noise,
            ..DeformableParams::default()
        };
        let (warp_path, inverse_path) = (args.out.join("warp.nii.gz"), args.out.join("warp_inv.nii.gz"));
        let warp = steps::deformable(
            &args.fixed,
            &args.moving,
            Some(&affine),
            (args.fixed_mask.as_ref(), args.moving_mask.as_ref()),
            &params,
            DeformableOutputs { warp: &warp_path, inverse: Some(&inverse_path), precision: 0.0 },
            observer,
        )?;
        chain.insert(0, Transform::field(warp));
    }
    let mut images = vec![(Interpolation::Linear, args.moving.clone(), args.out.join("moved.nii.gz"))];
    if let Some(seg) = &args.moving_segmentation {
        images.push((
            Interpolation::Label(SigmaArg::Voxels(0.2)),
            seg.clone(),
            args.out.join("moved_segmentation.nii.gz"),
        ));
    }
    steps::reslice(&Reslice {
        reference: &args.fixed,
        chain: &Chain::new(chain)?,
        images: &images,
        meshes: &[],
        composed: None,
        jacobian: None,
    })?;
    println!("registration written to {}", args.out.display());
    Ok(())
}
