//! Unit tests of the transform crate, by topic.

mod chain_tests;
mod field_tests;
mod file_tests;
mod inverse_tests;
mod reslice_tests;

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};
use vt_volume::Geometry;

use crate::{Affine, DisplacementField};

/// A rotated, anisotropic grid centred near the origin.
pub(crate) fn oblique_grid(dims: [usize; 3]) -> Geometry {
    let r = Rotation3::from_euler_angles(0.15, -0.3, 0.4).into_inner();
    let spacing = [1.1, 0.9, 1.3];
    let origin = [-(dims[0] as f64) * 0.5, -(dims[1] as f64) * 0.4, -(dims[2] as f64) * 0.6];
    Geometry::with_direction(dims, spacing, origin, r).unwrap()
}

/// A smooth analytic displacement (mm) with components of amplitude `amp` and wavelength 40 mm.
pub(crate) fn smooth_u(x: &Point3<f64>, amp: f64) -> Vector3<f64> {
    let k = 2.0 * std::f64::consts::PI / 40.0;
    Vector3::new(
        amp * (k * x.y + 0.3).sin(),
        amp * (k * x.z - 0.7).sin() * (k * x.x).cos(),
        amp * (k * x.x + 1.1).sin(),
    )
}

pub(crate) fn smooth_field(g: &Geometry, amp: f64) -> DisplacementField {
    DisplacementField::from_fn(g.clone(), |x| smooth_u(x, amp))
}

/// A small non-trivial affine: rotation, anisotropic scale, translation.
pub(crate) fn test_affine() -> Affine {
    let r = Rotation3::from_euler_angles(0.05, 0.08, -0.06).into_inner();
    let s = Matrix3::from_diagonal(&Vector3::new(1.03, 0.97, 1.01));
    Affine::from_parts(&(r * s), &Vector3::new(1.5, -2.0, 0.7))
}

/// Runs `f` in a 1-thread and in a 4-thread rayon pool.
pub(crate) fn run_in_pools<R: Send>(f: impl Fn() -> R + Sync) -> (R, R) {
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let four = rayon::ThreadPoolBuilder::new().num_threads(4).build().unwrap();
    (one.install(&f), four.install(&f))
}

/// Whether a world point lies inside the voxel-centre hull of `g` (with a margin in voxels).
pub(crate) fn inside(g: &Geometry, p: &Point3<f64>, margin: f64) -> bool {
    let v = g.world_to_voxel(p);
    (0..3).all(|a| v[a] >= margin && v[a] <= (g.dims[a] - 1) as f64 - margin)
}
