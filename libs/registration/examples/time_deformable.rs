//! Wall time of a 64³ deformable NCC registration (3 levels, 100x50x10) on a synthetic
//! textured pair, greedy, -sv and -svlb modes: `cargo run --release -p vt-registration
//! --example time_deformable -- [threads] [greedy|sv|svlb|all] [size]` (default 2 threads, all modes, 64³;
//! one mode per run gives that mode's peak memory under `/usr/bin/time -v`).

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

/// CPU seconds (user + system, all threads) of this process so far, from /proc/self/stat
/// (Linux, 100 ticks per second); `NaN` elsewhere.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after_name = stat.rsplit(')').next().unwrap_or("");
    let fields: Vec<&str> = after_name.split_whitespace().collect();
    let tick = |i: usize| fields.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(f64::NAN);
    (tick(11) + tick(12)) / 100.0
}

fn main() {
    let threads: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(2);
    let size: usize = std::env::args().nth(3).and_then(|a| a.parse().ok()).unwrap_or(64);
    let spacing = 64.0 / size as f64;
    let g = Geometry::new([size; 3], [spacing; 3], [-0.5 * spacing * (size as f64 - 1.0); 3]).expect("grid");
    let fixed = sample(&g, image);
    let moving = sample(&g, |y| {
        let mut x = *y;
        for _ in 0..60 {
            x = y - warp(&x);
        }
        image(&x)
    });
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
    let all = [DeformableMode::Greedy, DeformableMode::Svf, DeformableMode::SvfLieBracket];
    let modes: Vec<DeformableMode> = match std::env::args().nth(2).as_deref() {
        Some("greedy") => vec![DeformableMode::Greedy],
        Some("sv") => vec![DeformableMode::Svf],
        Some("svlb") => vec![DeformableMode::SvfLieBracket],
        _ => all.to_vec(),
    };
    for mode in modes {
        let params = DeformableParams { mode, ..Default::default() };
        let inputs =
            DeformableInputs { fixed: &fixed, moving: &moving, affine: None, fixed_mask: None, moving_mask: None };
        let (start, cpu_start) = (Instant::now(), cpu_seconds());
        let result = pool.install(|| register_deformable(&inputs, &params, &Silent)).expect("registration");
        let secs = start.elapsed().as_secs_f64();
        let cpu = cpu_seconds() - cpu_start;
        let err: f64 = (0..g.len())
            .map(|n| {
                let x = g.index_to_world(n);
                (result.warp.data()[n] - warp(&x)).norm()
            })
            .sum::<f64>()
            / g.len() as f64;
        // Order-fixed sum of every component: changes when any output bit changes (almost surely).
        let fingerprint: f64 = result.warp.data().iter().map(|v| v.x + 2.0 * v.y + 3.0 * v.z).sum();
        println!(
            "{mode:?}: {secs:.2} s wall, {cpu:.2} s CPU with {threads} threads, mean warp error {err:.3} mm, fingerprint {fingerprint:.17e}"
        );
    }
}
