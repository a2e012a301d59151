//! `valvetrack phantom`: write a synthetic valve case with exact ground truth.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::ValueEnum;
use vt_case::Modality;
use vt_observe::Observer;
use vt_phantom::{Age, CaseSpec, ImageSize, ValveType};

/// Generate a synthetic valve case with exact ground truth.
///
/// Writes open and closed images, leaflet label maps, case.yaml, and truth/
/// (mid-surfaces with (u, v) correspondence, exact strain, root motion).
/// Valves follow the parametric model of PHANTOM.md §2; images look like TEE
/// (speckle, dropout, uint8, 0.6 mm) or CT (HU, correlated noise, motion blur, int16).
/// The same seed gives the same bytes.
#[derive(clap::Args)]
pub struct Args {
    /// Valve morphology: trileaflet, bicuspid (L–R fused, raphe) or unicuspid.
    #[arg(long, value_enum, default_value = "tav")]
    valve: Valve,
    /// Age group; pediatric valves are scaled to an 18 mm annulus, thickness 1.0 mm.
    #[arg(long, value_enum, default_value = "adult")]
    age: AgeArg,
    /// Imaging modality to simulate.
    #[arg(long, value_enum, default_value = "tee")]
    modality: ModalityArg,
    /// Seed of the root motion and the image noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// small: about 64³ voxels (tests); full: realistic (TEE 128×128×112 at 0.6 mm,
    /// CT 200×200×160 at 0.4×0.4×0.5 mm).
    #[arg(long, value_enum, default_value = "full")]
    size: SizeArg,
    /// Output directory (created if needed).
    #[arg(long)]
    out: PathBuf,
    /// Also write a PNG with the mid-slices of both frames and the label contours.
    #[arg(long)]
    preview: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
enum Valve {
    Tav,
    Bav,
    Uav,
}

#[derive(Clone, Copy, ValueEnum)]
enum AgeArg {
    Adult,
    Pediatric,
}

#[derive(Clone, Copy, ValueEnum)]
enum ModalityArg {
    Tee,
    Ct,
}

#[derive(Clone, Copy, ValueEnum)]
enum SizeArg {
    Small,
    Full,
}

pub fn run(args: Args, observer: &dyn Observer) -> Result<()> {
    let spec = CaseSpec {
        valve: match args.valve {
            Valve::Tav => ValveType::Tav,
            Valve::Bav => ValveType::Bav,
            Valve::Uav => ValveType::Uav,
        },
        age: match args.age {
            AgeArg::Adult => Age::Adult,
            AgeArg::Pediatric => Age::Pediatric,
        },
        modality: match args.modality {
            ModalityArg::Tee => Modality::Tee,
            ModalityArg::Ct => Modality::Ct,
        },
        seed: args.seed,
        size: match args.size {
            SizeArg::Small => ImageSize::Small,
            SizeArg::Full => ImageSize::Full,
        },
    };
    let written = vt_phantom::write_case(&spec, &args.out, observer)
        .with_context(|| format!("writing phantom case {} to {}", spec.case_id(), args.out.display()))?;
    if let Some(png) = &args.preview {
        vt_phantom::write_case_preview(&args.out, png).with_context(|| format!("writing {}", png.display()))?;
    }
    let g = &written.grid;
    println!("{}: {}", written.case_id, written.manifest.display());
    println!(
        "  grid {}×{}×{} at {:.2}×{:.2}×{:.2} mm; {} triangles per state",
        g.dims[0], g.dims[1], g.dims[2], g.spacing.x, g.spacing.y, g.spacing.z, written.triangles
    );
    for (name, open, closed) in &written.label_voxels {
        println!("  leaflet {name}: {open} voxels open, {closed} closed");
    }
    Ok(())
}
