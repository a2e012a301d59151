//! Shapes shared by the metrics tests.

use vt_volume::{BinaryVolume, Geometry, Volume};

/// A bumpy ellipsoid mask (a ripple makes the surface irregular) on an axis-aligned
/// grid with origin 0.
pub fn blob(dims: [usize; 3], spacing: [f64; 3], centre: [f64; 3], radii: [f64; 3]) -> BinaryVolume {
    let g = Geometry::new(dims, spacing, [0.0; 3]).unwrap();
    let mut data = Vec::with_capacity(g.len());
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let p = [i as f64 * spacing[0], j as f64 * spacing[1], k as f64 * spacing[2]];
                let r: f64 = (0..3).map(|a| ((p[a] - centre[a]) / radii[a]).powi(2)).sum();
                // A bumpy ellipsoid: a ripple makes the surface irregular.
                let ripple = 0.15 * (3.0 * p[0]).sin() * (2.0 * p[1]).cos();
                data.push(u8::from(r < 1.0 + ripple));
            }
        }
    }
    Volume::from_vec(g, data).unwrap()
}
