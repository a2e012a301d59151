//! Whole-grid primitives in voxel units: scalar images and vector fields stored as
//! flat x-fastest vectors, trilinear sampling (with the gradient of the interpolant),
//! box sums, Gaussian smoothing of fields and reductions whose result does not depend on the
//! number of rayon threads.

use nalgebra::Vector3;
use rayon::prelude::*;
use vt_volume::Geometry;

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

/// One axis of trilinear interpolation: base cell index and fraction.
#[inline]
fn cell(p: f64) -> (isize, f64) {
    let f = p.floor();
    (f as isize, p - f)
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
    let at = |a: isize, b: isize, c: isize| -> f64 {
        let (x, y, z) = (i + a, j + b, k + c);
        if x < 0 || y < 0 || z < 0 || x >= d[0] as isize || y >= d[1] as isize || z >= d[2] as isize {
            0.0
        } else {
            img.data[index(d, x as usize, y as usize, z as usize)]
        }
    };
    let (v000, v100, v010, v110) = (at(0, 0, 0), at(1, 0, 0), at(0, 1, 0), at(1, 1, 0));
    let (v001, v101, v011, v111) = (at(0, 0, 1), at(1, 0, 1), at(0, 1, 1), at(1, 1, 1));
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
/// clamped into the grid (fields extend constantly beyond their border, which avoids
/// the spurious border folds of zero extension).
#[inline]
pub(crate) fn sample_field(field: &[Vector3<f64>], dims: [usize; 3], p: &Vector3<f64>) -> Vector3<f64> {
    let axis = |v: f64, n: usize| -> (usize, usize, f64) {
        let c = v.clamp(0.0, (n - 1) as f64);
        let i = (c.floor() as usize).min(n - 1);
        let i1 = (i + 1).min(n - 1);
        (i, i1, c - i as f64)
    };
    let (i0, i1, fx) = axis(p.x, dims[0]);
    let (j0, j1, fy) = axis(p.y, dims[1]);
    let (k0, k1, fz) = axis(p.z, dims[2]);
    let v = |i: usize, j: usize, k: usize| field[index(dims, i, j, k)];
    let x00 = v(i0, j0, k0) * (1.0 - fx) + v(i1, j0, k0) * fx;
    let x10 = v(i0, j1, k0) * (1.0 - fx) + v(i1, j1, k0) * fx;
    let x01 = v(i0, j0, k1) * (1.0 - fx) + v(i1, j0, k1) * fx;
    let x11 = v(i0, j1, k1) * (1.0 - fx) + v(i1, j1, k1) * fx;
    let y0 = x00 * (1.0 - fy) + x10 * fy;
    let y1 = x01 * (1.0 - fy) + x11 * fy;
    y0 * (1.0 - fz) + y1 * fz
}

/// Box sum over the (2r+1)³ window centred at each voxel, truncated (zero-padded) at
/// the border. Direct summation per axis (r is small: the NCC radius); each output
/// z-slice is computed by one task from the inputs only.
pub(crate) fn box_sum(data: &[f64], dims: [usize; 3], r: [usize; 3]) -> Vec<f64> {
    let [nx, ny, nz] = dims;
    let slice = nx * ny;
    // In-plane (x, then y) sums, slice by slice.
    let mut planar = vec![0.0; data.len()];
    planar.par_chunks_mut(slice).zip(data.par_chunks(slice)).for_each(|(out, input)| {
        let mut rows = vec![0.0; slice];
        for j in 0..ny {
            let line = &input[j * nx..(j + 1) * nx];
            for i in 0..nx {
                rows[j * nx + i] = line[i.saturating_sub(r[0])..=(i + r[0]).min(nx - 1)].iter().sum();
            }
        }
        for j in 0..ny {
            let (lo, hi) = (j.saturating_sub(r[1]), (j + r[1]).min(ny - 1));
            let o = &mut out[j * nx..(j + 1) * nx];
            o.copy_from_slice(&rows[lo * nx..(lo + 1) * nx]);
            for q in lo + 1..=hi {
                o.iter_mut().zip(&rows[q * nx..(q + 1) * nx]).for_each(|(a, b)| *a += b);
            }
        }
    });
    if r[2] == 0 {
        return planar;
    }
    let mut out = vec![0.0; data.len()];
    out.par_chunks_mut(slice).enumerate().for_each(|(k, o)| {
        let (lo, hi) = (k.saturating_sub(r[2]), (k + r[2]).min(nz - 1));
        o.copy_from_slice(&planar[lo * slice..(lo + 1) * slice]);
        for q in lo + 1..=hi {
            o.iter_mut().zip(&planar[q * slice..(q + 1) * slice]).for_each(|(a, b)| *a += b);
        }
    });
    out
}

/// Gaussian kernel truncation in standard deviations for field smoothing (the mass
/// beyond 4σ, 6e-5, is renormalised away; Greedy's recursive filter is untruncated).
const FIELD_KERNEL_SIGMAS: f64 = 4.0;

/// Normalised half kernel `w[0..=r]` for σ voxels; empty when σ ≤ 0 or the line is trivial.
fn half_kernel(sigma: f64, line_len: usize) -> Vec<f64> {
    if !(sigma.is_finite() && sigma > 0.0) || line_len < 2 {
        return Vec::new();
    }
    let radius = ((FIELD_KERNEL_SIGMAS * sigma).ceil() as usize).clamp(1, line_len);
    let mut w: Vec<f64> = (0..=radius).map(|d| (-(d as f64).powi(2) / (2.0 * sigma * sigma)).exp()).collect();
    let total = w[0] + 2.0 * w[1..].iter().sum::<f64>();
    w.iter_mut().for_each(|x| *x /= total);
    w
}

/// Convolution of `n` vectors spaced `stride` apart in `input` (replicated border) into `out`.
fn convolve_strided(input: &[Vector3<f64>], out: &mut [Vector3<f64>], n: usize, stride: usize, w: &[f64]) {
    let last = n as isize - 1;
    for q in 0..n {
        let qi = q as isize;
        let mut s = input[q * stride] * w[0];
        for (d, &wd) in w.iter().enumerate().skip(1) {
            let (a, b) = ((qi - d as isize).max(0), (qi + d as isize).min(last));
            s += (input[a as usize * stride] + input[b as usize * stride]) * wd;
        }
        out[q * stride] = s;
    }
}

/// Separable Gaussian smoothing of a voxel-unit field (σ in voxels per axis, replicated
/// border), all three components in one pass; each output z-slice is one task's work.
pub(crate) fn smooth_field(field: &[Vector3<f64>], geometry: &Geometry, sigma_vox: [f64; 3]) -> Field {
    let [nx, ny, nz] = geometry.dims;
    let slice = nx * ny;
    let w: [Vec<f64>; 3] = [0, 1, 2].map(|a| half_kernel(sigma_vox[a], geometry.dims[a]));
    let mut planar = field.to_vec();
    if !(w[0].is_empty() && w[1].is_empty()) {
        planar.par_chunks_mut(slice).zip(field.par_chunks(slice)).for_each(|(out, input)| {
            let mut rows = input.to_vec();
            if !w[0].is_empty() {
                for j in 0..ny {
                    convolve_strided(&input[j * nx..], &mut rows[j * nx..], nx, 1, &w[0]);
                }
            }
            if w[1].is_empty() {
                out.copy_from_slice(&rows);
            } else {
                for i in 0..nx {
                    convolve_strided(&rows[i..], &mut out[i..], ny, nx, &w[1]);
                }
            }
        });
    }
    if w[2].is_empty() {
        return planar;
    }
    let wz = &w[2];
    let mut out = vec![Vector3::zeros(); field.len()];
    out.par_chunks_mut(slice).enumerate().for_each(|(k, o)| {
        let plane = |q: isize| &planar[(q.clamp(0, nz as isize - 1) as usize) * slice..][..slice];
        o.iter_mut().zip(plane(k as isize)).for_each(|(a, b)| *a = b * wz[0]);
        for (d, &wd) in wz.iter().enumerate().skip(1) {
            let (lo, hi) = (plane(k as isize - d as isize), plane(k as isize + d as isize));
            o.iter_mut().zip(lo.iter().zip(hi)).for_each(|(a, (l, h))| *a += (l + h) * wd);
        }
    });
    out
}

/// `a ∘ (Id + b)` + `b`: the field of (Id + a) ∘ (Id + b), composing on the right.
pub(crate) fn compose(a: &[Vector3<f64>], b: &[Vector3<f64>], dims: [usize; 3]) -> Field {
    let mut out = vec![Vector3::zeros(); a.len()];
    out.par_chunks_mut(dims[0]).zip(b.par_chunks(dims[0])).enumerate().for_each(|(row, (o, brow))| {
        let (j, k) = ((row % dims[1]) as f64, (row / dims[1]) as f64);
        for (i, (oi, bi)) in o.iter_mut().zip(brow).enumerate() {
            *oi = bi + sample_field(a, dims, &(Vector3::new(i as f64, j, k) + bi));
        }
    });
    out
}

/// Largest vector length of a field (max is order independent).
pub(crate) fn max_norm(field: &[Vector3<f64>]) -> f64 {
    field.par_iter().map(|v| v.norm()).reduce(|| 0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_sum_equals_the_brute_force_window_sum() {
        let dims = [7, 6, 5];
        let data: Vec<f64> = (0..210).map(|n| ((n * 37) % 11) as f64 - 4.0).collect();
        let r = [2, 1, 3];
        let got = box_sum(&data, dims, r);
        for (n, got_n) in got.iter().enumerate() {
            let c = ijk(dims, n);
            let mut want = 0.0;
            for (m, v) in data.iter().enumerate() {
                let d = ijk(dims, m);
                if (0..3).all(|a| d[a].abs_diff(c[a]) <= r[a]) {
                    want += v;
                }
            }
            assert_eq!(*got_n, want, "voxel {c:?}");
        }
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
