//! The fast path (corner grid, distance transform, sorting) against a brute-force
//! evaluation of the same definition, on an irregular shape with anisotropic spacing,
//! plus thread-count independence.

use approx::assert_relative_eq;
use vt_metrics::{surface_distances, surfel_area_table, SurfaceDistances};
use vt_volume::BinaryVolume;

mod common;
use common::blob;

/// Surface corners of a mask (voxel coordinates of the corner, in mm) with their areas,
/// straight from the definition: every corner of the (dims+1)³ corner lattice.
fn brute_surface(m: &BinaryVolume, table: &[f64; 256]) -> Vec<([f64; 3], f64)> {
    let [nx, ny, nz] = m.dims();
    let s = m.geometry().spacing;
    let inside = |i: i64, j: i64, k: i64| -> bool {
        i >= 0
            && j >= 0
            && k >= 0
            && (i as usize) < nx
            && (j as usize) < ny
            && (k as usize) < nz
            && *m.get(i as usize, j as usize, k as usize) != 0
    };
    let mut out = Vec::new();
    for ck in 0..=nz as i64 {
        for cj in 0..=ny as i64 {
            for ci in 0..=nx as i64 {
                let mut code = 0usize;
                for a in 0..2 {
                    for b in 0..2 {
                        for c in 0..2 {
                            if inside(ci - 1 + a, cj - 1 + b, ck - 1 + c) {
                                code |= 1 << (7 - (4 * a + 2 * b + c));
                            }
                        }
                    }
                }
                if code != 0 && code != 255 {
                    let pos = [(ci as f64 - 0.5) * s.x, (cj as f64 - 0.5) * s.y, (ck as f64 - 0.5) * s.z];
                    out.push((pos, table[code]));
                }
            }
        }
    }
    out
}

fn brute_directed(from: &[([f64; 3], f64)], to: &[([f64; 3], f64)]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = from
        .iter()
        .map(|(p, area)| {
            let d = to
                .iter()
                .map(|(q, _)| ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt())
                .fold(f64::INFINITY, f64::min);
            (d, *area)
        })
        .collect();
    v.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
    v
}

#[test]
fn fast_path_equals_brute_force() {
    let dims = [22, 20, 18];
    let spacing = [0.4, 0.55, 0.7];
    let a = blob(dims, spacing, [4.2, 5.0, 6.0], [3.0, 3.5, 4.0]);
    let b = blob(dims, spacing, [4.9, 5.3, 5.4], [2.6, 3.9, 3.6]);
    let table = surfel_area_table(spacing);
    let (sa, sb) = (brute_surface(&a, &table), brute_surface(&b, &table));
    let expected_ab = brute_directed(&sa, &sb);
    let expected_ba = brute_directed(&sb, &sa);
    let d = surface_distances(&a, &b).unwrap();
    assert_eq!(d.a_to_b().len(), expected_ab.len());
    assert_eq!(d.b_to_a().len(), expected_ba.len());
    // Distances equal in exact arithmetic may differ in the last bits between the two
    // computations, which reorders ties; compare with the key (distance to 1e-9, area).
    let canonical = |v: Vec<(f64, f64)>| {
        let mut v: Vec<(i64, f64, f64)> = v.into_iter().map(|(d, a)| ((d * 1e9).round() as i64, d, a)).collect();
        v.sort_by(|x, y| x.0.cmp(&y.0).then(x.2.total_cmp(&y.2)));
        v
    };
    let got_ab = canonical(d.a_to_b().iter().map(|s| (s.distance_mm, s.area_mm2)).collect());
    let got_ba = canonical(d.b_to_a().iter().map(|s| (s.distance_mm, s.area_mm2)).collect());
    let (want_ab, want_ba) = (canonical(expected_ab), canonical(expected_ba));
    for (got, want) in got_ab.iter().zip(&want_ab).chain(got_ba.iter().zip(&want_ba)) {
        assert_relative_eq!(got.1, want.1, epsilon = 1e-9);
        assert_relative_eq!(got.2, want.2, epsilon = 1e-12);
    }
    assert!(d.hausdorff_mm() > 0.5, "the shapes differ: hd {}", d.hausdorff_mm());
}

fn run_in_pool(threads: usize, a: &BinaryVolume, b: &BinaryVolume) -> SurfaceDistances {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| surface_distances(a, b).unwrap())
}

#[test]
fn same_bits_with_one_or_many_threads() {
    let dims = [40, 36, 32];
    let spacing = [0.4, 0.4, 0.5];
    let a = blob(dims, spacing, [8.0, 7.0, 8.0], [5.0, 5.5, 6.0]);
    let b = blob(dims, spacing, [8.5, 7.2, 7.6], [5.3, 5.0, 6.2]);
    let one = run_in_pool(1, &a, &b);
    let many = run_in_pool(7, &a, &b);
    assert_eq!(one, many);
    assert_eq!(one.mean_surface_distance_mm().to_bits(), many.mean_surface_distance_mm().to_bits());
}
