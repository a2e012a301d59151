//! `valvetrack check`: validate a case before running it.

use std::path::PathBuf;

use anyhow::Result;

use super::print_json;

/// Validate a case before running it.
///
/// Files exist and parse, image and segmentation grids match, every leaflet label is
/// present and mapped, 4D frame indices are in range. Prints a summary (grids, label
/// voxel counts, thickness and pressure with defaults applied, warnings).
#[derive(clap::Args)]
pub struct Args {
    /// The case manifest (case.yaml).
    case: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> Result<()> {
    let summary = vt_case::check_case(&args.case)?;
    if args.json {
        print_json(&summary)
    } else {
        println!("{summary}");
        Ok(())
    }
}
