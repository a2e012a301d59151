use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use vt_volume::Geometry;

use super::*;
use crate::closest::closest_point_on_triangle;

/// A flat patch c + a·u + b·v, a, b ∈ [−half, half], as an n × n grid of quads.
fn patch(c: Point3<f64>, u: Vector3<f64>, v: Vector3<f64>, half: f64, n: usize, leaflet: u16) -> TriMesh {
    let mut verts = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let a = -half + 2.0 * half * i as f64 / n as f64;
            let b = -half + 2.0 * half * j as f64 / n as f64;
            verts.push(c + u * a + v * b);
        }
    }
    let w = (n + 1) as u32;
    let mut tris = Vec::new();
    for j in 0..n as u32 {
        for i in 0..n as u32 {
            let k = j * w + i;
            tris.push([k, k + 1, k + w + 1]);
            tris.push([k, k + w + 1, k + w]);
        }
    }
    TriMesh::new(verts, tris, leaflet).unwrap()
}

fn sum(v: &GrayVolume) -> f64 {
    v.data().iter().map(|&x| x as f64).sum()
}

/// A plane z = zc + sx (x − xc) + sy (y − yc) crossing the whole grid; returns the mesh
/// and the plane's area inside the grid's cell box (footprint × √(1 + sx² + sy²)).
fn crossing_plane(grid: &Geometry, sx: f64, sy: f64) -> (TriMesh, f64) {
    let c = grid.voxel_to_world(&Point3::new(
        (grid.dims[0] - 1) as f64 / 2.0,
        (grid.dims[1] - 1) as f64 / 2.0,
        (grid.dims[2] - 1) as f64 / 2.0 + 0.37,
    ));
    let mesh = patch(c, Vector3::new(1.0, 0.0, sx), Vector3::new(0.0, 1.0, sy), 40.0, 8, 1);
    let footprint = grid.dims[0] as f64 * grid.spacing.x * grid.dims[1] as f64 * grid.spacing.y;
    (mesh, footprint * (1.0 + sx * sx + sy * sy).sqrt())
}

#[test]
fn binary_slab_thickness_within_half_a_voxel() {
    let grids = [
        Geometry::new([32, 32, 32], [0.5, 0.5, 0.5], [1.0, -2.0, 3.0]).unwrap(),
        Geometry::new([32, 28, 24], [0.4, 0.6, 0.8], [0.0, 0.0, 0.0]).unwrap(),
    ];
    for grid in &grids {
        for (sx, sy) in [(0.3, 0.17), (0.0, 0.45), (0.61, -0.23)] {
            let (mesh, area) = crossing_plane(grid, sx, sy);
            for t in [0.6, 1.0, 1.7, 2.5] {
                let vol = rasterise_shell(&mesh, t, grid, ShellFill::Binary).unwrap();
                assert!(vol.data().iter().all(|&x| x == 0.0 || x == 1.0));
                let measured = sum(&vol) * grid.voxel_volume() / area;
                let half_voxel = 0.5 * grid.spacing.min();
                assert!(
                    (measured - t).abs() <= half_voxel,
                    "t {t} slope ({sx},{sy}) spacing {:?}: measured {measured}",
                    grid.spacing
                );
            }
        }
    }
}

#[test]
fn partial_volume_slab_sums_to_area_times_thickness() {
    let grids = [
        Geometry::new([32, 32, 32], [0.5, 0.5, 0.5], [1.0, -2.0, 3.0]).unwrap(),
        Geometry::new([32, 28, 24], [0.4, 0.6, 0.8], [0.0, 0.0, 0.0]).unwrap(),
    ];
    for grid in &grids {
        for (sx, sy) in [(0.0, 0.0), (0.3, 0.17), (0.0, 0.45), (0.61, -0.23)] {
            let (mesh, area) = crossing_plane(grid, sx, sy);
            for t in [0.3, 0.6, 1.0, 1.7, 2.5] {
                let vol = rasterise_shell(&mesh, t, grid, ShellFill::PartialVolume).unwrap();
                assert!(vol.data().iter().all(|&x| (0.0..=1.0).contains(&x)));
                let total = sum(&vol) * grid.voxel_volume();
                let rel = (total - area * t).abs() / (area * t);
                // Normal along a grid axis: the box filter is exact.
                let tol = if sx == 0.0 && sy == 0.0 { 1e-5 } else { 0.02 };
                assert!(
                    rel <= tol,
                    "t {t} slope ({sx},{sy}) spacing {:?}: {total} vs {} ({rel})",
                    grid.spacing,
                    area * t
                );
            }
        }
    }
}

/// A finite square plate: the set within t/2 of it has the Steiner volume
/// A·t + P·π(t/2)²/2 + 4/3·π(t/2)³ (slab, half-cylinders along the edges, corner balls).
#[test]
fn finite_plate_has_the_steiner_volume() {
    let grid = Geometry::new([48, 48, 20], [0.3, 0.3, 0.3], [-7.0, -7.0, -3.0]).unwrap();
    let side = 8.0;
    let mesh = patch(Point3::new(0.1, -0.05, 0.02), Vector3::x(), Vector3::y(), side / 2.0, 6, 1);
    let t = 1.2;
    let r = t / 2.0;
    let pi = std::f64::consts::PI;
    let steiner = side * side * t + 4.0 * side * pi * r * r / 2.0 + 4.0 / 3.0 * pi * r * r * r;
    let pv = sum(&rasterise_shell(&mesh, t, &grid, ShellFill::PartialVolume).unwrap()) * grid.voxel_volume();
    let bin = sum(&rasterise_shell(&mesh, t, &grid, ShellFill::Binary).unwrap()) * grid.voxel_volume();
    assert!((pv - steiner).abs() / steiner < 0.02, "partial {pv} vs Steiner {steiner}");
    assert!((bin - steiner).abs() / steiner < 0.06, "binary {bin} vs Steiner {steiner}");
}

#[test]
fn labels_follow_the_nearest_leaflet_and_ties_go_to_the_lowest_triangle() {
    let grid = Geometry::new([24, 24, 24], [0.5, 0.5, 0.5], [-6.0, -6.0, -6.0]).unwrap();
    let (u, v) = (Vector3::x(), Vector3::y());
    let mut a = patch(Point3::new(0.0, 0.0, -2.1), u, v, 20.0, 2, 1);
    let b = patch(Point3::new(0.0, 0.0, 2.1), u, v, 20.0, 2, 2);
    let t = 1.5;
    let only_a = rasterise_shell(&a, t, &grid, ShellFill::Binary).unwrap();
    let only_b = rasterise_shell(&b, t, &grid, ShellFill::Binary).unwrap();
    let nv = a.vertices.len() as u32;
    a.vertices.extend(b.vertices.iter().copied());
    a.triangles.extend(b.triangles.iter().map(|t| t.map(|i| i + nv)));
    a.leaflet.extend(b.leaflet.iter().copied());
    a.boundary.extend(b.boundary.iter().copied());
    let labels = rasterise_shell_labels(&a, t, &grid).unwrap();
    for i in 0..grid.len() {
        let expected = if only_a.data()[i] == 1.0 {
            1
        } else if only_b.data()[i] == 1.0 {
            2
        } else {
            0
        };
        assert_eq!(labels.data()[i], expected, "voxel {i}");
    }
    assert_eq!(labels.data().iter().filter(|&&l| l == 1).count(), 24 * 24 * 3);

    // Two coincident sheets: every tie goes to the first one listed.
    let first = patch(Point3::new(0.0, 0.0, 0.1), u, v, 20.0, 2, 5);
    let mut both = first.clone();
    both.vertices.extend(first.vertices.iter().copied());
    both.triangles.extend(first.triangles.iter().map(|t| t.map(|i| i + first.vertices.len() as u32)));
    both.leaflet.extend(std::iter::repeat_n(7, first.triangles.len()));
    both.boundary.extend(first.boundary.iter().copied());
    let labels = rasterise_shell_labels(&both, 1.0, &grid).unwrap();
    assert!(labels.data().iter().all(|&l| l == 0 || l == 5));
    assert_eq!(labels.data().iter().filter(|&&l| l == 5).count(), 24 * 24 * 2);
}

#[test]
fn same_bits_with_one_or_many_threads() {
    let grid = Geometry::new([32, 32, 32], [0.4, 0.5, 0.6], [0.0, 0.0, 0.0]).unwrap();
    let (mesh, _) = crossing_plane(&grid, 0.4, 0.2);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| rasterise_shell(&mesh, 1.1, &grid, ShellFill::PartialVolume).unwrap())
    };
    let (one, many) = (run(1), run(4));
    assert!(one.data().iter().zip(many.data()).all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn bad_thickness_is_an_error_and_an_empty_mesh_gives_zeros() {
    let grid = Geometry::new([4, 4, 4], [1.0, 1.0, 1.0], [0.0, 0.0, 0.0]).unwrap();
    let mesh = patch(Point3::origin(), Vector3::x(), Vector3::y(), 1.0, 1, 1);
    for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(rasterise_shell(&mesh, t, &grid, ShellFill::Binary).is_err());
        assert!(rasterise_shell_labels(&mesh, t, &grid).is_err());
    }
    let empty = rasterise_shell(&TriMesh::default(), 1.0, &grid, ShellFill::PartialVolume).unwrap();
    assert!(empty.data().iter().all(|&x| x == 0.0));
}

fn random_mesh(rng: &mut rand_chacha::ChaCha8Rng, n: usize) -> TriMesh {
    let mut verts = Vec::new();
    let mut tris = Vec::new();
    for t in 0..n {
        let c = Point3::new(rng.gen_range(0.0..10.0), rng.gen_range(0.0..10.0), rng.gen_range(0.0..4.0));
        for _ in 0..3 {
            verts.push(c + Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)));
        }
        let b = 3 * t as u32;
        tris.push([b, b + 1, b + 2]);
    }
    TriMesh::new(verts, tris, 1).unwrap()
}

#[test]
fn locator_nearest_agrees_with_brute_force() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mesh = random_mesh(&mut rng, 150);
    for reach in [0.0, 0.4, 2.0] {
        let loc = TriangleLocator::new(&mesh, reach).unwrap();
        for _ in 0..400 {
            let p = Point3::new(rng.gen_range(-3.0..13.0), rng.gen_range(-3.0..13.0), rng.gen_range(-3.0..7.0));
            let brute = (0..mesh.triangles.len())
                .map(|t| {
                    let [a, b, c] = mesh.corners(t);
                    (t, (p - closest_point_on_triangle(&p, &a, &b, &c)).norm())
                })
                .fold(None, |best: Option<(usize, f64)>, (t, d)| match best {
                    Some((_, bd)) if bd <= d => best,
                    _ => Some((t, d)),
                });
            let (bt, bd) = brute.unwrap();
            for max_dist in [0.2, 0.4, 1.0, 3.0, f64::INFINITY] {
                let got = loc.nearest(&p, max_dist);
                if bd <= max_dist {
                    let (t, d, q) = got.unwrap_or_else(|| panic!("missed triangle {bt} at {bd} (max {max_dist})"));
                    assert_eq!(t, bt);
                    assert_eq!(d, bd);
                    assert!(((p - q).norm() - d).abs() < 1e-12);
                } else {
                    assert!(got.is_none(), "found {got:?} beyond max {max_dist} (true {bd})");
                }
                let within = loc.within(&p, max_dist);
                let expected: Vec<usize> = (0..mesh.triangles.len())
                    .filter(|&t| {
                        let [a, b, c] = mesh.corners(t);
                        (p - closest_point_on_triangle(&p, &a, &b, &c)).norm() <= max_dist
                    })
                    .collect();
                assert_eq!(within.iter().map(|w| w.0).collect::<Vec<_>>(), expected);
            }
        }
    }
    assert!(TriangleLocator::new(&mesh, -1.0).is_err());
    let loc = TriangleLocator::new(&mesh, 0.5).unwrap();
    assert!(loc.nearest(&Point3::new(f64::NAN, 0.0, 0.0), 1.0).is_none());
    assert!(loc.nearest(&Point3::new(5.0, 5.0, 2.0), -1.0).is_none());
}

#[test]
fn locator_is_sync_and_send() {
    fn check<T: Sync + Send>() {}
    check::<TriangleLocator>();
}
