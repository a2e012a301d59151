//! `valvetrack greedy …`: Greedy's command lines, unchanged, run by valvetrack's engine.

use anyhow::{bail, Result};
use vt_observe::{Event, Observer};
use vt_registration::{AffineInit, AffineParams, DeformableMode, DeformableParams, Dof, Metric, SmoothingSigma};

use super::greedy_args::{self, GreedyArgs, InitArg, MetricArg, ModeArg, SigmaArg};
use super::registration_steps::{self as steps, DeformableOutputs, Reslice};

/// Run a Greedy command line with valvetrack's registration engine.
///
/// Accepts the options of the paper and GREEDY_NOTES §2.2 as Greedy spells them:
///   affine:      -d 3 -a -dof 12 -ia-image-centers -n 100x50x10 -m NCC 2x2x2|SSD|MI|NMI -i F M -o A.mat
///   deformable:  -d 3 -n 100x50x10 -m NCC 2x2x2 [-sv|-svlb] [-s 1.732vox 0.707vox] [-e 1]
///                [-exp 6] -i F M -it A.mat -o W.nii.gz [-oinv Winv.nii.gz] [-gm mask] [-mm mask]
///                [-wp 0.1] (written warps rounded to 0.1 voxel as Greedy does; -wp 0: exact)
///   NCC noise:   -noise X (default 0.001): taken as its expected effect on the NCC window
///                variances, so it damps flat windows as Greedy's noise does, without noise
///   accepted everywhere, no result depends on them: -threads N, -seed N (valvetrack adds no
///                noise to the images, so its result is the same for every seed)
///   reslicing:   -d 3 -rf REF [-ri LINEAR|NN|LABEL 0.2vox] -rm IN OUT … [-rs MESH OUT]
///                [-rc COMPOSED.nii.gz] [-rj JAC.nii.gz] -r W.nii.gz A.mat[,-1] …
/// Files are Greedy's: RAS 4x4 .mat (or ITK transform files), LPS warps in NIfTI. The
/// deformable stage prints Greedy's `Level L  Iter I    Energy = E` lines on stdout.
/// Options without a default here take Greedy's defaults (-n 100x100, -m SSD, -ia-identity).
#[derive(clap::Args)]
pub struct Args {
    /// The Greedy options, e.g. `-d 3 -a -i fixed.nii.gz moving.nii.gz -o affine.mat`.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, required = true)]
    options: Vec<String>,
}

/// Prints the deformable stage's iterations on stdout as Greedy does
/// (`Level 000  Iter 00000    Energy = 0.553563`), so logs of the two tools can be read,
/// parsed and compared alike; every event also goes on to `inner` (the progress bars).
struct GreedyLog<'a> {
    inner: &'a dyn Observer,
    metric: Metric,
}

impl GreedyLog<'_> {
    /// Greedy's "Energy" from our cost: the similarity it maximises for NCC and MI (our
    /// costs are their negatives), the mean squared difference for SSD.
    fn energy(&self, cost: f64) -> f64 {
        match self.metric {
            Metric::Ssd => cost,
            Metric::Ncc { .. } | Metric::Mi | Metric::Nmi => -cost,
        }
    }
}

impl Observer for GreedyLog<'_> {
    fn event(&self, event: Event<'_>) {
        if let Event::Value { stage: "deformable", name, iteration, value } = event {
            if let Some(level) = name.strip_prefix("cost level ") {
                let level: u64 = level.parse().unwrap_or(0);
                // A closed stdout (`| head`) must not stop the registration: no println!.
                let line = format!("Level {level:03}  Iter {iteration:05}    Energy = {:.6}\n", self.energy(value));
                let _ = std::io::Write::write_all(&mut std::io::stdout().lock(), line.as_bytes());
            }
        }
        self.inner.event(event);
    }
}

/// Greedy's default `-wp`: warps are written rounded to 0.1 voxel (GREEDY_NOTES §1.9).
const GREEDY_WARP_PRECISION: f64 = 0.1;

fn sigma(s: SigmaArg) -> SmoothingSigma {
    match s {
        SigmaArg::Voxels(v) => SmoothingSigma::Voxels(v),
        SigmaArg::Mm(v) => SmoothingSigma::Mm(v),
    }
}

fn metric(m: Option<MetricArg>) -> Metric {
    match m {
        None | Some(MetricArg::Ssd) => Metric::Ssd,
        Some(MetricArg::Ncc(radius)) => Metric::Ncc { radius },
        Some(MetricArg::Mi) => Metric::Mi,
        Some(MetricArg::Nmi) => Metric::Nmi,
    }
}

fn affine_params(a: &GreedyArgs) -> Result<AffineParams> {
    let dof = match a.dof.unwrap_or(12) {
        12 => Dof::Affine12,
        7 => Dof::Similarity7,
        6 => Dof::Rigid6,
        other => bail!("greedy option -dof: {other} is not 6, 7 or 12"),
    };
    let init = match &a.init {
        None | Some(InitArg::Identity) => AffineInit::Identity,
        Some(InitArg::ImageCenters) => AffineInit::ImageCenters,
        Some(InitArg::File(p)) => AffineInit::from_matrix(&vt_transform::read_affine(p)?.matrix),
    };
    Ok(AffineParams {
        dof,
        init,
        iterations: a.iterations.clone().unwrap_or_else(|| vec![100, 100]),
        metric: metric(a.metric),
        ncc_noise: a.noise.unwrap_or(vt_registration::GREEDY_NCC_NOISE),
        ..AffineParams::default()
    })
}

fn deformable_params(a: &GreedyArgs) -> DeformableParams {
    let defaults = DeformableParams::greedy();
    let (sigma_update, sigma_field) =
        a.sigmas.map_or((defaults.sigma_update, defaults.sigma_field), |(s1, s2)| (sigma(s1), sigma(s2)));
    DeformableParams {
        iterations: a.iterations.clone().unwrap_or(defaults.iterations.clone()),
        metric: metric(a.metric),
        sigma_update,
        sigma_field,
        epsilon: a.epsilon.map_or(defaults.epsilon.clone(), |e| vec![e]),
        mode: match a.mode {
            ModeArg::Greedy => DeformableMode::Greedy,
            ModeArg::Sv => DeformableMode::Svf,
            ModeArg::Svlb => DeformableMode::SvfLieBracket,
        },
        exp_steps: a.exp_steps.unwrap_or(defaults.exp_steps),
        ncc_noise: a.noise.unwrap_or(vt_registration::GREEDY_NCC_NOISE),
        ..defaults
    }
}

pub fn run(args: Args, observer: &dyn Observer) -> Result<()> {
    let a = greedy_args::parse(&args.options)?;
    let observer = &GreedyLog { inner: observer, metric: metric(a.metric) };
    if let Some(n) = a.threads {
        // The global pool can be built once; a second call (tests) keeps the first.
        let _ = rayon::ThreadPoolBuilder::new().num_threads(n.max(1)).build_global();
    }
    if let Some(reference) = &a.reference {
        let chain = steps::read_chain(&a.chain)?;
        return steps::reslice(&Reslice {
            reference,
            chain: &chain,
            images: &a.reslice_images,
            meshes: &a.reslice_meshes,
            composed: a.composed_output.as_deref(),
            jacobian: a.jacobian_output.as_deref(),
        });
    }
    let (fixed, moving) = match a.images.as_slice() {
        [(f, m)] => (f, m),
        [] => bail!("greedy: nothing to do: give -i FIXED MOVING (registration) or -rf REFERENCE (reslicing)"),
        _ => bail!("greedy: several -i pairs (multi-channel registration) are not supported; give one pair"),
    };
    let Some(output) = &a.output else { bail!("greedy: -o OUTPUT is required for a registration") };
    if a.affine {
        steps::affine(fixed, moving, a.fixed_mask.as_ref(), &affine_params(&a)?, output, observer)?;
    } else {
        let initial = steps::initial_affine(&a.initial_transforms)?;
        steps::deformable(
            fixed,
            moving,
            initial.as_ref(),
            (a.fixed_mask.as_ref(), a.moving_mask.as_ref()),
            &deformable_params(&a),
            DeformableOutputs {
                warp: output,
                inverse: a.inverse_output.as_deref(),
                precision: a.warp_precision.unwrap_or(GREEDY_WARP_PRECISION),
            },
            observer,
        )?;
    }
    Ok(())
}
