//! Robustness to what manual segmentations are like: holes, one-voxel spurs, leaflets
//! touching at the commissures, uneven thickness, anisotropic voxels. Each perturbed
//! segmentation of an adult TAV (TEE grid, 0.75 mm voxels) must still meet the numbers.

mod common;

use std::sync::OnceLock;

use common::*;
use nalgebra::Point3;
use vt_case::Modality;
use vt_medial::{extract_medial_surface, MedialParams};
use vt_phantom::{Age, ValveType};
use vt_volume::{Geometry, LabelVolume};

fn case() -> &'static PhantomCase {
    static CASE: OnceLock<PhantomCase> = OnceLock::new();
    CASE.get_or_init(|| make_case(ValveType::Tav, Age::Adult, Modality::Tee))
}

fn world(g: &Geometry, i: usize) -> Point3<f64> {
    let [x, y, z] = g.ijk(i);
    g.voxel_to_world(&Point3::new(x as f64, y as f64, z as f64))
}

/// The 6-neighbour labels of voxel i.
fn neighbours(seg: &LabelVolume, i: usize) -> Vec<u16> {
    let g = seg.geometry();
    let [x, y, z] = g.ijk(i);
    let mut out = Vec::new();
    for (a, d) in [(0, -1i64), (0, 1), (1, -1), (1, 1), (2, -1), (2, 1)] {
        let mut c = [x as i64, y as i64, z as i64];
        c[a] += d;
        if (0..3).all(|k| c[k] >= 0 && c[k] < g.dims[k] as i64) {
            out.push(*seg.get(c[0] as usize, c[1] as usize, c[2] as usize));
        }
    }
    out
}

/// Extracts from a perturbed segmentation and compares with the truth.
fn check(seg: &LabelVolume, what: &str) -> Report {
    let case = case();
    let params = MedialParams::default();
    let medial = extract_medial_surface(seg, &case.labels, case.thickness, &params, &vt_observe::Silent).unwrap();
    // Dice against the unperturbed segmentation: the mesh must reproduce the valve, not the damage.
    let report = evaluate(&medial.mesh, &case.truth, &case.seg, case.thickness, params.edge_mm);
    eprintln!("{what}: {report:?}");
    report
}

fn assert_all(report: &Report, what: &str, known: &[&str]) {
    let failures: Vec<_> = report.failures(3).into_iter().filter(|f| !known.contains(f)).collect();
    assert!(failures.is_empty(), "{what}: {failures:?}");
}

#[test]
fn holes_are_bridged() {
    let case = case();
    let mut seg = case.seg.clone();
    let (u, v) = (case.truth.point_array("u").unwrap(), case.truth.point_array("v").unwrap());
    let centres: Vec<Point3<f64>> = (0..case.truth.vertices.len())
        .filter(|&k| (u.values[k] - 0.5).abs() < 0.03 && (v.values[k] - 0.5).abs() < 0.03)
        .map(|k| case.truth.vertices[k])
        .collect();
    assert!(centres.len() >= 3);
    let g = seg.geometry().clone();
    let mut removed = 0;
    for (i, l) in seg.data_mut().iter_mut().enumerate() {
        if *l != 0 && centres.iter().any(|c| (world(&g, i) - c).norm() < 1.6) {
            *l = 0;
            removed += 1;
        }
    }
    assert!(removed > 20);
    let r = check(&seg, "holes");
    assert_all(&r, "holes", &[]);
}

#[test]
fn one_voxel_spurs_are_ignored() {
    let mut seg = case().seg.clone();
    let g = seg.geometry().clone();
    let leaflet: Vec<usize> = (0..g.len()).filter(|&i| seg.data()[i] != 0).collect();
    for &i in leaflet.iter().step_by(leaflet.len() / 25) {
        let [x, y, z] = g.ijk(i);
        let label = seg.data()[i];
        for k in 1..=3 {
            if x + k < g.dims[0] {
                *seg.get_mut(x + k, y, z) = label;
            }
        }
    }
    let r = check(&seg, "spurs");
    assert_all(&r, "spurs", &[]);
}

#[test]
fn touching_commissures_are_separated_by_label() {
    let mut seg = case().seg.clone();
    for _ in 0..2 {
        let before = seg.clone();
        for i in 0..before.data().len() {
            if before.data()[i] != 0 {
                continue;
            }
            let mut n: Vec<u16> = neighbours(&before, i).into_iter().filter(|&l| l != 0).collect();
            n.sort_unstable();
            n.dedup();
            if n.len() >= 2 {
                seg.data_mut()[i] = n[0];
            }
        }
    }
    let r = check(&seg, "touching commissures");
    assert_all(&r, "touching commissures", &[]);
}

#[test]
fn uneven_thickness_is_tolerated() {
    let mut seg = case().seg.clone();
    let before = seg.clone();
    let g = seg.geometry().clone();
    let centre = g.center();
    for i in 0..before.data().len() {
        if before.data()[i] == 0 && world(&g, i).x > centre.x {
            if let Some(&l) = neighbours(&before, i).iter().find(|&&l| l != 0) {
                seg.data_mut()[i] = l;
            }
        }
    }
    let r = check(&seg, "uneven thickness");
    assert!(r.min_angle >= 20.0, "{}", r.min_angle);
    assert_all(&r, "uneven thickness", &[]);
}

#[test]
fn anisotropic_voxels_work() {
    let mut spec = vt_phantom::PhantomSpec::new(ValveType::Tav, Age::Adult);
    spec.motion.seed = 3;
    let phantom = vt_phantom::Phantom::build(&spec).unwrap();
    let (lo, hi) = phantom.open_mesh.bounding_box().unwrap();
    let spacing = [0.5, 0.5, 1.0];
    let origin = lo - nalgebra::Vector3::repeat(2.0);
    let dims = [0, 1, 2].map(|a| ((hi[a] - lo[a] + 4.0) / spacing[a]).ceil() as usize + 1);
    let grid = Geometry::new(dims, spacing, [origin.x, origin.y, origin.z]).unwrap();
    let seg = vt_mesh::rasterise_shell_labels(&phantom.open_mesh, phantom.thickness_mm, &grid).unwrap();
    let labels: Vec<u16> = phantom.labels.values().copied().collect();
    let params = MedialParams::default();
    let medial = extract_medial_surface(&seg, &labels, phantom.thickness_mm, &params, &vt_observe::Silent).unwrap();
    let report = evaluate(&medial.mesh, &phantom.open_mesh, &seg, phantom.thickness_mm, params.edge_mm);
    eprintln!("anisotropic 0.5×0.5×1.0: {report:?}");
    let failures = report.failures(labels.len());
    assert!(failures.is_empty(), "anisotropic: {failures:?}");
}
