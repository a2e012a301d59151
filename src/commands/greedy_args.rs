//! Greedy's command line (`greedy -d 3 …`), parsed into what valvetrack runs.
//!
//! Greedy options are single-dash words followed by a fixed or open number of values
//! (GREEDY_NOTES §1, §2.2). This parser accepts the options the paper and GREEDY_NOTES
//! §2.2 use, unchanged, and refuses any other option by name rather than ignoring it.

use std::path::PathBuf;

use anyhow::{anyhow, bail, Context, Result};

/// One entry of a `-it` / `-r` list: a file and Greedy's exponent suffix (`file,-1`).
#[derive(Debug, Clone, PartialEq)]
pub struct TransformArg {
    pub path: PathBuf,
    /// `-1`: inverse of a matrix. Other exponents (roots, powers) are refused.
    pub inverse: bool,
}

/// `-ri` interpolation mode for the following `-rm` images.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Interpolation {
    Linear,
    Nearest,
    /// Per-label Gaussian smoothing with this σ, then argmax (`LABEL 0.2vox`).
    Label(SigmaArg),
}

/// A σ given in voxels (`0.2vox`) or millimetres (`0.5mm`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SigmaArg {
    Voxels(f64),
    Mm(f64),
}

/// `-m` metric.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MetricArg {
    Ssd,
    Ncc([usize; 3]),
    /// `-m MI`: mutual information.
    Mi,
    /// `-m NMI`: normalised mutual information.
    Nmi,
}

/// Deformable update scheme: Greedy's default, `-sv`, `-svlb`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ModeArg {
    #[default]
    Greedy,
    Sv,
    Svlb,
}

/// `-ia…` initialisation of the affine registration.
#[derive(Debug, Clone, PartialEq)]
pub enum InitArg {
    ImageCenters,
    Identity,
    File(PathBuf),
}

/// Everything a Greedy command line says.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GreedyArgs {
    /// `-i fixed moving` pairs.
    pub images: Vec<(PathBuf, PathBuf)>,
    pub output: Option<PathBuf>,
    pub affine: bool,
    pub dof: Option<usize>,
    pub init: Option<InitArg>,
    pub initial_transforms: Vec<TransformArg>,
    pub iterations: Option<Vec<usize>>,
    pub metric: Option<MetricArg>,
    pub sigmas: Option<(SigmaArg, SigmaArg)>,
    pub epsilon: Option<f64>,
    pub mode: ModeArg,
    pub exp_steps: Option<u32>,
    /// `-noise`: NCC noise relative to the intensity range (Greedy's default 0.001 if `None`).
    pub noise: Option<f64>,
    pub inverse_output: Option<PathBuf>,
    /// `-wp`: written warps are rounded to this many voxels (Greedy's default 0.1 if `None`).
    pub warp_precision: Option<f64>,
    pub threads: Option<usize>,
    pub fixed_mask: Option<PathBuf>,
    pub moving_mask: Option<PathBuf>,
    /// Reslicing: `-rf`.
    pub reference: Option<PathBuf>,
    /// `-rm in out`, each with the `-ri` mode in force when it was given.
    pub reslice_images: Vec<(Interpolation, PathBuf, PathBuf)>,
    /// `-rs in out`.
    pub reslice_meshes: Vec<(PathBuf, PathBuf)>,
    /// `-r` chain, in application order.
    pub chain: Vec<TransformArg>,
    pub composed_output: Option<PathBuf>,
    pub jacobian_output: Option<PathBuf>,
}

/// Values up to the next option (a word starting with '-' that is not a number).
fn is_option(word: &str) -> bool {
    word.starts_with('-') && word.parse::<f64>().is_err() && !word.contains(',')
}

struct Words<'a> {
    words: &'a [String],
    at: usize,
}

impl<'a> Words<'a> {
    fn next_option(&mut self) -> Option<&'a str> {
        let w = self.words.get(self.at)?;
        self.at += 1;
        Some(w)
    }

    fn value(&mut self, option: &str, what: &str) -> Result<&'a str> {
        match self.words.get(self.at) {
            Some(w) if !is_option(w) => {
                self.at += 1;
                Ok(w)
            }
            _ => bail!("greedy option {option}: expected {what}"),
        }
    }

    fn values(&mut self, option: &str, what: &str) -> Result<Vec<&'a str>> {
        let mut out = Vec::new();
        while let Some(w) = self.words.get(self.at).filter(|w| !is_option(w)) {
            out.push(w.as_str());
            self.at += 1;
        }
        if out.is_empty() {
            bail!("greedy option {option}: expected {what}");
        }
        Ok(out)
    }

    fn number<T: std::str::FromStr>(&mut self, option: &str, what: &str) -> Result<T> {
        let w = self.value(option, what)?;
        w.parse().map_err(|_| anyhow!("greedy option {option}: '{w}' is not {what}"))
    }
}

fn parse_sigma(option: &str, w: &str) -> Result<SigmaArg> {
    let (number, unit) = if let Some(n) = w.strip_suffix("vox") {
        (n, SigmaArg::Voxels as fn(f64) -> SigmaArg)
    } else if let Some(n) = w.strip_suffix("mm") {
        (n, SigmaArg::Mm as fn(f64) -> SigmaArg)
    } else {
        bail!("greedy option {option}: '{w}' must end in vox or mm, e.g. 1.732vox");
    };
    let v: f64 = number.parse().map_err(|_| anyhow!("greedy option {option}: '{w}' is not a number of vox or mm"))?;
    Ok(unit(v))
}

fn parse_transform(option: &str, w: &str) -> Result<TransformArg> {
    match w.rsplit_once(',') {
        None => Ok(TransformArg { path: w.into(), inverse: false }),
        Some((path, "-1")) => Ok(TransformArg { path: path.into(), inverse: true }),
        Some((_, e)) => bail!("greedy option {option}: exponent ',{e}' in '{w}' is not supported (only ',-1')"),
    }
}

fn parse_iterations(w: &str) -> Result<Vec<usize>> {
    w.split('x')
        .map(|n| n.parse::<usize>().map_err(|_| anyhow!("greedy option -n: '{w}' is not like 100x50x10")))
        .collect()
}

fn parse_radius(w: &str) -> Result<[usize; 3]> {
    let r = parse_iterations(w).with_context(|| format!("greedy option -m NCC: radius '{w}' is not like 2x2x2"))?;
    match r.as_slice() {
        [a, b, c] => Ok([*a, *b, *c]),
        [a] => Ok([*a; 3]),
        _ => bail!("greedy option -m NCC: radius '{w}' needs 3 values, e.g. 2x2x2"),
    }
}

/// Parses the words after `greedy`.
pub fn parse(words: &[String]) -> Result<GreedyArgs> {
    let mut a = GreedyArgs::default();
    let mut interpolation = Interpolation::Linear;
    let mut w = Words { words, at: 0 };
    while let Some(option) = w.next_option() {
        match option {
            "-d" => {
                let d: usize = w.number(option, "the dimension 3")?;
                if d != 3 {
                    bail!("greedy option -d: only 3D images are supported, got {d}");
                }
            }
            "-i" => {
                let f = w.value(option, "a fixed image")?;
                let m = w.value(option, "a moving image after the fixed one")?;
                a.images.push((f.into(), m.into()));
            }
            "-o" => a.output = Some(w.value(option, "an output file")?.into()),
            "-a" => a.affine = true,
            "-dof" => a.dof = Some(w.number(option, "6, 7 or 12")?),
            "-ia-image-centers" => a.init = Some(InitArg::ImageCenters),
            "-ia-identity" => a.init = Some(InitArg::Identity),
            "-ia" => a.init = Some(InitArg::File(w.value(option, "a matrix file")?.into())),
            "-it" => {
                for t in w.values(option, "one or more transform files")? {
                    a.initial_transforms.push(parse_transform(option, t)?);
                }
            }
            "-n" => a.iterations = Some(parse_iterations(w.value(option, "iterations like 100x50x10")?)?),
            "-m" => {
                // Greedy accepts the names in upper or lower case.
                a.metric = Some(match w.value(option, "SSD, NCC, MI or NMI")? {
                    "SSD" | "ssd" => MetricArg::Ssd,
                    "NCC" | "ncc" => MetricArg::Ncc(parse_radius(w.value(option, "an NCC radius like 2x2x2")?)?),
                    "MI" | "mi" => MetricArg::Mi,
                    "NMI" | "nmi" => MetricArg::Nmi,
                    other => bail!("greedy option -m: metric '{other}' is not supported (SSD, NCC, MI, NMI)"),
                })
            }
            "-s" => {
                let s1 = parse_sigma(option, w.value(option, "two sigmas, e.g. 1.732vox 0.707vox")?)?;
                let s2 = parse_sigma(option, w.value(option, "a second sigma, e.g. 0.707vox")?)?;
                a.sigmas = Some((s1, s2));
            }
            "-e" => a.epsilon = Some(w.number(option, "a step size in voxels")?),
            "-sv" => a.mode = ModeArg::Sv,
            "-svlb" => a.mode = ModeArg::Svlb,
            "-exp" => a.exp_steps = Some(w.number(option, "a number of squaring steps")?),
            "-oinv" => a.inverse_output = Some(w.value(option, "an output file")?.into()),
            "-wp" => a.warp_precision = Some(w.number(option, "a precision in voxels (0: exact)")?),
            "-threads" => a.threads = Some(w.number(option, "a thread count")?),
            // Greedy adds Gaussian noise (sd `-noise` × intensity range, seeded by `-seed`,
            // default the clock) to NCC images against 0/0 in flat windows; valvetrack takes
            // the noise's expected effect on the NCC window variances instead (`ncc_noise`),
            // so `-noise` counts and `-seed` changes nothing (the same result for every seed).
            "-seed" => _ = w.number::<u64>(option, "a random seed")?,
            "-noise" => a.noise = Some(w.number(option, "a noise level relative to the intensity range")?),
            "-gm" => a.fixed_mask = Some(w.value(option, "a fixed mask image")?.into()),
            "-mm" => a.moving_mask = Some(w.value(option, "a moving mask image")?.into()),
            "-rf" => a.reference = Some(w.value(option, "a reference image")?.into()),
            "-ri" => {
                interpolation = match w.value(option, "LINEAR, NN or LABEL sigma")? {
                    "LINEAR" => Interpolation::Linear,
                    "NN" => Interpolation::Nearest,
                    "LABEL" => Interpolation::Label(parse_sigma(option, w.value(option, "a sigma, e.g. 0.2vox")?)?),
                    other => bail!("greedy option -ri: '{other}' is not supported (LINEAR, NN, LABEL sigma)"),
                }
            }
            "-rm" => {
                let i = w.value(option, "an input image")?;
                let o = w.value(option, "an output image after the input")?;
                a.reslice_images.push((interpolation, i.into(), o.into()));
            }
            "-rs" => {
                let i = w.value(option, "an input mesh")?;
                let o = w.value(option, "an output mesh after the input")?;
                a.reslice_meshes.push((i.into(), o.into()));
            }
            "-r" => {
                for t in w.values(option, "one or more transform files")? {
                    a.chain.push(parse_transform(option, t)?);
                }
            }
            "-rc" => a.composed_output = Some(w.value(option, "an output warp")?.into()),
            "-rj" => a.jacobian_output = Some(w.value(option, "an output image")?.into()),
            other => {
                bail!("greedy option {other} is not supported by valvetrack greedy (see valvetrack greedy --help)")
            }
        }
    }
    Ok(a)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn words(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn the_papers_affine_command() {
        let a =
            parse(&words("-d 3 -a -dof 12 -ia-image-centers -n 100x50x10 -m NCC 2x2x2 -i f.nii.gz m.nii.gz -o a.mat"))
                .unwrap();
        assert!(a.affine);
        assert_eq!(a.dof, Some(12));
        assert_eq!(a.init, Some(InitArg::ImageCenters));
        assert_eq!(a.iterations, Some(vec![100, 50, 10]));
        assert_eq!(a.metric, Some(MetricArg::Ncc([2, 2, 2])));
        assert_eq!(a.images, vec![("f.nii.gz".into(), "m.nii.gz".into())]);
        assert_eq!(a.output, Some("a.mat".into()));
    }

    #[test]
    fn deformable_with_inverse_and_sigmas() {
        let a = parse(&words(
            "-d 3 -n 100x50x10 -m NCC 2x2x2 -svlb -s 1.732vox 0.5mm -e 0.5 -exp 6 -i f m -it a.mat -o w.nii.gz -oinv wi.nii.gz -threads 2 -seed 7 -noise 0",
        ))
        .unwrap();
        assert_eq!(a.mode, ModeArg::Svlb);
        assert_eq!(a.sigmas, Some((SigmaArg::Voxels(1.732), SigmaArg::Mm(0.5))));
        assert_eq!((a.epsilon, a.exp_steps, a.threads), (Some(0.5), Some(6), Some(2)));
        assert_eq!(a.noise, Some(0.0));
        assert_eq!(a.initial_transforms, vec![TransformArg { path: "a.mat".into(), inverse: false }]);
        assert_eq!(a.inverse_output, Some("wi.nii.gz".into()));
        assert_eq!(a.warp_precision, None);
        assert_eq!(parse(&words("-wp 0 -i f m")).unwrap().warp_precision, Some(0.0));
    }

    #[test]
    fn mutual_information_metrics() {
        for (line, want) in [("-m MI", MetricArg::Mi), ("-m NMI", MetricArg::Nmi), ("-m nmi -a", MetricArg::Nmi)] {
            assert_eq!(parse(&words(line)).unwrap().metric, Some(want), "{line}");
        }
        let a = parse(&words("-d 3 -a -m MI -ia-image-centers -n 100x50x10 -i f m -o a.mat")).unwrap();
        assert_eq!((a.metric, a.affine, a.iterations), (Some(MetricArg::Mi), true, Some(vec![100, 50, 10])));
    }

    #[test]
    fn reslice_lists_keep_their_interpolation_and_order() {
        let a = parse(&words(
            "-d 3 -rf f.nii.gz -rm m.nii.gz o.nii.gz -ri LABEL 0.2vox -rm s.nii.gz so.nii.gz -rs a.vtk b.vtk -rc c.nii.gz -r w.nii.gz a.mat,-1",
        ))
        .unwrap();
        assert_eq!(a.reslice_images[0].0, Interpolation::Linear);
        assert_eq!(a.reslice_images[1].0, Interpolation::Label(SigmaArg::Voxels(0.2)));
        assert_eq!(a.reslice_meshes, vec![("a.vtk".into(), "b.vtk".into())]);
        assert_eq!(
            a.chain,
            vec![
                TransformArg { path: "w.nii.gz".into(), inverse: false },
                TransformArg { path: "a.mat".into(), inverse: true }
            ]
        );
        assert_eq!(a.composed_output, Some("c.nii.gz".into()));
    }

    #[test]
    fn unparsable_options_are_named() {
        for (line, needle) in [
            ("-d 2", "only 3D"),
            ("-n 100xa", "-n"),
            ("-m NCC 2x2", "radius"),
            ("-s 1.7 0.7vox", "vox or mm"),
            ("-i f", "moving image"),
            ("-r w.nii.gz,64", "exponent"),
            ("-foo", "-foo"),
            ("-m WNCC 2x2x2", "WNCC"),
            ("-m", "SSD, NCC, MI or NMI"),
        ] {
            let e = parse(&words(line)).unwrap_err().to_string();
            assert!(e.contains(needle), "{line}: {e}");
        }
    }
}
