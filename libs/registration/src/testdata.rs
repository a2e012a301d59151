//! Synthetic test images evaluated analytically in world space, so a known transform
//! gives an exactly known moving image (no interpolation in the ground truth).

use nalgebra::{Point3, Vector3};
use vt_volume::{Geometry, GrayVolume};

/// A grid of `dims` with `spacing`, centred on the world origin.
pub(crate) fn centred_grid(dims: [usize; 3], spacing: [f64; 3]) -> Geometry {
    let origin = [0, 1, 2].map(|a| -0.5 * (dims[a] - 1) as f64 * spacing[a]);
    Geometry::new(dims, spacing, origin).expect("valid test grid")
}

/// A smooth image with structure: anisotropic Gaussian blobs of different sizes and
/// signs inside a soft ellipsoid, in a box of about ±`extent` mm.
pub(crate) fn blobs(p: &Point3<f64>, extent: f64) -> f64 {
    const BLOBS: [([f64; 3], [f64; 3], f64); 8] = [
        ([0.30, 0.20, -0.10], [0.12, 0.10, 0.15], 1.0),
        ([-0.35, 0.10, 0.20], [0.10, 0.16, 0.10], 0.8),
        ([0.05, -0.40, 0.05], [0.15, 0.08, 0.12], 0.9),
        ([-0.10, -0.05, -0.35], [0.09, 0.12, 0.09], -0.6),
        ([0.20, -0.20, 0.35], [0.08, 0.08, 0.10], 0.7),
        ([-0.25, 0.35, -0.25], [0.10, 0.09, 0.08], 0.6),
        ([0.00, 0.05, 0.00], [0.20, 0.18, 0.16], 0.5),
        ([0.40, 0.40, 0.10], [0.07, 0.07, 0.07], -0.5),
    ];
    let q = p.coords / extent;
    let mut v = 0.0;
    for (c, s, a) in BLOBS {
        let d = Vector3::new((q.x - c[0]) / s[0], (q.y - c[1]) / s[1], (q.z - c[2]) / s[2]);
        v += a * (-0.5 * d.norm_squared()).exp();
    }
    let r2 = (q.x / 0.85).powi(2) + (q.y / 0.9).powi(2) + (q.z / 0.75).powi(2);
    let inside = 1.0 / (1.0 + (12.0 * (r2 - 1.0)).exp());
    // Texture everywhere at a few voxels' wavelength: NCC needs structure at its window's scale
    // (in flat windows the 1e-2 variance regulariser dominates and biases the optimum).
    let tau = std::f64::consts::TAU;
    let texture = (tau * q.x / 0.45 + 0.5).sin() * (tau * q.y / 0.38).sin() * (tau * q.z / 0.52 + 1.0).cos();
    v + 0.4 * inside + 0.25 * texture
}

/// The image `value(world point)` on grid `g`.
pub(crate) fn sample_image(g: &Geometry, value: impl Fn(&Point3<f64>) -> f64) -> GrayVolume {
    let data = (0..g.len())
        .map(|n| {
            let [i, j, k] = g.ijk(n);
            value(&g.voxel_to_world(&Point3::new(i as f64, j as f64, k as f64))) as f32
        })
        .collect();
    GrayVolume::from_vec(g.clone(), data).expect("sized test image")
}
