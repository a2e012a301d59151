//! `anonymise_case`: a copy of a case that carries nothing about the patient beyond the
//! images themselves (patient-data hygiene, issue 9).
//!
//! What is removed:
//! - every NIfTI file: the header text fields (`vt_volume::nifti_io::TEXT_FIELDS`: descrip,
//!   aux_file, intent_name, db_name, data_type), the header extensions (DICOM tags some
//!   converters keep), bytes after the voxel data, the gzip header's file name and comment.
//!   Voxel bytes and every geometry field stay bit-identical.
//! - the manifest: `case_id` is replaced by the pseudonym given; the file names become fixed
//!   names (`open.nii.gz`, `seg_open.nii.gz`, …, as the phantom writes them), so a file named
//!   after the patient loses its name; keys the manifest does not define (other tools'
//!   `patient_name`, `birth_date`, …) and comments are dropped (the manifest is written fresh).
//!   Kept, because the method needs them and they name no one: group, modality, frames,
//!   leaflet labels, thickness, pressure.
//! - the medial surface, when the case has one: re-written as VTK legacy ASCII (fixed title,
//!   vertices bit-exact) with the leaflet ids and boundary tags only; other data arrays,
//!   whose names and values are free, are dropped.
//! Nothing else of the case directory is copied (a phantom's `truth/`, notes, DICOM folders).
//!
//! The summary names fields and counts, never a removed value: it is printed and may be
//! logged.

use std::path::{Path, PathBuf};

use vt_mesh::{read_mesh, write_mesh, MeshFormat};
use vt_volume::nifti_io::{anonymise_nifti, AnonymisedNifti};

use crate::{manifest_path, save_manifest, Case, CaseError, Manifest, MANIFEST_KEYS};

/// The case id an anonymised case gets when no pseudonym is given.
pub const ANONYMOUS_CASE_ID: &str = "anonymous";

/// One file of the anonymised case.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AnonymisedFile {
    /// The manifest key that names it.
    pub field: &'static str,
    /// Its name in the output directory.
    pub name: String,
    /// What was removed from a NIfTI file (`None` for the medial surface).
    pub nifti: Option<AnonymisedNifti>,
    /// Data arrays dropped from the medial surface.
    pub dropped_arrays: usize,
}

/// What [`anonymise_case`] wrote and removed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AnonymiseSummary {
    /// The new manifest.
    pub manifest: PathBuf,
    pub files: Vec<AnonymisedFile>,
    /// Whether `case_id` was changed.
    pub case_id_replaced: bool,
    /// Keys of the original manifest that the manifest does not define, dropped.
    pub dropped_keys: Vec<String>,
    /// Entries of the case directory that the manifest does not name, not copied.
    pub not_copied: usize,
}

/// The fixed output name of the file under a manifest key (`ext` from the source).
fn fixed_name(field: &str, ext: &str) -> String {
    let stem = match field {
        "open_image" => "open",
        "closed_image" => "closed",
        "image" => "image",
        "open_segmentation" => "seg_open",
        "closed_segmentation" => "seg_closed",
        _ => "medial",
    };
    format!("{stem}.{ext}")
}

fn nifti_ext(path: &Path) -> &'static str {
    let gz = path.file_name().is_some_and(|n| n.to_string_lossy().to_ascii_lowercase().ends_with(".gz"));
    if gz {
        "nii.gz"
    } else {
        "nii"
    }
}

/// Writes an anonymised copy of the case at `case_path` (its directory or `case.yaml`) into
/// `out_dir`, which must be new or empty; `case_id` is the pseudonym of the copy
/// ([`ANONYMOUS_CASE_ID`] when `None`). Every file is written atomically; the manifest last,
/// so a directory without `case.yaml` is an unfinished copy.
pub fn anonymise_case(case_path: &Path, out_dir: &Path, case_id: Option<&str>) -> Result<AnonymiseSummary, CaseError> {
    let (case, _) = Case::load(manifest_path(case_path))?;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| CaseError::Io { path, source }
    };
    if std::fs::read_dir(out_dir).is_ok_and(|mut entries| entries.next().is_some()) {
        return Err(CaseError::Io {
            path: out_dir.to_path_buf(),
            source: std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                "already holds files; the anonymised case goes into a new or empty directory",
            ),
        });
    }
    std::fs::create_dir_all(out_dir).map_err(io(out_dir))?;
    let original = &case.manifest;
    let mut manifest = original.clone();
    let mut files = Vec::new();
    let mut nifti = |field: &'static str, src: &Path| -> Result<PathBuf, CaseError> {
        let name = fixed_name(field, nifti_ext(src));
        let removed =
            anonymise_nifti(src, out_dir.join(&name)).map_err(|source| case.volume_error(field, src, source))?;
        files.push(AnonymisedFile { field, name: name.clone(), nifti: Some(removed), dropped_arrays: 0 });
        Ok(PathBuf::from(name))
    };
    match (&original.image, &original.open_image, &original.closed_image) {
        (Some(cine), _, _) => manifest.image = Some(nifti("image", &case.resolve(cine))?),
        (None, Some(open), Some(closed)) => {
            manifest.open_image = Some(nifti("open_image", &case.resolve(open))?);
            manifest.closed_image = Some(nifti("closed_image", &case.resolve(closed))?);
        }
        _ => {}
    }
    manifest.open_segmentation = nifti("open_segmentation", &case.open_segmentation())?;
    if let Some(closed) = case.closed_segmentation() {
        manifest.closed_segmentation = Some(nifti("closed_segmentation", &closed)?);
    }
    if let Some(surface) = case.medial_surface() {
        let mut mesh = read_mesh(&surface).map_err(|source| CaseError::Mesh {
            manifest: case.manifest_path.clone(),
            field: "medial_surface".into(),
            file: surface.clone(),
            source,
        })?;
        let dropped_arrays = mesh.point_data.len() + mesh.cell_data.len();
        mesh.point_data.clear();
        mesh.cell_data.clear();
        let name = fixed_name("medial_surface", "vtk");
        let dst = out_dir.join(&name);
        write_mesh(&dst, &mesh, MeshFormat::VtkAscii).map_err(|source| CaseError::Mesh {
            manifest: case.manifest_path.clone(),
            field: "medial_surface".into(),
            file: dst.clone(),
            source,
        })?;
        files.push(AnonymisedFile { field: "medial_surface", name: name.clone(), nifti: None, dropped_arrays });
        manifest.medial_surface = Some(PathBuf::from(name));
    }
    let pseudonym = case_id.unwrap_or(ANONYMOUS_CASE_ID);
    manifest.case_id = pseudonym.to_string();
    let dropped_keys = unknown_keys(&case.manifest_path)?;
    let named: Vec<PathBuf> = named_files(&case, original);
    let not_copied = count_not_copied(&case.dir, &case.manifest_path, &named);
    let manifest_out = out_dir.join("case.yaml");
    save_manifest(&manifest_out, &manifest)?;
    Ok(AnonymiseSummary {
        manifest: manifest_out,
        files,
        case_id_replaced: original.case_id != pseudonym,
        dropped_keys,
        not_copied,
    })
}

/// The top-level keys of the manifest file that [`Manifest`] does not define.
fn unknown_keys(manifest_path: &Path) -> Result<Vec<String>, CaseError> {
    let text = std::fs::read_to_string(manifest_path)
        .map_err(|source| CaseError::Io { path: manifest_path.to_path_buf(), source })?;
    let value: serde_yaml::Value = serde_yaml::from_str(&text).map_err(|e| CaseError::Manifest {
        path: manifest_path.to_path_buf(),
        message: format!("not valid YAML: {e}"),
    })?;
    let keys = value.as_mapping().into_iter().flat_map(|m| m.keys());
    Ok(keys
        .map(|k| k.as_str().map_or_else(|| "(a non-string key)".to_string(), str::to_string))
        .filter(|k| !MANIFEST_KEYS.contains(&k.as_str()))
        .collect())
}

/// Every file the manifest names, resolved.
fn named_files(case: &Case, m: &Manifest) -> Vec<PathBuf> {
    [&m.image, &m.open_image, &m.closed_image, &m.closed_segmentation, &m.medial_surface]
        .into_iter()
        .flatten()
        .chain(std::iter::once(&m.open_segmentation))
        .map(|p| case.resolve(p))
        .collect()
}

/// Entries of the case directory that are neither the manifest nor a file it names.
fn count_not_copied(dir: &Path, manifest: &Path, named: &[PathBuf]) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else { return 0 };
    let same = |a: &Path, b: &Path| a == b || a.canonicalize().ok().is_some_and(|a| b.canonicalize().ok() == Some(a));
    entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| !same(p, manifest) && !named.iter().any(|n| same(p, n)))
        .count()
}
