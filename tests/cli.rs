//! End-to-end tests of the `valvetrack` binary: bad input gives a clear error naming
//! the file and what is wrong (never a panic), and phantoms are reproducible bit for bit.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use vt_volume::{Geometry, GrayVolume, LabelVolume, VoxelType};

mod common;
use common::valvetrack;

/// Asserts a clean failure: exit code 1, no panic, and every `needle` in stderr.
fn assert_clear_error(out: &Output, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "expected a failure, got {:?}; stderr: {stderr}", out.status);
    assert!(!stderr.contains("panicked"), "panicked: {stderr}");
    for n in needles {
        assert!(stderr.contains(n), "stderr should mention '{n}': {stderr}");
    }
}

fn small_volume() -> GrayVolume {
    let g = Geometry::new([12, 10, 8], [0.6, 0.6, 0.6], [1.0, 2.0, 3.0]).unwrap();
    let data = (0..g.len()).map(|i| (i % 251) as f32).collect();
    GrayVolume::from_vec(g, data).unwrap()
}

fn write_small_nii(dir: &Path, name: &str) -> PathBuf {
    let p = dir.join(name);
    vt_volume::write_gray(&p, &small_volume(), VoxelType::U8).unwrap();
    p
}

fn patch_i16(bytes: &mut [u8], offset: usize, value: i16) {
    bytes[offset..offset + 2].copy_from_slice(&value.to_le_bytes());
}

fn patch_f32(bytes: &mut [u8], offset: usize, value: f32) {
    bytes[offset..offset + 4].copy_from_slice(&value.to_le_bytes());
}

#[test]
fn truncated_gzip_nifti_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_small_nii(dir.path(), "vol.nii.gz");
    let bytes = fs::read(&p).unwrap();
    fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
    let out = valvetrack(&[&"convert", &p, &dir.path().join("o.nii")]);
    assert_clear_error(&out, &["vol.nii.gz"]);
}

#[test]
fn truncated_plain_nifti_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_small_nii(dir.path(), "vol.nii");
    let bytes = fs::read(&p).unwrap();
    fs::write(&p, &bytes[..bytes.len() - 100]).unwrap();
    let out = valvetrack(&[&"convert", &p, &dir.path().join("o.nii")]);
    assert_clear_error(&out, &["vol.nii"]);
}

#[test]
fn zero_and_negative_spacing_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (name, spacing) in [("zero.nii", 0.0f32), ("negative.nii", -0.5)] {
        let p = write_small_nii(dir.path(), name);
        let mut bytes = fs::read(&p).unwrap();
        // No sform/qform: the grid comes from pixdim alone (NIfTI method 1).
        patch_i16(&mut bytes, 252, 0); // qform_code
        patch_i16(&mut bytes, 254, 0); // sform_code
        patch_f32(&mut bytes, 80, spacing); // pixdim[1]
        fs::write(&p, &bytes).unwrap();
        let out = valvetrack(&[&"info", &p]);
        assert_clear_error(&out, &[name, "pixdim"]);
    }
}

#[test]
fn five_dimensional_file_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_small_nii(dir.path(), "vector.nii");
    let mut bytes = fs::read(&p).unwrap();
    // A 3-component vector image (as Greedy writes warps): dim[0] = 5, dim[5] = 3,
    // with all three components' bytes present. A scalar reader must refuse it.
    patch_i16(&mut bytes, 40, 5);
    patch_i16(&mut bytes, 48, 1);
    patch_i16(&mut bytes, 50, 3);
    let data = bytes[352..].to_vec();
    bytes.extend_from_slice(&data);
    bytes.extend_from_slice(&data);
    fs::write(&p, &bytes).unwrap();
    let out = valvetrack(&[&"convert", &p, &dir.path().join("o.nii")]);
    assert_clear_error(&out, &["vector.nii", "dim"]);
}

#[test]
fn not_a_nifti_file_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("text.nii");
    fs::write(&p, "this is not an image, just some text that is long enough to look like a header ".repeat(8)).unwrap();
    let out = valvetrack(&[&"info", &p]);
    assert_clear_error(&out, &["text.nii"]);
}

fn write_case(dir: &Path, manifest: &str, seg_grid: Option<Geometry>) -> PathBuf {
    let img = small_volume();
    vt_volume::write_gray(dir.join("open.nii.gz"), &img, VoxelType::U8).unwrap();
    vt_volume::write_gray(dir.join("closed.nii.gz"), &img, VoxelType::U8).unwrap();
    let g = seg_grid.unwrap_or_else(|| img.geometry().clone());
    let mut seg = LabelVolume::filled(g, 0);
    for (i, v) in seg.data_mut().iter_mut().enumerate().take(300) {
        *v = (i % 3) as u16 + 1;
    }
    vt_volume::write_labels(dir.join("seg_open.nii.gz"), &seg, VoxelType::U16).unwrap();
    let p = dir.join("case.yaml");
    fs::write(&p, manifest).unwrap();
    p
}

const MANIFEST: &str = "case_id: T1\ngroup: adult-trileaflet\nmodality: tee\nopen_image: open.nii.gz\n\
closed_image: closed.nii.gz\nopen_segmentation: seg_open.nii.gz\nleaflet_labels: {L: 1, R: 2, N: 3}\n";

#[test]
fn check_accepts_a_valid_case() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_case(dir.path(), MANIFEST, None);
    let out = valvetrack(&[&"check", &p, &"--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["case_id"], "T1");
}

#[test]
fn manifest_with_a_missing_field_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_case(dir.path(), &MANIFEST.replace("modality: tee\n", ""), None);
    let out = valvetrack(&[&"check", &p]);
    assert_clear_error(&out, &["case.yaml", "modality"]);
}

#[test]
fn segmentation_on_another_grid_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let other = Geometry::new([12, 10, 8], [0.6, 0.6, 0.7], [1.0, 2.0, 3.0]).unwrap();
    let p = write_case(dir.path(), MANIFEST, Some(other));
    let out = valvetrack(&[&"check", &p]);
    assert_clear_error(&out, &["seg_open.nii.gz", "grid"]);
}

fn files_of(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.strip_prefix(dir).unwrap().to_path_buf(), fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn phantom_is_reproducible_bit_for_bit_and_seed_dependent() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, seed: &str, threads: &str| {
        let out_dir = dir.path().join(name);
        let out = Command::new(env!("CARGO_BIN_EXE_valvetrack"))
            .env("RAYON_NUM_THREADS", threads)
            .args(["--quiet", "phantom", "--valve", "bav", "--modality", "ct", "--size", "small", "--seed", seed])
            .arg("--out")
            .arg(&out_dir)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        files_of(&out_dir)
    };
    let a = run("a", "5", "1");
    let b = run("b", "5", "2");
    assert!(a.len() >= 8, "expected a complete case, got {:?}", a.iter().map(|f| &f.0).collect::<Vec<_>>());
    assert_eq!(a, b, "same seed, different thread count: outputs differ");
    let c = run("c", "6", "2");
    let image =
        |files: &[(PathBuf, Vec<u8>)]| files.iter().find(|f| f.0 == Path::new("open.nii.gz")).unwrap().1.clone();
    assert_ne!(image(&a), image(&c), "another seed must give another image");
}

#[test]
fn simulate_refuses_a_mesh_without_an_annulus() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = vt_mesh::TriMesh::new(
        vec![[0.0, 0.0, 0.0].into(), [1.0, 0.0, 0.0].into(), [0.0, 1.0, 0.0].into()],
        vec![[0, 1, 2]],
        1,
    )
    .unwrap();
    let p = dir.path().join("untagged.vtk");
    vt_mesh::write_mesh_auto(&p, &mesh).unwrap();
    let out = valvetrack(&[&"simulate", &p, &"--out", &dir.path().join("sim")]);
    assert_clear_error(&out, &["untagged.vtk", "attached"]);
}

#[test]
fn simulate_closes_a_coarse_valve_without_interpenetration() {
    let dir = tempfile::tempdir().unwrap();
    let spec = vt_phantom::PhantomSpec {
        radial_intervals: 6,
        ..vt_phantom::PhantomSpec::new(vt_phantom::ValveType::Tav, vt_phantom::Age::Adult)
    };
    let phantom = vt_phantom::Phantom::build(&spec).unwrap();
    let p = dir.path().join("open.vtk");
    vt_mesh::write_mesh_auto(&p, &phantom.open_valve_mesh).unwrap();
    let sim = dir.path().join("sim");
    let out = valvetrack(&[&"simulate", &p, &"--out", &sim, &"--end-s", &"0.06", &"--ramp-s", &"0.04"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8_lossy(&out.stdout);
    // "minimum mid-surface gap G mm": the leaflets meet but stay about one thickness (1.2 mm) apart.
    let gap: f64 = stdout
        .split("minimum mid-surface gap ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no gap reported: {stdout}"));
    assert!(gap > 0.95 * 1.2 && gap < 1.5, "gap {gap} mm: {stdout}");
    let frame = vt_mesh::read_mesh(sim.join("frame_0000.vtk")).unwrap();
    assert!(frame.cell_array("areal_stretch").is_some() && frame.cell_array("green_lagrange").is_some());
}
