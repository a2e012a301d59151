//! `check_case` on small cases written to a temporary directory.

use std::path::{Path, PathBuf};

use vt_case::{check_case, CaseError};
use vt_volume::{write_gray, write_labels, Geometry, GrayVolume, LabelVolume, Volume, VoxelType};

const DIMS: [usize; 3] = [16, 14, 12];

fn grid(origin_z: f64) -> Geometry {
    Geometry::new(DIMS, [0.6, 0.6, 0.8], [-4.0, -3.5, origin_z]).unwrap()
}

fn gray(g: &Geometry, level: f32) -> GrayVolume {
    let mut v = Volume::filled(g.clone(), 0f32);
    for (n, x) in v.data_mut().iter_mut().enumerate() {
        *x = level + (n % 7) as f32;
    }
    v
}

/// Leaflet boxes: label l occupies x in [4l−2, 4l], y 3..9, z 2..8 (7·6·6 = 3·6·6 voxels each).
fn segmentation(g: &Geometry, labels: &[u16]) -> LabelVolume {
    let mut v = Volume::filled(g.clone(), 0u16);
    for &l in labels {
        let x0 = 4 * (l as usize % 4) - 2;
        for k in 2..8 {
            for j in 3..9 {
                for i in x0..x0 + 3 {
                    *v.get_mut(i, j, k) = l;
                }
            }
        }
    }
    v
}

const MANIFEST: &str = "\
case_id: PHANTOM-1
group: adult-trileaflet
modality: ct
open_image: open.nii.gz
closed_image: closed.nii.gz
open_segmentation: seg_open.nii.gz
closed_segmentation: seg_closed.nii.gz
leaflet_labels: {L: 1, R: 2, N: 3}
pressure_mmhg: 80
";

/// A valid two-file case; returns (tempdir, manifest path).
fn write_case(manifest: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let g = grid(2.0);
    write_gray(dir.path().join("open.nii.gz"), &gray(&g, 10.0), VoxelType::I16).unwrap();
    write_gray(dir.path().join("closed.nii.gz"), &gray(&g, 20.0), VoxelType::I16).unwrap();
    write_labels(dir.path().join("seg_open.nii.gz"), &segmentation(&g, &[1, 2, 3]), VoxelType::U16).unwrap();
    write_labels(dir.path().join("seg_closed.nii.gz"), &segmentation(&g, &[1, 2, 3]), VoxelType::U8).unwrap();
    let path = dir.path().join("case.yaml");
    std::fs::write(&path, manifest).unwrap();
    (dir, path)
}

/// A 4D NIfTI of `frames` copies of one frame: a 3D file with dim[0] = 4 and dim[4] = frames.
fn write_cine(path: &Path, frame: &GrayVolume, frames: usize) {
    let tmp = path.with_extension("3d.nii");
    write_gray(&tmp, frame, VoxelType::I16).unwrap();
    let mut bytes = std::fs::read(&tmp).unwrap();
    std::fs::remove_file(&tmp).unwrap();
    let data = bytes[352..].to_vec();
    bytes[40..42].copy_from_slice(&4i16.to_le_bytes());
    bytes[48..50].copy_from_slice(&(frames as i16).to_le_bytes());
    for _ in 1..frames {
        bytes.extend_from_slice(&data);
    }
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn valid_case_is_summarised() {
    let (dir, path) = write_case(MANIFEST);
    let s = check_case(&path).unwrap();
    assert_eq!(s.case_id, "PHANTOM-1");
    assert_eq!(s.files.len(), 4);
    assert_eq!(s.files[0].field, "open_image");
    assert_eq!(s.files[0].path, dir.path().join("open.nii.gz"));
    assert_eq!(s.files[0].grid.dims, DIMS);
    assert!((s.files[0].grid.spacing_mm[2] - 0.8).abs() < 1e-6);
    assert_eq!(s.leaflets.len(), 3);
    for l in &s.leaflets {
        assert_eq!((l.open_voxels, l.closed_voxels), (108, Some(108)), "{l:?}");
    }
    assert_eq!((s.thickness_mm, s.thickness_is_default), (1.2, true));
    assert_eq!((s.pressure_mmhg, s.pressure_is_default), (80.0, false));
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let text = s.to_string();
    assert!(text.starts_with("case PHANTOM-1 (adult-trileaflet, ct)"), "{text}");
    assert!(text.contains("R = label 2: open 108 voxels, closed 108 voxels"), "{text}");
    assert!(text.contains("thickness: 1.2 mm (group default)"), "{text}");
    assert!(text.contains("16×14×12 voxels, spacing 0.600×0.600×0.800 mm"), "{text}");
    let json = serde_json::to_value(&s).unwrap();
    assert_eq!(json["group"], "adult-trileaflet");
    assert_eq!(json["leaflets"][1]["name"], "N");
}

#[test]
fn segmentation_on_another_grid_is_refused() {
    let (dir, path) = write_case(MANIFEST);
    let shifted = grid(2.5);
    write_labels(dir.path().join("seg_open.nii.gz"), &segmentation(&shifted, &[1, 2, 3]), VoxelType::U16).unwrap();
    let err = check_case(&path).unwrap_err();
    assert!(matches!(err, CaseError::GridMismatch { .. }), "{err}");
    let msg = err.to_string();
    assert!(msg.contains("`open_image` ("), "{msg}");
    assert!(msg.contains("and `open_segmentation` ("), "{msg}");
    assert!(msg.contains("seg_open.nii.gz) are on different grids"), "{msg}");
    assert!(
        msg.contains("origin (-4.00, -3.50, 2.00) mm vs") && msg.contains("origin (-4.00, -3.50, 2.50) mm"),
        "{msg}"
    );
}

#[test]
fn missing_leaflet_label_is_named() {
    let (dir, path) = write_case(MANIFEST);
    write_labels(dir.path().join("seg_open.nii.gz"), &segmentation(&grid(2.0), &[1, 3]), VoxelType::U16).unwrap();
    let err = check_case(&path).unwrap_err();
    let seg = dir.path().join("seg_open.nii.gz");
    assert_eq!(
        err.to_string(),
        format!(
            "{}: field `open_segmentation`: leaflet label(s) R = 2 from `leaflet_labels` have no voxel in {}",
            path.display(),
            seg.display()
        )
    );
}

#[test]
fn unmapped_label_is_named() {
    let manifest = MANIFEST.replace("{L: 1, R: 2, N: 3}", "{L: 1, N: 3}");
    let (dir, path) = write_case(&manifest);
    let _ = dir;
    let err = check_case(&path).unwrap_err();
    assert!(matches!(err, CaseError::UnmappedLabels { .. }), "{err}");
    assert!(
        err.to_string().contains("seg_open.nii.gz contains label value(s) 2 that `leaflet_labels` does not map"),
        "{err}"
    );
}

#[test]
fn cine_frames_are_checked() {
    let manifest = MANIFEST.replace(
        "open_image: open.nii.gz\nclosed_image: closed.nii.gz\n",
        "image: cine.nii\nopen_frame: 0\nclosed_frame: 5\n",
    );
    let (dir, path) = write_case(&manifest);
    let cine = dir.path().join("cine.nii");
    write_cine(&cine, &gray(&grid(2.0), 5.0), 3);
    let err = check_case(&path).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "{}: field `closed_frame`: frame 5 is out of range: {} has 3 frames (valid 0..=2)",
            path.display(),
            cine.display()
        )
    );
    std::fs::write(&path, manifest.replace("closed_frame: 5", "closed_frame: 2")).unwrap();
    let s = check_case(&path).unwrap();
    assert_eq!((s.files[0].frame, s.files[1].frame, s.files[1].frames), (Some(0), Some(2), 3));
}

#[test]
fn a_4d_file_in_the_two_file_form_is_refused() {
    let (dir, path) = write_case(MANIFEST);
    write_cine(&dir.path().join("open.nii.gz"), &gray(&grid(2.0), 5.0), 2);
    let err = check_case(&path).unwrap_err();
    assert!(err.to_string().contains("field `open_image`: ") && err.to_string().contains("is 4D (2 frames)"), "{err}");
}

#[test]
fn missing_files_are_named() {
    let (dir, path) = write_case(MANIFEST);
    std::fs::remove_file(dir.path().join("closed.nii.gz")).unwrap();
    let err = check_case(&path).unwrap_err();
    assert!(matches!(err, CaseError::MissingFile { .. }));
    assert!(
        err.to_string().contains("field `closed_image`: file ")
            && err.to_string().ends_with("closed.nii.gz does not exist"),
        "{err}"
    );

    let (_dir2, path2) = write_case(&format!("{MANIFEST}medial_surface: medial.vtk\n"));
    let err = check_case(&path2).unwrap_err();
    assert!(err.to_string().contains("field `medial_surface`"), "{err}");
}

#[test]
fn unreadable_segmentation_names_field_and_file() {
    let (dir, path) = write_case(MANIFEST);
    std::fs::write(dir.path().join("seg_closed.nii.gz"), b"not a nifti").unwrap();
    let err = check_case(&path).unwrap_err();
    assert!(matches!(err, CaseError::Volume { .. }));
    assert!(err.to_string().contains("field `closed_segmentation`: "), "{err}");
}
