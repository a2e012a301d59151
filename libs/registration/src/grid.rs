//! Whole-grid primitives in voxel units: scalar images and vector fields stored as
//! flat x-fastest vectors, trilinear sampling (with the gradient of the interpolant),
//! box sums, Gaussian smoothing of fields and reductions whose result does not depend on the
//! number of rayon threads.

use nalgebra::Vector3;
use rayon::prelude::*;
use vt_volume::{GaussianKernel, Geometry};

/// Elements per reduction chunk: chunks are summed sequentially, then the chunk sums
/// in order, so a reduction gives the same bits for any thread count.
const REDUCE_CHUNK: usize = 4096;

/// A scalar image on a grid of `dims` voxels (x fastest), values in f64.
#[derive(Debug, Clone)]
pub(crate) struct Image {
    pub dims: [usize; 3],
    pub data: Vec<f64>,
}

/// A vector field in voxel units of its grid (x fastest).
pub(crate) type Field = Vec<Vector3<f64>>;

impl Image {
    pub fn from_f32(dims: [usize; 3], data: &[f32]) -> Image {
        Image { dims, data: data.par_iter().map(|&v| v as f64).collect() }
    }
}

/// Linear index of (i, j, k) on `dims`.
#[inline]
pub(crate) fn index(dims: [usize; 3], i: usize, j: usize, k: usize) -> usize {
    i + dims[0] * (j + dims[1] * k)
}

/// Voxel coordinates of a linear index.
#[inline]
pub(crate) fn ijk(dims: [usize; 3], n: usize) -> [usize; 3] {
    let i = n % dims[0];
    let r = n / dims[0];
    [i, r % dims[1], r / dims[1]]
}

/// Sum of `term(n)` for n in 0..len, in fixed chunks summed in order (thread-count independent).
pub(crate) fn ordered_sum<const K: usize>(len: usize, term: impl Fn(usize) -> [f64; K] + Sync) -> [f64; K] {
    let chunks: Vec<[f64; K]> = (0..len.div_ceil(REDUCE_CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut s = [0.0; K];
            for n in c * REDUCE_CHUNK..((c + 1) * REDUCE_CHUNK).min(len) {
                let t = term(n);
                for (a, b) in s.iter_mut().zip(t) {
                    *a += b;
                }
            }
            s
        })
        .collect();
    let mut total = [0.0; K];
    for s in chunks {
        for (a, b) in total.iter_mut().zip(s) {
            *a += b;
        }
    }
    total
}

/// One axis of trilinear interpolation: base cell index and fraction. The floor by
/// truncation and correction equals `f64::floor` for every finite `p` in range, without the
/// library call that `floor` compiles to on baseline x86-64 (no SSE4.1 `roundsd`).
#[inline]
fn cell(p: f64) -> (isize, f64) {
    // i32 (saturating; positions beyond ±2³¹ are outside any grid either way): one
    // conversion instruction each way.
    let t = p as i32;
    let i = t as isize - isize::from((t as f64) > p);
    (i, p - i as f64)
}

/// Trilinear value and gradient (voxel units) of `img` at continuous voxel position `p`;
/// voxels outside the grid count as 0, so value and gradient are those of one
/// continuous piecewise-trilinear function everywhere.
#[inline]
pub(crate) fn sample_with_gradient(img: &Image, p: &Vector3<f64>) -> (f64, Vector3<f64>) {
    let d = img.dims;
    let (i, fx) = cell(p.x);
    let (j, fy) = cell(p.y);
    let (k, fz) = cell(p.z);
    if i < -1 || j < -1 || k < -1 || i >= d[0] as isize || j >= d[1] as isize || k >= d[2] as isize {
        return (0.0, Vector3::zeros());
    }
    let interior =
        i >= 0 && j >= 0 && k >= 0 && i + 1 < d[0] as isize && j + 1 < d[1] as isize && k + 1 < d[2] as isize;
    let [v000, v100, v010, v110, v001, v101, v011, v111] = if interior {
        // All eight corners inside: one base index, fixed offsets.
        let base = index(d, i as usize, j as usize, k as usize);
        let (sy, sz) = (d[0], d[0] * d[1]);
        let c = &img.data[base..=base + sz + sy + 1];
        [c[0], c[1], c[sy], c[sy + 1], c[sz], c[sz + 1], c[sz + sy], c[sz + sy + 1]]
    } else {
        let at = |a: isize, b: isize, c: isize| -> f64 {
            let (x, y, z) = (i + a, j + b, k + c);
            if x < 0 || y < 0 || z < 0 || x >= d[0] as isize || y >= d[1] as isize || z >= d[2] as isize {
                0.0
            } else {
                img.data[index(d, x as usize, y as usize, z as usize)]
            }
        };
        [at(0, 0, 0), at(1, 0, 0), at(0, 1, 0), at(1, 1, 0), at(0, 0, 1), at(1, 0, 1), at(0, 1, 1), at(1, 1, 1)]
    };
    let (gx, gy, gz) = (1.0 - fx, 1.0 - fy, 1.0 - fz);
    let x00 = v000 * gx + v100 * fx;
    let x10 = v010 * gx + v110 * fx;
    let x01 = v001 * gx + v101 * fx;
    let x11 = v011 * gx + v111 * fx;
    let y0 = x00 * gy + x10 * fy;
    let y1 = x01 * gy + x11 * fy;
    let value = y0 * gz + y1 * fz;
    let dx0 = (v100 - v000) * gy + (v110 - v010) * fy;
    let dx1 = (v101 - v001) * gy + (v111 - v011) * fy;
    let dx = dx0 * gz + dx1 * fz;
    let dy = (x10 - x00) * gz + (x11 - x01) * fz;
    let dz = y1 - y0;
    (value, Vector3::new(dx, dy, dz))
}

/// Trilinear sample of a vector field at a continuous voxel position, the position
/// clamped into the grid: fields extend constantly beyond their border. Greedy counts
/// samples there as zero instead, which folds the outermost voxels and cannot follow a
/// displacement that does not vanish at the faces: on such a pair its `-svlb` ends 0.75
/// voxel from the truth and MI `-svlb` diverges, this rule gives 0.29 / 0.41 voxel
/// (tests/interop/test_greedy_border.py). With Greedy's rule in its place (measured) the
/// engine reproduces both failures, and the phantom pairs' MSD moves 1.620 → 1.584 mm (CT,
/// mean of three phantoms) and 1.867 → 1.874 mm (TEE): not worth the failures.
#[inline]
pub(crate) fn sample_field(field: &[Vector3<f64>], dims: [usize; 3], p: &Vector3<f64>) -> Vector3<f64> {
    // Per axis: base index, step to the next sample (0 on the last plane) and fraction.
    let axis = |v: f64, n: usize| -> (usize, usize, f64) {
        let c = v.clamp(0.0, (n - 1) as f64);
        // c ≥ 0 (NaN casts to 0): truncation is the floor. Through i32 (axes are far below
        // 2³¹ voxels): one instruction each way, where u64 ↔ f64 takes a dozen on x86-64.
        let i = (c as i32 as usize).min(n - 1);
        (i, usize::from(i + 1 < n), c - i as i32 as f64)
    };
    let (i0, di, fx) = axis(p.x, dims[0]);
    let (j0, dj, fy) = axis(p.y, dims[1]);
    let (k0, dk, fz) = axis(p.z, dims[2]);
    let (sy, sz) = (dj * dims[0], dk * dims[0] * dims[1]);
    let base = index(dims, i0, j0, k0);
    let c = &field[base..=base + sz + sy + di];
    let x00 = c[0] * (1.0 - fx) + c[di] * fx;
    let x10 = c[sy] * (1.0 - fx) + c[sy + di] * fx;
    let x01 = c[sz] * (1.0 - fx) + c[sz + di] * fx;
    let x11 = c[sz + sy] * (1.0 - fx) + c[sz + sy + di] * fx;
    let y0 = x00 * (1.0 - fy) + x10 * fy;
    let y1 = x01 * (1.0 - fy) + x11 * fy;
    y0 * (1.0 - fz) + y1 * fz
}

/// `out` = the ascending sum of `rows[lo..=hi]` (flat rows as long as `out`), starting from
/// −0.0, the exact identity of addition: the same bits as summing the rows left to right.
#[inline]
fn sum_rows(out: &mut [f64], rows: &[f64], lo: usize, hi: usize) {
    let len = out.len();
    out.fill(-0.0);
    for q in lo..=hi {
        let row = &rows[q * len..][..len];
        for e in 0..len {
            out[e] += row[e];
        }
    }
}

/// The in-plane (x, then y) part of [`box_sums`] into `planar` (flat, `K` values per voxel,
/// resized to the grid): each z-slice holds the (2r_x+1)(2r_y+1) window sums of that slice.
/// The channel values `value(n)` are computed on the fly, so no per-channel input image is
/// stored. Direct summation per axis (r is small: the NCC radius), terms added in window
/// order, on flat contiguous rows so the loops vectorise; each z-slice is computed by one task.
pub(crate) fn box_sums_xy_into<const K: usize>(
    dims: [usize; 3],
    r: [usize; 3],
    value: impl Fn(usize) -> [f64; K] + Sync,
    planar: &mut Vec<f64>,
) {
    let [nx, ny, nz] = dims;
    let slice = nx * ny;
    let (line_len, rx) = (K * nx, r[0] as isize);
    planar.resize(K * slice * nz, 0.0);
    let scratch = || (vec![[0.0; K]; nx], vec![0.0; K * slice]);
    planar.par_chunks_mut(K * slice).enumerate().for_each_init(scratch, |(line, rows), (k, out)| {
        for (j, row) in rows.chunks_exact_mut(line_len).enumerate() {
            let base = nx * (j + ny * k);
            line.iter_mut().enumerate().for_each(|(i, v)| *v = value(base + i));
            let flat = line.as_flattened();
            row.fill(-0.0);
            // Shift d adds line[i + d] to row[i] wherever both exist, d ascending.
            for d in -rx..=rx {
                let (a, b) = ((-d).max(0) as usize, (nx as isize - d.max(0)) as usize);
                if a >= b {
                    continue;
                }
                let (src, dst) = (&flat[K * (a as isize + d) as usize..][..K * (b - a)], &mut row[K * a..K * b]);
                for e in 0..dst.len() {
                    dst[e] += src[e];
                }
            }
        }
        for (j, o) in out.chunks_exact_mut(line_len).enumerate() {
            sum_rows(o, rows, j.saturating_sub(r[1]), (j + r[1]).min(ny - 1));
        }
    });
}

/// The z part of [`box_sums`] for output slice `k`: the ascending sum of the in-plane sums
/// (flat, as [`box_sums_xy_into`] leaves them) of slices k − r_z ..= k + r_z (truncated at
/// the border) into `out` (one flat slice).
pub(crate) fn box_sum_z_slice(planar: &[f64], dims: [usize; 3], rz: usize, k: usize, out: &mut [f64]) {
    sum_rows(out, planar, k.saturating_sub(rz), (k + rz).min(dims[2] - 1));
}

/// Box sums over the (2r+1)³ window centred at each voxel of `K` channels at once,
/// truncated (zero-padded) at the border: [`box_sums_xy_into`] (into `planar`, a buffer the
/// caller keeps), then [`box_sum_z_slice`] per slice.
pub(crate) fn box_sums<const K: usize>(
    dims: [usize; 3],
    r: [usize; 3],
    value: impl Fn(usize) -> [f64; K] + Sync,
    planar: &mut Vec<f64>,
) -> Vec<[f64; K]> {
    box_sums_xy_into(dims, r, value, planar);
    let planar = &*planar;
    let mut out = vec![[0.0; K]; planar.len() / K];
    out.par_chunks_mut(dims[0] * dims[1])
        .enumerate()
        .for_each(|(k, o)| box_sum_z_slice(planar, dims, r[2], k, o.as_flattened_mut()));
    out
}

/// The kernel of the update and field smoothing: Greedy's (ITK's recursive Gaussian), whose
/// smoothing at a given σ is weaker than a sampled Gaussian's (see `GaussianKernel`), so
/// `-s σ₁ σ₂` regularises exactly as much as in Greedy. (The pyramid keeps the sampled
/// kernel: on images with flat background the recursive kernel's negative lobes leave
/// ripples of ~1e-3 of an edge's height, which Greedy's added noise drowns but which NCC
/// without noise locks onto — measured on the TEE phantom: MSD 2.14 mm against 1.87 mm.)
const FIELD_KERNEL: GaussianKernel = GaussianKernel::ItkRecursive;

/// The normalised half kernel of [`FIELD_KERNEL`] for σ voxels on a line of `line_len`.
fn half_kernel(sigma: f64, line_len: usize) -> Vec<f64> {
    vt_volume::half_kernel(FIELD_KERNEL, sigma, line_len)
}

/// One symmetric kernel application on flat component arrays:
/// `out[e] = w₀ at(0)[e] + Σ_d w_d (at(−d)[e] + at(d)[e])`, terms added in the order of `d`.
/// `at(d)` is the (border-clamped) neighbour line at offset d, as long as `out`; the loop
/// over `e` is innermost and contiguous, so it vectorises.
#[inline]
fn symmetric_pass<'a>(out: &mut [f64], w: &[f64], at: impl Fn(isize) -> &'a [f64]) {
    let n = out.len();
    let centre = &at(0)[..n];
    for e in 0..n {
        out[e] = centre[e] * w[0];
    }
    for (d, &wd) in w.iter().enumerate().skip(1) {
        let (lo, hi) = (&at(-(d as isize))[..n], &at(d as isize)[..n]);
        for e in 0..n {
            out[e] += (lo[e] + hi[e]) * wd;
        }
    }
}

/// The x pass of one line of vectors into flat components `out` (3 per voxel), through
/// `padded`, the line's components with `r` replicated voxels on each side (no clamping in
/// the kernel loop); a plain copy without a kernel.
fn smooth_line_x(input: &[Vector3<f64>], out: &mut [f64], w: &[f64], padded: &mut [f64]) {
    if w.is_empty() {
        for (o, v) in out.chunks_exact_mut(3).zip(input) {
            o.copy_from_slice(&[v.x, v.y, v.z]);
        }
        return;
    }
    let (n, r) = (input.len(), w.len() - 1);
    for (q, p) in padded.chunks_exact_mut(3).enumerate() {
        let v = input[q.saturating_sub(r).min(n - 1)];
        p.copy_from_slice(&[v.x, v.y, v.z]);
    }
    symmetric_pass(out, w, |d| &padded[(3 * (r as isize + d)) as usize..][..3 * n]);
}

/// Separable Gaussian smoothing of a voxel-unit field (σ in voxels per axis, replicated
/// border), all three components in one pass on flat `[x, y, z, x, y, z, …]` rows; each
/// output z-slice is one task's work.
#[cfg(test)]
pub(crate) fn smooth_field(field: &[Vector3<f64>], geometry: &Geometry, sigma_vox: [f64; 3]) -> Field {
    let mut out = Vec::new();
    smooth_field_into(field, geometry, sigma_vox, &mut Vec::new(), &mut out);
    out
}

/// [`smooth_field`] into `out` (resized), with `planar` (the in-plane result, 3 values per
/// voxel) as a buffer the caller keeps between calls; per-task scratch is reused across the
/// slices of a task.
pub(crate) fn smooth_field_into(
    field: &[Vector3<f64>],
    geometry: &Geometry,
    sigma_vox: [f64; 3],
    planar: &mut Vec<f64>,
    out: &mut Field,
) {
    let [nx, ny, nz] = geometry.dims;
    let (line, slice) = (3 * nx, 3 * nx * ny);
    let w: [Vec<f64>; 3] = [0, 1, 2].map(|a| half_kernel(sigma_vox[a], geometry.dims[a]));
    let pad = w[0].len().saturating_sub(1);
    planar.resize(3 * field.len(), 0.0);
    planar.par_chunks_mut(slice).zip(field.par_chunks(nx * ny)).for_each_init(
        || (vec![0.0; slice], vec![0.0; line + 6 * pad]),
        |(rows, padded), (plane, input)| {
            for (out, src) in rows.chunks_exact_mut(line).zip(input.chunks_exact(nx)) {
                smooth_line_x(src, out, &w[0], padded);
            }
            if w[1].is_empty() {
                plane.copy_from_slice(rows);
                return;
            }
            for (j, out) in plane.chunks_exact_mut(line).enumerate() {
                symmetric_pass(out, &w[1], |d| {
                    let q = (j as isize + d).clamp(0, ny as isize - 1) as usize;
                    &rows[q * line..][..line]
                });
            }
        },
    );
    let planar = &*planar;
    out.resize(field.len(), Vector3::zeros());
    out.par_chunks_mut(nx * ny).enumerate().for_each_init(
        || vec![0.0; slice],
        |buf, (k, o)| {
            let result: &[f64] = if w[2].is_empty() {
                &planar[k * slice..][..slice]
            } else {
                symmetric_pass(buf, &w[2], |d| {
                    let q = (k as isize + d).clamp(0, nz as isize - 1) as usize;
                    &planar[q * slice..][..slice]
                });
                buf
            };
            for (v, c) in o.iter_mut().zip(result.chunks_exact(3)) {
                *v = Vector3::new(c[0], c[1], c[2]);
            }
        },
    );
}

/// `a ∘ (Id + b)` + `b`: the field of (Id + a) ∘ (Id + b), composing on the right.
#[cfg(test)]
pub(crate) fn compose(a: &[Vector3<f64>], b: &[Vector3<f64>], dims: [usize; 3]) -> Field {
    let mut out = vec![Vector3::zeros(); a.len()];
    compose_into(a, b, dims, &mut out);
    out
}

/// [`compose`] into a caller's buffer (the same length as `a`), so repeated compositions
/// (scaling and squaring) reuse two buffers instead of allocating one field per step.
pub(crate) fn compose_into(a: &[Vector3<f64>], b: &[Vector3<f64>], dims: [usize; 3], out: &mut [Vector3<f64>]) {
    out.par_chunks_mut(dims[0]).zip(b.par_chunks(dims[0])).enumerate().for_each(|(row, (o, brow))| {
        let (j, k) = ((row % dims[1]) as f64, (row / dims[1]) as f64);
        for (i, (oi, bi)) in o.iter_mut().zip(brow).enumerate() {
            *oi = bi + sample_field(a, dims, &(Vector3::new(i as f64, j, k) + bi));
        }
    });
}

/// Largest vector length of a field (max is order independent).
pub(crate) fn max_norm(field: &[Vector3<f64>]) -> f64 {
    field.par_iter().map(|v| v.norm()).reduce(|| 0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_sums_equal_the_brute_force_window_sums() {
        let dims = [7, 6, 5];
        let data: Vec<f64> = (0..210).map(|n| ((n * 37) % 11) as f64 - 4.0).collect();
        let r = [2, 1, 3];
        let got = box_sums(dims, r, |n| [data[n], data[n] * data[n]], &mut Vec::new());
        for (n, got_n) in got.iter().enumerate() {
            let c = ijk(dims, n);
            let mut want = [0.0; 2];
            for (m, v) in data.iter().enumerate() {
                let d = ijk(dims, m);
                if (0..3).all(|a| d[a].abs_diff(c[a]) <= r[a]) {
                    want[0] += v;
                    want[1] += v * v;
                }
            }
            assert_eq!(*got_n, want, "voxel {c:?}");
        }
        let flat = box_sums(dims, [1, 0, 0], |n| [data[n]], &mut Vec::new());
        assert_eq!(flat[index(dims, 3, 2, 1)][0], (2..=4).map(|i| data[index(dims, i, 2, 1)]).sum::<f64>());
    }

    #[test]
    fn sampled_gradient_matches_finite_differences_and_zero_outside() {
        let dims = [5, 4, 6];
        let img = Image { dims, data: (0..120).map(|n| ((n * 13) % 7) as f64).collect() };
        let p = Vector3::new(1.3, 2.6, 3.2);
        let (v, g) = sample_with_gradient(&img, &p);
        let h = 1e-6;
        for a in 0..3 {
            let mut e = Vector3::zeros();
            e[a] = h;
            let fd = (sample_with_gradient(&img, &(p + e)).0 - sample_with_gradient(&img, &(p - e)).0) / (2.0 * h);
            assert!((fd - g[a]).abs() < 1e-6, "axis {a}: {} vs {fd}", g[a]);
        }
        assert_eq!(v, sample_with_gradient(&img, &p).0);
        // At a voxel centre: the voxel value; half a voxel outside: half of the edge value.
        assert_eq!(sample_with_gradient(&img, &Vector3::new(2.0, 1.0, 3.0)).0, img.data[index(dims, 2, 1, 3)]);
        let half = sample_with_gradient(&img, &Vector3::new(-0.5, 1.0, 3.0)).0;
        assert!((half - 0.5 * img.data[index(dims, 0, 1, 3)]).abs() < 1e-12);
        assert_eq!(sample_with_gradient(&img, &Vector3::new(-1.5, 1.0, 3.0)), (0.0, Vector3::zeros()));
    }

    #[test]
    fn field_smoothing_matches_the_separable_kernel_and_keeps_constants() {
        let g = Geometry::new([9, 8, 7], [1.0; 3], [0.0; 3]).unwrap();
        let mut f = vec![Vector3::zeros(); g.len()];
        f[index(g.dims, 4, 3, 3)] = Vector3::new(1.0, -2.0, 0.5);
        let sigma = [1.0, 0.7, 0.0];
        let s = smooth_field(&f, &g, sigma);
        let (wx, wy) = (half_kernel(1.0, 9), half_kernel(0.7, 8));
        let got = s[index(g.dims, 6, 2, 3)];
        let want = Vector3::new(1.0, -2.0, 0.5) * (wx[2] * wy[1]);
        assert!((got - want).norm() < 1e-15, "{got} vs {want}");
        assert_eq!(s[index(g.dims, 4, 3, 2)], Vector3::zeros());
        let c = vec![Vector3::new(0.3, 0.1, -0.2); g.len()];
        assert!(smooth_field(&c, &g, [1.7; 3]).iter().all(|v| (v - c[0]).norm() < 1e-14));
    }

    #[test]
    fn composing_translations_adds_them_and_sums_are_ordered() {
        let dims = [6, 5, 4];
        let a = vec![Vector3::new(0.5, -0.25, 0.1); 120];
        let b = vec![Vector3::new(-0.3, 0.2, 0.4); 120];
        assert!(compose(&a, &b, dims).iter().all(|v| (v - Vector3::new(0.2, -0.05, 0.5)).norm() < 1e-15));
        let s = ordered_sum::<2>(10_000, |n| [n as f64, 1.0]);
        assert_eq!(s, [49_995_000.0, 10_000.0]);
    }
}
