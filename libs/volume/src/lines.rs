//! Running a 1D operation over every grid line along one axis, in parallel.
//!
//! Separable filters (Gaussian smoothing, the distance transform) are a 1D pass
//! per axis. Each output line is computed by one task from its input line only,
//! so the result is the same bits whatever the number of threads.

use rayon::prelude::*;

/// Applies `f(input_line, output_line)` to every line of `data` along `axis`
/// (0 = x, 1 = y, 2 = z) of a grid with `dims` (x fastest) and returns the result.
/// `f` receives gathered, contiguous copies; the output line is pre-filled with
/// the input values.
pub(crate) fn map_lines<T, F>(data: &[T], dims: [usize; 3], axis: usize, f: F) -> Vec<T>
where
    T: Copy + Send + Sync,
    F: Fn(&[T], &mut [T]) + Sync,
{
    let [nx, ny, nz] = dims;
    debug_assert_eq!(data.len(), nx * ny * nz);
    let mut out = data.to_vec();
    match axis {
        0 => {
            out.par_chunks_mut(nx).zip(data.par_chunks(nx)).for_each(|(o, i)| f(i, o));
        }
        1 => {
            // One z-slab per task; the y-lines of a slab are strided by nx inside it.
            out.par_chunks_mut(nx * ny).zip(data.par_chunks(nx * ny)).for_each(|(o, i)| {
                let mut line_in = Vec::with_capacity(ny);
                let mut line_out = vec![i[0]; ny];
                for x in 0..nx {
                    line_in.clear();
                    line_in.extend((0..ny).map(|y| i[x + nx * y]));
                    line_out.copy_from_slice(&line_in);
                    f(&line_in, &mut line_out);
                    for y in 0..ny {
                        o[x + nx * y] = line_out[y];
                    }
                }
            });
        }
        _ => {
            // z-lines cross all slabs: compute each y-row's lines in a task, then
            // scatter them back in a fixed order.
            let slab = nx * ny;
            let rows: Vec<Vec<T>> = (0..ny)
                .into_par_iter()
                .map(|y| {
                    let mut res = Vec::with_capacity(nx * nz);
                    let mut line_in = Vec::with_capacity(nz);
                    let mut line_out = vec![data[0]; nz];
                    for x in 0..nx {
                        line_in.clear();
                        line_in.extend((0..nz).map(|z| data[x + nx * y + slab * z]));
                        line_out.copy_from_slice(&line_in);
                        f(&line_in, &mut line_out);
                        res.extend_from_slice(&line_out);
                    }
                    res
                })
                .collect();
            for (y, row) in rows.iter().enumerate() {
                for x in 0..nx {
                    for z in 0..nz {
                        out[x + nx * y + slab * z] = row[x * nz + z];
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_axis_sees_its_lines_in_order() {
        let dims = [3, 4, 5];
        let data: Vec<f64> = (0..60).map(|v| v as f64).collect();
        // Prefix sum along each axis, compared with a direct loop.
        for axis in 0..3 {
            let out = map_lines(&data, dims, axis, |i, o| {
                let mut s = 0.0;
                for (a, b) in i.iter().zip(o.iter_mut()) {
                    s += a;
                    *b = s;
                }
            });
            for z in 0..5 {
                for y in 0..4 {
                    for x in 0..3 {
                        let mut p = [x, y, z];
                        let mut s = 0.0;
                        for t in 0..=p[axis] {
                            p[axis] = t;
                            s += data[p[0] + 3 * (p[1] + 4 * p[2])];
                        }
                        assert_eq!(out[x + 3 * (y + 4 * z)], s, "axis {axis} at {x},{y},{z}");
                    }
                }
            }
        }
    }
}
