use nalgebra::{Point3, Vector3};
use vt_volume::{Geometry, GrayVolume};

use super::*;
use crate::imaging::noise::mean_sd;
use crate::imaging::test_anatomy::SlabInCylinder;

const DIMS: [usize; 3] = [56, 56, 48];
const SPACING: [f64; 3] = [0.4, 0.4, 0.5];

fn grid() -> Geometry {
    let origin = [0, 1, 2].map(|a| -((DIMS[a] - 1) as f64) * SPACING[a] / 2.0);
    Geometry::new(DIMS, SPACING, origin).unwrap()
}

/// A leaflet in the plane y = 0, inside an 8 mm root (the grid is 22 mm wide).
fn anatomy() -> SlabInCylinder {
    SlabInCylinder { radius: 8.0, ..SlabInCylinder::new(Point3::origin(), Vector3::y()) }
}

fn world(g: &Geometry, idx: usize) -> Point3<f64> {
    let [i, j, k] = g.ijk(idx);
    g.voxel_to_world(&Point3::new(i as f64, j as f64, k as f64))
}

/// Voxels of blood ≥ 2.5 mm from the leaflet, the wall and the grid faces.
fn blood_mask(g: &Geometry, a: &SlabInCylinder) -> Vec<bool> {
    (0..g.len())
        .map(|idx| {
            let x = world(g, idx);
            x.coords.xy().norm() < a.radius - 2.5 && x.y.abs() > 2.5 && x.z.abs() < 9.0
        })
        .collect()
}

fn masked(v: &GrayVolume, mask: &[bool]) -> Vec<f32> {
    v.data().iter().zip(mask).filter(|(_, &m)| m).map(|(&x, _)| x).collect()
}

#[test]
fn blood_noise_and_leaflet_levels() {
    let g = grid();
    let a = anatomy();
    let p = CtParams::adult();
    let img = render_ct(&[&a], &g, &p, 3).unwrap();
    assert!(img.data().iter().all(|v| v.fract() == 0.0));
    let mask = blood_mask(&g, &a);
    let blood = masked(&img, &mask);
    assert!(blood.len() > 5000, "{} blood voxels", blood.len());
    let (mean, sd) = mean_sd(&blood);
    // Correlation of neighbours along x in the blood region.
    let (mut acc, mut n) = (0.0, 0usize);
    for idx in 0..g.len() - 1 {
        if mask[idx] && mask[idx + 1] && g.ijk(idx)[0] + 1 < g.dims[0] {
            acc += (img.data()[idx] as f64 - mean) * (img.data()[idx + 1] as f64 - mean);
            n += 1;
        }
    }
    let rho = acc / n as f64 / (sd * sd);
    let leaflet: Vec<f32> = (0..g.len())
        .filter(|&idx| {
            let x = world(&g, idx);
            a.tissue_at(&x, 0.4).leaflet > 0.5 && x.coords.xy().norm() < a.radius - 2.5
        })
        .map(|idx| img.data()[idx])
        .collect();
    let (leaflet_mean, _) = mean_sd(&leaflet);
    eprintln!(
        "CT: blood mean {mean:.1} HU, SD {sd:.1} (target 30), lag-1 correlation {rho:.2}, leaflet {leaflet_mean:.1} HU"
    );
    assert!((300.0..=500.0).contains(&mean), "blood mean {mean}");
    assert!((sd / p.noise_sd_hu - 1.0).abs() < 0.15, "noise SD {sd}");
    assert!(rho > 0.3, "lag-1 correlation {rho}");
    assert!((100.0..=250.0).contains(&leaflet_mean), "leaflet mean {leaflet_mean}");
}

/// Variance (mm²) of the leaflet's intensity dip (blood − HU) along the leaflet
/// normal (y), pooled over the columns inside the root.
fn dip_variance(img: &GrayVolume, a: &SlabInCylinder, blood_hu: f64) -> f64 {
    let g = img.geometry();
    let (mut w, mut w2) = (0.0, 0.0);
    for idx in 0..g.len() {
        let x = world(g, idx);
        if x.x.abs() < a.radius - 3.0 && x.z.abs() < 9.0 && x.y.abs() < 4.0 {
            let dip = blood_hu - img.data()[idx] as f64;
            w += dip;
            w2 += dip * x.y * x.y;
        }
    }
    w2 / w
}

#[test]
fn motion_blur_widens_the_leaflet_by_the_trajectory_variance() {
    let g = grid();
    let a = anatomy();
    let p = CtParams { noise_sd_hu: 0.0, ..CtParams::adult() };
    let still = render_ct(&[&a], &g, &p, 1).unwrap();
    let shifts = [-0.75, -0.375, 0.0, 0.375, 0.75];
    let frames: Vec<SlabInCylinder> = shifts.iter().map(|&s| a.shifted(s)).collect();
    let refs: Vec<&dyn crate::anatomy::Anatomy> = frames.iter().map(|f| f as &dyn crate::anatomy::Anatomy).collect();
    let moving = render_ct(&refs, &g, &p, 1).unwrap();
    let (v_still, v_moving) = (dip_variance(&still, &a, p.blood_hu), dip_variance(&moving, &a, p.blood_hu));
    // Averaging over the shifts convolves the dip with their distribution: variances add.
    let expected = shifts.iter().map(|s| s * s).sum::<f64>() / shifts.len() as f64;
    eprintln!(
        "CT dip σ: still {:.3} mm, moving {:.3} mm; added variance {:.4} (expected {expected:.4})",
        v_still.sqrt(),
        v_moving.sqrt(),
        v_moving - v_still
    );
    assert!(((v_moving - v_still) / expected - 1.0).abs() < 0.1, "added variance {}", v_moving - v_still);
}

#[test]
fn deterministic_across_threads_and_seeds() {
    let g = Geometry::new([32, 32, 24], SPACING, [-6.2, -6.2, -5.75]).unwrap();
    let a = anatomy();
    let run = |threads: usize, seed: u64| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render_ct(&[&a], &g, &CtParams::pediatric(), seed).unwrap())
    };
    let one = run(1, 4);
    assert_eq!(one.data(), run(4, 4).data());
    assert_ne!(one.data(), run(4, 5).data());
}

#[test]
fn empty_trajectory_is_an_error() {
    let err = render_ct(&[], &grid(), &CtParams::adult(), 1).unwrap_err().to_string();
    assert!(err.contains("anatomies"), "{err}");
}
