//! A smooth radius field r(ψ, h) fitted to scattered midpoint samples on the grid.
//!
//! Minimises Σ w_n (r_n − d_n)² + μ Σ (Δr)² (a thin-plate energy with the 5-point
//! Laplacian in grid units) by conjugate gradients; nodes without data are filled by the
//! smoothness term, so holes and the margin around the leaflet get a smooth extension.
//! Outliers (spurs, segmentation noise) are down-weighted by two Huber reweighting rounds.

/// Conjugate-gradient iterations per solve; enough for grids of a few 10⁴ nodes started
/// from the column-wise interpolated data.
const CG_ITERATIONS: usize = 1500;

/// Grid data for the fit: `data[n]` is the sample at node n (NaN where none).
pub(crate) struct FitProblem<'a> {
    pub cols: usize,
    pub rows: usize,
    pub data: &'a [f64],
    /// Smoothness weight μ (dimensionless: per grid cell).
    pub smoothing: f64,
}

fn laplacian(x: &[f64], cols: usize, rows: usize, out: &mut [f64]) {
    for i in 0..cols {
        for j in 0..rows {
            let n = i * rows + j;
            out[n] = if i == 0 || j == 0 || i + 1 == cols || j + 1 == rows {
                0.0
            } else {
                x[n - rows] + x[n + rows] + x[n - 1] + x[n + 1] - 4.0 * x[n]
            };
        }
    }
}

/// Transpose of [`laplacian`] (the operator is symmetric on interior nodes only).
fn laplacian_transpose(y: &[f64], cols: usize, rows: usize, out: &mut [f64]) {
    out.iter_mut().for_each(|v| *v = 0.0);
    for i in 1..cols.saturating_sub(1) {
        for j in 1..rows.saturating_sub(1) {
            let n = i * rows + j;
            let v = y[n];
            out[n] -= 4.0 * v;
            out[n - rows] += v;
            out[n + rows] += v;
            out[n - 1] += v;
            out[n + 1] += v;
        }
    }
}

struct Operator<'a> {
    cols: usize,
    rows: usize,
    weights: &'a [f64],
    smoothing: f64,
    scratch: Vec<f64>,
}

impl Operator<'_> {
    /// out = W x + μ Lᵀ L x.
    fn apply(&mut self, x: &[f64], out: &mut [f64]) {
        laplacian(x, self.cols, self.rows, &mut self.scratch);
        laplacian_transpose(&self.scratch, self.cols, self.rows, out);
        for ((o, &w), &xv) in out.iter_mut().zip(self.weights).zip(x) {
            *o = *o * self.smoothing + w * xv;
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn solve(op: &mut Operator, rhs: &[f64], x: &mut [f64]) {
    let n = x.len();
    let mut ax = vec![0.0; n];
    op.apply(x, &mut ax);
    let mut r: Vec<f64> = rhs.iter().zip(&ax).map(|(b, a)| b - a).collect();
    let mut p = r.clone();
    let mut rr = dot(&r, &r);
    let scale = dot(rhs, rhs).max(1e-300);
    let mut ap = vec![0.0; n];
    for _ in 0..CG_ITERATIONS {
        if rr <= 1e-20 * scale {
            break;
        }
        op.apply(&p, &mut ap);
        let pap = dot(&p, &ap);
        if pap <= 0.0 {
            break;
        }
        let alpha = rr / pap;
        for k in 0..n {
            x[k] += alpha * p[k];
            r[k] -= alpha * ap[k];
        }
        let rr_new = dot(&r, &r);
        let beta = rr_new / rr;
        rr = rr_new;
        for k in 0..n {
            p[k] = r[k] + beta * p[k];
        }
    }
}

/// Column-wise linear interpolation of the data (constant beyond the ends), then the
/// mean of all data for empty columns: the starting point of the solve.
fn initial_guess(problem: &FitProblem) -> Vec<f64> {
    let (cols, rows) = (problem.cols, problem.rows);
    let known: Vec<f64> = problem.data.iter().copied().filter(|v| v.is_finite()).collect();
    let mean = known.iter().sum::<f64>() / known.len().max(1) as f64;
    let mut x = vec![mean; cols * rows];
    for i in 0..cols {
        let col = &problem.data[i * rows..(i + 1) * rows];
        let idx: Vec<usize> = (0..rows).filter(|&j| col[j].is_finite()).collect();
        if idx.is_empty() {
            continue;
        }
        for j in 0..rows {
            let pos = idx.partition_point(|&k| k < j);
            x[i * rows + j] = if pos == 0 {
                col[idx[0]]
            } else if pos == idx.len() {
                col[idx[idx.len() - 1]]
            } else {
                let (a, b) = (idx[pos - 1], idx[pos]);
                let t = (j - a) as f64 / (b - a) as f64;
                col[a] * (1.0 - t) + col[b] * t
            };
        }
    }
    x
}

/// The fitted field, with `huber` = the residual (mm) beyond which samples lose weight.
pub(crate) fn fit_field(problem: &FitProblem, huber_floor: f64) -> Vec<f64> {
    let n = problem.cols * problem.rows;
    let mut weights: Vec<f64> = problem.data.iter().map(|v| if v.is_finite() { 1.0 } else { 0.0 }).collect();
    let mut x = initial_guess(problem);
    for round in 0..3 {
        let rhs: Vec<f64> =
            problem.data.iter().zip(&weights).map(|(&d, &w)| if w > 0.0 { w * d } else { 0.0 }).collect();
        let mut op = Operator {
            cols: problem.cols,
            rows: problem.rows,
            weights: &weights,
            smoothing: problem.smoothing,
            scratch: vec![0.0; n],
        };
        solve(&mut op, &rhs, &mut x);
        if round == 2 {
            break;
        }
        let mut residuals: Vec<f64> =
            (0..n).filter(|&k| problem.data[k].is_finite()).map(|k| (problem.data[k] - x[k]).abs()).collect();
        if residuals.is_empty() {
            break;
        }
        residuals.sort_by(f64::total_cmp);
        let sigma = (1.4826 * residuals[residuals.len() / 2]).max(huber_floor);
        let limit = 2.5 * sigma;
        for k in 0..n {
            if problem.data[k].is_finite() {
                let e = (problem.data[k] - x[k]).abs();
                weights[k] = if e <= limit { 1.0 } else { limit / e };
            }
        }
    }
    x
}
