//! `valvetrack metrics`: agreement of two segmentations (MSD, HD95, Dice).

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{bail, Context, Result};

use super::print_json;

/// Compare two segmentations: MSD, HD95, Hausdorff (mm) and Dice.
///
/// Both label maps must be on the same grid. Reported for all leaflets together and
/// per leaflet.
/// Definitions are those of DeepMind's surface-distance package: surfel-area-weighted
/// distances between the two boundaries; msd = mean of the two directed means.
#[derive(clap::Args)]
pub struct Args {
    /// First label map (e.g. the manual segmentation).
    a: PathBuf,
    /// Second label map (e.g. a propagated segmentation), on the same grid.
    b: PathBuf,
    /// Leaflet names and label values, e.g. `L=1,R=2,N=3`. Default: every non-zero
    /// label present in either map, named by its value.
    #[arg(long, value_parser = parse_label_names)]
    labels: Option<BTreeMap<String, u16>>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

fn parse_label_names(s: &str) -> Result<BTreeMap<String, u16>, String> {
    s.split(',')
        .map(|pair| {
            let (name, value) =
                pair.split_once('=').ok_or_else(|| format!("'{pair}': expected NAME=VALUE, e.g. L=1"))?;
            let value: u16 = value.trim().parse().map_err(|_| format!("'{pair}': label value must be 1–65535"))?;
            Ok((name.trim().to_string(), value))
        })
        .collect()
}

pub fn run(args: Args) -> Result<()> {
    let a = vt_volume::read_labels(&args.a, None)?;
    let b = vt_volume::read_labels(&args.b, None)?;
    let names = match args.labels.clone() {
        Some(n) => n,
        None => {
            let mut values = a.labels();
            values.extend(b.labels());
            values.sort_unstable();
            values.dedup();
            if values.is_empty() {
                bail!("{} and {}: both label maps are empty", args.a.display(), args.b.display());
            }
            values.into_iter().map(|v| (v.to_string(), v)).collect()
        }
    };
    let report = vt_metrics::agreement_report(&a, &b, &names)
        .with_context(|| format!("comparing volume a = {} with volume b = {}", args.a.display(), args.b.display()))?;
    if args.json {
        return print_json(&report);
    }
    println!("{:<8} {:>9} {:>9} {:>9} {:>8}", "region", "MSD mm", "HD95 mm", "HD mm", "Dice");
    let rows = std::iter::once(("all", &report.all)).chain(report.per_label.iter().map(|(k, v)| (k.as_str(), v)));
    for (name, m) in rows {
        println!("{name:<8} {:>9.3} {:>9.3} {:>9.3} {:>8.4}", m.msd_mm, m.hd95_mm, m.hd_mm, m.dice);
    }
    Ok(())
}
