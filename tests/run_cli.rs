//! End-to-end tests of `valvetrack run` and `valvetrack cohort CASES…` on a small phantom:
//! every promised output file is there and readable, the report carries the evaluation
//! against the closed segmentation, and a broken case in a cohort is listed, not fatal.

use std::fs;
use std::path::Path;
use std::process::Output;

mod common;
use common::{valvetrack, QUICK};

fn ok(run: &Output) -> String {
    let stdout = String::from_utf8_lossy(&run.stdout).to_string();
    assert!(run.status.success(), "stdout: {stdout}\nstderr: {}", String::from_utf8_lossy(&run.stderr));
    stdout
}

fn png_size(path: &Path) -> (u32, u32) {
    let decoder = png::Decoder::new(fs::File::open(path).unwrap());
    let reader = decoder.read_info().unwrap();
    (reader.info().width, reader.info().height)
}

#[test]
fn run_writes_every_output_and_cohort_lists_a_broken_case() {
    let tmp = tempfile::tempdir().unwrap();
    let case = tmp.path().join("case");
    ok(&valvetrack(&[&"phantom", &"--size", &"small", &"--seed", &"3", &"--out", &case]));
    let params = tmp.path().join("quick.json");
    fs::write(&params, QUICK).unwrap();
    let out = tmp.path().join("out");
    let stdout = ok(&valvetrack(&[&"run", &case.join("case.yaml"), &"--out", &out, &"--params", &params]));
    assert!(stdout.contains("MSD direct"), "{stdout}");

    let report: serde_json::Value = serde_json::from_slice(&fs::read(out.join("report.json")).unwrap()).unwrap();
    let seg = &report["segmentation"];
    let (direct, proposed) = (seg["direct"]["msd_mm"].as_f64().unwrap(), seg["proposed"]["msd_mm"].as_f64().unwrap());
    assert!(direct > 0.0 && proposed > 0.0, "{seg}");
    let improvement = seg["improvement"].as_f64().unwrap();
    assert!((improvement - (1.0 - proposed / direct)).abs() < 1e-12);
    for leaflet in ["all", "L", "R", "N"] {
        for mode in ["exact", "paper"] {
            let mean = report["strain"][mode][leaflet]["areal"]["mean"].as_f64();
            assert!(mean.is_some_and(f64::is_finite), "{mode} {leaflet}: {}", report["strain"]);
        }
    }
    let md = fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains(&format!("{direct:.2}")) && md.contains(&format!("{proposed:.2}")), "{md}");

    let open = vt_mesh::read_mesh(out.join("open_medial.vtk")).unwrap();
    let tracked = vt_mesh::read_mesh(out.join("tracked_closed.vtk")).unwrap();
    assert_eq!(open.triangles, tracked.triangles, "the tracked mesh keeps the open mesh's order");
    assert!(tracked.cell_data.iter().any(|a| a.name == "exact_effective"));
    for name in ["segmentation_direct.nii.gz", "segmentation_proposed.nii.gz", "transforms/phi3_affine.mat"] {
        assert!(out.join(name).is_file(), "{name} missing");
    }
    for figure in ["strain_exact.png", "strain_paper.png", "closed_slices.png"] {
        let (w, h) = png_size(&out.join(figure));
        assert!(w > 100 && h > 100, "{figure}: {w}×{h}");
    }

    // A cohort of a case that cannot be read and the report just written.
    let broken = tmp.path().join("missing/case.yaml");
    let cohort = tmp.path().join("cohort");
    let stdout = ok(&valvetrack(&[&"cohort", &broken, &"--from-reports", &out, &"--out", &cohort]));
    assert!(stdout.contains("1 cases, 1 failed"), "{stdout}");
    let md = fs::read_to_string(cohort.join("cohort.md")).unwrap();
    assert!(md.contains("missing/case.yaml"), "{md}");
    assert!(md.contains(&format!("{direct:.2}")), "{md}");
}
