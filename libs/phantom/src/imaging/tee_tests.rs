use nalgebra::{Point3, Vector3};
use vt_volume::{Geometry, GrayVolume};

use super::*;
use crate::anatomy::{Anatomy, Tissue};
use crate::imaging::noise::mean_sd;
use crate::imaging::test_anatomy::SlabInCylinder;

const N: usize = 56;
const SPACING: f64 = 0.6;

fn grid() -> Geometry {
    let o = -((N - 1) as f64) * SPACING / 2.0;
    Geometry::new([N; 3], [SPACING; 3], [o; 3]).unwrap()
}

/// The central beam aims at the grid centre (the slab centre), along +y.
fn params() -> TeeParams {
    TeeParams { apex_axial_offset_mm: 0.0, ..TeeParams::default() }
}

fn world(g: &Geometry, idx: usize) -> Point3<f64> {
    let [i, j, k] = g.ijk(idx);
    g.voxel_to_world(&Point3::new(i as f64, j as f64, k as f64))
}

/// Mean image value over voxels well inside the leaflet, away from the wall.
fn leaflet_mean(image: &GrayVolume, anatomy: &SlabInCylinder) -> f64 {
    let g = image.geometry();
    let mut values = Vec::new();
    for idx in 0..g.len() {
        let x = world(g, idx);
        let t = anatomy.tissue_at(&x, SPACING);
        if t.leaflet > 0.5 && x.coords.xy().norm() < anatomy.radius - 3.0 {
            values.push(image.data()[idx]);
        }
    }
    assert!(values.len() > 500, "{} leaflet voxels", values.len());
    mean_sd(&values).0
}

#[test]
fn leaflet_bright_blood_dark_and_oblique_leaflets_drop_out() {
    let g = grid();
    let perpendicular = SlabInCylinder::new(Point3::origin(), Vector3::y());
    let parallel = SlabInCylinder::new(Point3::origin(), Vector3::x());
    let img_perp = render_tee(&perpendicular, &g, &params(), 1).unwrap();
    let img_par = render_tee(&parallel, &g, &params(), 1).unwrap();
    assert!(img_perp.data().iter().all(|&v| (0.0..=255.0).contains(&v) && v.fract() == 0.0));

    let bright = leaflet_mean(&img_perp, &perpendicular);
    let faded = leaflet_mean(&img_par, &parallel);
    assert!((150.0..=255.0).contains(&bright), "perpendicular leaflet mean {bright}");
    assert!(bright >= 2.0 * faded, "parallel leaflet mean {faded} vs perpendicular {bright}");

    // Blood: inside the root, ≥ 3 mm from the leaflet and the wall.
    let mut blood = Vec::new();
    for idx in 0..g.len() {
        let x = world(&g, idx);
        if x.coords.xy().norm() < perpendicular.radius - 3.0 && x.y.abs() > 3.0 {
            blood.push(img_perp.data()[idx]);
        }
    }
    let (blood_mean, _) = mean_sd(&blood);
    assert!(blood_mean < 40.0, "blood mean {blood_mean}");
    eprintln!("TEE means: perpendicular leaflet {bright:.1}, parallel leaflet {faded:.1}, blood {blood_mean:.1}");
}

#[test]
fn wall_and_myocardium_grey_levels() {
    let g = grid();
    let a = SlabInCylinder::new(Point3::origin(), Vector3::y());
    let img = render_tee(&a, &g, &params(), 3).unwrap();
    let sector = params().sector(&a);
    let (mut wall, mut myo) = (Vec::new(), Vec::new());
    for idx in 0..g.len() {
        let x = world(&g, idx);
        if !sector.contains(&sector.beam_point(&x)) {
            continue;
        }
        let t = a.tissue_at(&x, SPACING);
        if t.wall > 0.99 {
            wall.push(img.data()[idx]);
        }
        if t.myocardium > 0.99 && x.coords.xy().norm() > a.radius + a.wall_thickness + 2.0 {
            myo.push(img.data()[idx]);
        }
    }
    let (w, m) = (mean_sd(&wall).0, mean_sd(&myo).0);
    eprintln!("TEE means: wall {w:.1}, myocardium {m:.1}");
    assert!(w >= 150.0, "wall mean {w}");
    assert!((80.0..=180.0).contains(&m), "myocardium mean {m}");
}

/// Uniform tissue filling space: fully developed speckle everywhere.
struct UniformTissue;

impl Anatomy for UniformTissue {
    fn tissue_at(&self, _world: &Point3<f64>, _voxel_mm: f64) -> Tissue {
        Tissue { myocardium: 1.0, ..Tissue::default() }
    }
    fn valve_axis(&self) -> (Point3<f64>, Vector3<f64>) {
        (Point3::origin(), Vector3::z())
    }
}

/// Correlation of the envelope between voxels one step apart along `axis`.
fn lag1_correlation(env: &GrayVolume, mask: &[bool], axis: usize) -> f64 {
    let g = env.geometry();
    let step = [1, g.dims[0], g.dims[0] * g.dims[1]][axis];
    let (mean, sd) = mean_sd(&env.data().iter().zip(mask).filter(|(_, &m)| m).map(|(&v, _)| v).collect::<Vec<_>>());
    let mut acc = 0.0;
    let mut n = 0usize;
    for idx in 0..g.len() - step {
        if mask[idx] && mask[idx + step] && g.ijk(idx)[axis] + 1 < g.dims[axis] {
            acc += (env.data()[idx] as f64 - mean) * (env.data()[idx + step] as f64 - mean);
            n += 1;
        }
    }
    acc / n as f64 / (sd * sd)
}

#[test]
fn speckle_is_rayleigh_and_elongated_laterally() {
    let g = grid();
    let p = TeeParams {
        tgc_compensation: 1.0,
        blood_attenuation_db_cm_mhz: 0.5,
        haze_db: -200.0,
        shadow_db_per_mm: 0.0,
        ..params()
    };
    let env = render_tee_envelope(&UniformTissue, &g, &p, 11).unwrap();
    let sector = p.sector(&UniformTissue);
    let mask: Vec<bool> = (0..g.len()).map(|idx| sector.contains(&sector.beam_point(&world(&g, idx)))).collect();
    let inside: Vec<f32> = env.data().iter().zip(&mask).filter(|(_, &m)| m).map(|(&v, _)| v).collect();
    assert!(inside.len() > 50_000);
    let (mean, sd) = mean_sd(&inside);
    let snr = mean / sd;
    let rayleigh = (std::f64::consts::PI / (4.0 - std::f64::consts::PI)).sqrt();
    eprintln!(
        "speckle SNR {snr:.3} (Rayleigh {rayleigh:.3}), mean power {:.2} dB",
        10.0 * (inside.iter().map(|&v| (v as f64).powi(2)).sum::<f64>() / inside.len() as f64).log10()
    );
    assert!((snr / rayleigh - 1.0).abs() < 0.10, "SNR {snr}");
    // Beam runs along +y at the centre: axial speckle is finer than lateral.
    let (lat_x, axial_y, lat_z) =
        (lag1_correlation(&env, &mask, 0), lag1_correlation(&env, &mask, 1), lag1_correlation(&env, &mask, 2));
    eprintln!("envelope lag-1 correlation: x {lat_x:.2}, y (axial) {axial_y:.2}, z {lat_z:.2}");
    assert!(lat_x > 0.4 && lat_z > 0.4, "lateral correlation {lat_x} {lat_z}");
    assert!(axial_y < 0.25, "axial correlation {axial_y}");
}

#[test]
fn zero_outside_the_sector_and_echo_inside() {
    let g = grid();
    let a = SlabInCylinder::new(Point3::origin(), Vector3::y());
    let p = TeeParams { sector_half_angles_deg: [25.0, 30.0], ..params() };
    let img = render_tee(&a, &g, &p, 5).unwrap();
    let sector = p.sector(&a);
    let (mut outside, mut inside_tissue, mut inside_lit) = (0usize, 0usize, 0usize);
    for idx in 0..g.len() {
        let x = world(&g, idx);
        if sector.contains(&sector.beam_point(&x)) {
            if a.tissue_at(&x, SPACING).myocardium > 0.99 {
                inside_tissue += 1;
                inside_lit += (img.data()[idx] > 0.0) as usize;
            }
        } else {
            outside += 1;
            assert_eq!(img.data()[idx], 0.0, "voxel {idx} outside the sector");
        }
    }
    assert!(outside > 1000, "{outside} voxels outside the sector");
    assert!(inside_lit as f64 > 0.99 * inside_tissue as f64, "{inside_lit} of {inside_tissue} tissue voxels lit");
}

#[test]
fn same_seed_same_bits_on_any_thread_count() {
    let g = Geometry::new([40; 3], [SPACING; 3], [-11.7; 3]).unwrap();
    let a = SlabInCylinder::new(Point3::origin(), Vector3::new(0.3, 1.0, 0.2));
    let run = |threads: usize, seed: u64| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render_tee(&a, &g, &params(), seed).unwrap())
    };
    let one = run(1, 9);
    assert_eq!(one.data(), run(4, 9).data());
    assert_ne!(one.data(), run(4, 10).data());
}

#[test]
fn bad_parameters_are_named() {
    let g = grid();
    let a = SlabInCylinder::new(Point3::origin(), Vector3::y());
    let p = TeeParams { dropout_floor: 1.5, ..params() };
    let err = render_tee(&a, &g, &p, 1).unwrap_err().to_string();
    assert!(err.contains("dropout_floor"), "{err}");
    let far = TeeParams { apex_distance_mm: 400.0, depth_mm: 100.0, ..params() };
    assert!(matches!(render_tee(&a, &g, &far, 1), Err(ImagingError::Grid(_))));
}

#[test]
fn probe_inside_the_grid_and_tiny_grids_render() {
    // Apex 5 mm behind the centre, inside the grid: everything behind the probe is zero.
    let g = Geometry::new([24; 3], [SPACING; 3], [-6.9; 3]).unwrap();
    let a = SlabInCylinder::new(Point3::origin(), Vector3::y());
    let p = TeeParams { apex_distance_mm: 5.0, ..params() };
    let img = render_tee(&a, &g, &p, 2).unwrap();
    for idx in 0..g.len() {
        if world(&g, idx).y < -5.0 {
            assert_eq!(img.data()[idx], 0.0);
        }
    }
    assert!(img.data().iter().any(|&v| v > 100.0));
    let one = Geometry::new([1, 1, 1], [SPACING; 3], [0.0, 0.0, 0.0]).unwrap();
    let single = render_tee(&a, &one, &params(), 2).unwrap();
    assert_eq!(single.data().len(), 1);
}

#[test]
fn shadowing_loss_grows_with_the_echo_power_crossed() {
    // Uniform myocardium (−15 dB): the shadow loss grows by shadow × 10^(−1.5) dB per mm
    // of depth; same seed, so the speckle cancels in the ratio of the two images.
    let g = grid();
    let p0 = TeeParams { shadow_db_per_mm: 0.0, haze_db: -200.0, ..params() };
    let p1 = TeeParams { shadow_db_per_mm: 10.0, ..p0.clone() };
    let e0 = render_tee_envelope(&UniformTissue, &g, &p0, 4).unwrap();
    let e1 = render_tee_envelope(&UniformTissue, &g, &p1, 4).unwrap();
    let sector = p0.sector(&UniformTissue);
    let ratio_db = |depth: f64| {
        let (mut a, mut b) = (0.0, 0.0);
        for idx in 0..g.len() {
            let bp = sector.beam_point(&world(&g, idx));
            if sector.contains(&bp) && (bp.r - depth).abs() < 1.0 {
                a += (e1.data()[idx] as f64).powi(2);
                b += (e0.data()[idx] as f64).powi(2);
            }
        }
        10.0 * (a / b).log10()
    };
    let measured = ratio_db(30.0) - ratio_db(50.0);
    let expected = 10.0 * 10f64.powf(-1.5) * 20.0;
    eprintln!("shadow loss 30 → 50 mm: {measured:.2} dB (expected {expected:.2})");
    assert!((measured / expected - 1.0).abs() < 0.05, "{measured}");
}
