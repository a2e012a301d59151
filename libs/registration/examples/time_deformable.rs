//! Wall time of a 64³ deformable NCC registration (3 levels, 100x50x10) on a synthetic
//! textured pair, greedy and -svlb modes: `cargo run --release -p vt-registration
//! --example time_deformable -- [threads]` (default 2 threads).

use std::time::Instant;

use nalgebra::{Point3, Vector3};
use vt_observe::Silent;
use vt_registration::{register_deformable, DeformableInputs, DeformableMode, DeformableParams};
use vt_volume::{Geometry, GrayVolume};

fn image(p: &Point3<f64>) -> f64 {
    let t = std::f64::consts::TAU;
    let q = p.coords / 32.0;
    let blob = (-(q.norm_squared()) / 0.3).exp();
    blob + 0.25 * (t * q.x / 0.45).sin() * (t * q.y / 0.38).sin() * (t * q.z / 0.52 + 1.0).cos()
}

fn warp(p: &Point3<f64>) -> Vector3<f64> {
    let t = std::f64::consts::TAU;
    let q = p.coords / 40.0;
    2.5 * Vector3::new((t * q.y + 0.4).sin(), (t * q.z + 1.1).sin(), (t * q.x - 0.7).sin())
}

fn sample(g: &Geometry, f: impl Fn(&Point3<f64>) -> f64) -> GrayVolume {
    let data = (0..g.len())
        .map(|n| {
            let [i, j, k] = g.ijk(n);
            f(&g.voxel_to_world(&Point3::new(i as f64, j as f64, k as f64))) as f32
        })
        .collect();
    GrayVolume::from_vec(g.clone(), data).expect("sized")
}

fn main() {
    let threads: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(2);
    let g = Geometry::new([64; 3], [1.0; 3], [-31.5; 3]).expect("grid");
    let fixed = sample(&g, image);
    let moving = sample(&g, |y| {
        let mut x = *y;
        for _ in 0..60 {
            x = y - warp(&x);
        }
        image(&x)
    });
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    for mode in [DeformableMode::Greedy, DeformableMode::Svf, DeformableMode::SvfLieBracket] {
        let params = DeformableParams { mode, ..Default::default() };
        let inputs =
            DeformableInputs { fixed: &fixed, moving: &moving, affine: None, fixed_mask: None, moving_mask: None };
        let start = Instant::now();
        let result = pool.install(|| register_deformable(&inputs, &params, &Silent)).expect("registration");
        let secs = start.elapsed().as_secs_f64();
        let err: f64 = (0..g.len())
            .map(|n| {
                let [i, j, k] = g.ijk(n);
                let x = g.voxel_to_world(&Point3::new(i as f64, j as f64, k as f64));
                (result.warp.data()[n] - warp(&x)).norm()
            })
            .sum::<f64>()
            / g.len() as f64;
        println!("{mode:?}: {secs:.2} s wall with {threads} threads, mean warp error {err:.3} mm");
    }
}
