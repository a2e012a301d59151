//! `valvetrack anonymise CASE --out DIR`: a copy of a case without patient data (vt-case
//! `anonymise_case`).

use std::path::PathBuf;

use anyhow::{Context, Result};

/// Write a copy of a case that carries nothing about the patient beyond the images.
///
/// Every NIfTI file of the case is copied with its header text fields (descrip, aux_file,
/// intent_name, db_name, data_type), its header extensions, any bytes after the voxel data
/// and the gzip file name/comment removed; the voxels and the geometry stay bit-identical.
/// The manifest gets the pseudonym --case-id (default "anonymous") and fixed file names
/// (open.nii.gz, seg_open.nii.gz, …); keys it does not define and comments are dropped. A
/// medial surface is re-written as VTK with its leaflet ids and boundary tags only. Nothing
/// else of the case directory is copied. Prints what was removed (fields and counts, never
/// the removed text).
#[derive(clap::Args)]
pub struct Args {
    /// The case: its directory or its case.yaml.
    case: PathBuf,
    /// Output directory (new or empty).
    #[arg(long)]
    out: PathBuf,
    /// The case id of the copy (a study pseudonym); default "anonymous".
    #[arg(long)]
    case_id: Option<String>,
}

pub fn run(args: Args) -> Result<()> {
    let summary = vt_case::anonymise_case(&args.case, &args.out, args.case_id.as_deref())
        .with_context(|| format!("anonymising {}", args.case.display()))?;
    println!("anonymised case written to {}", summary.manifest.display());
    for file in &summary.files {
        let mut removed = Vec::new();
        if let Some(n) = &file.nifti {
            removed.extend(n.cleared_fields.iter().map(|(field, bytes)| format!("{field} ({bytes} characters)")));
            if n.extension_bytes > 0 {
                removed.push(format!("header extensions ({} bytes)", n.extension_bytes));
            }
            if n.trailing_bytes > 0 {
                removed.push(format!("{} bytes after the voxel data", n.trailing_bytes));
            }
            if n.gzip_header_text {
                removed.push("gzip file name/comment".into());
            }
        }
        if file.dropped_arrays > 0 {
            removed.push(format!("{} data arrays", file.dropped_arrays));
        }
        let removed = if removed.is_empty() { "nothing to remove".to_string() } else { removed.join(", ") };
        println!("  {:<20} → {:<18} removed: {removed}", file.field, file.name);
    }
    let case_id = if summary.case_id_replaced { "replaced by the pseudonym" } else { "already the pseudonym" };
    println!("  case_id: {case_id}; file names: fixed names");
    if !summary.dropped_keys.is_empty() {
        println!("  manifest keys dropped (not defined by case.yaml): {}", summary.dropped_keys.join(", "));
    }
    if summary.not_copied > 0 {
        println!("  {} other entries of the case directory not copied", summary.not_copied);
    }
    Ok(())
}
