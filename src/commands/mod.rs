//! One module per subcommand.

pub mod anonymise;
pub mod audit;
pub mod check;
pub mod cohort;
pub mod convert;
pub mod greedy;
mod greedy_args;
pub mod info;
pub mod keystore;
pub mod launch;
pub mod medial;
pub mod metrics;
pub mod phantom;
pub mod register;
mod registration_steps;
pub mod replay;
pub mod run;
pub mod simulate;
#[cfg(feature = "rerun")]
pub mod view;

use std::path::Path;

/// What kind of file a path names, by its extension.
pub enum FileKind {
    Nifti,
    Mesh,
}

pub fn file_kind(path: &Path) -> anyhow::Result<FileKind> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default().to_ascii_lowercase();
    if name.ends_with(".nii") || name.ends_with(".nii.gz") {
        return Ok(FileKind::Nifti);
    }
    for ext in [".vtk", ".vtp", ".ply", ".stl", ".obj"] {
        if name.ends_with(ext) {
            return Ok(FileKind::Mesh);
        }
    }
    anyhow::bail!(
        "{}: unknown file type; expected a NIfTI volume (.nii, .nii.gz) or a mesh (.vtk, .vtp, .ply, .stl, .obj)",
        path.display()
    )
}

/// Prints a value as pretty JSON on stdout.
pub fn print_json<T: serde::Serialize>(value: &T) -> anyhow::Result<()> {
    println!("{}", serde_json::to_string_pretty(value)?);
    Ok(())
}
