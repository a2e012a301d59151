//! A small L-BFGS minimiser (two-loop recursion, strong-Wolfe line search by bracketing
//! and safeguarded quadratic interpolation). Written here rather than taken from a crate:
//! the affine problem has ≤ 12 unknowns, needs a hard cap on *function evaluations*
//! (Greedy's `-n` semantics) and must be deterministic; ~150 lines cover that without
//! the dependency tree and API churn of a general optimisation framework.

/// Stopping rules and history length.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LbfgsSettings {
    pub memory: usize,
    pub max_evaluations: usize,
    pub gradient_tolerance: f64,
    pub cost_tolerance: f64,
}

/// The best point found and how much it cost to find it.
#[derive(Debug, Clone)]
pub(crate) struct LbfgsOutcome {
    pub x: Vec<f64>,
    pub cost: f64,
    pub evaluations: usize,
}

/// The objective: cost and gradient at a point.
pub(crate) type Objective<'f> = dyn FnMut(&[f64]) -> (f64, Vec<f64>) + 'f;

const C1: f64 = 1e-4;
const C2: f64 = 0.9;
const MAX_LINE_STEPS: usize = 20;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Counts evaluations, keeps the best point and refuses to exceed the budget.
struct Budget<'f> {
    f: &'f mut Objective<'f>,
    used: usize,
    max: usize,
    best: (Vec<f64>, f64),
}

impl Budget<'_> {
    fn eval(&mut self, x: &[f64]) -> Option<(f64, Vec<f64>)> {
        if self.used >= self.max {
            return None;
        }
        self.used += 1;
        let (c, g) = (self.f)(x);
        if c < self.best.1 {
            self.best = (x.to_vec(), c);
        }
        Some((c, g))
    }
}

/// A point accepted by the line search.
struct Step {
    x: Vec<f64>,
    cost: f64,
    grad: Vec<f64>,
}

/// Strong-Wolfe line search along `d` from (x, f0, g0); `None` if no acceptable point.
fn line_search(b: &mut Budget, x: &[f64], f0: f64, g0: &[f64], d: &[f64], first: f64) -> Option<Step> {
    let dphi0 = dot(g0, d);
    let at = |a: f64| -> Vec<f64> { x.iter().zip(d).map(|(xi, di)| xi + a * di).collect() };
    let mut probe = |b: &mut Budget, a: f64| -> Option<(Vec<f64>, f64, Vec<f64>, f64)> {
        let xa = at(a);
        let (c, g) = b.eval(&xa)?;
        let dp = dot(&g, d);
        Some((xa, c, g, dp))
    };
    let (mut a_prev, mut f_prev, mut dp_prev) = (0.0, f0, dphi0);
    let mut a = first;
    for i in 0..MAX_LINE_STEPS {
        let (xa, fa, ga, dpa) = probe(b, a)?;
        if !fa.is_finite() || fa > f0 + C1 * a * dphi0 || (i > 0 && fa >= f_prev) {
            return zoom(b, &mut probe, f0, dphi0, (a_prev, f_prev, dp_prev), (a, fa));
        }
        if dpa.abs() <= -C2 * dphi0 {
            return Some(Step { x: xa, cost: fa, grad: ga });
        }
        if dpa >= 0.0 {
            return zoom(b, &mut probe, f0, dphi0, (a, fa, dpa), (a_prev, f_prev));
        }
        (a_prev, f_prev, dp_prev) = (a, fa, dpa);
        a *= 2.0;
    }
    None
}

type Probe<'a> = dyn FnMut(&mut Budget, f64) -> Option<(Vec<f64>, f64, Vec<f64>, f64)> + 'a;

/// Narrows [lo, hi] (lo satisfies sufficient decrease) until the curvature condition holds.
fn zoom(b: &mut Budget, probe: &mut Probe, f0: f64, dphi0: f64, lo: (f64, f64, f64), hi: (f64, f64)) -> Option<Step> {
    let (mut a_lo, mut f_lo, mut dp_lo) = lo;
    let (mut a_hi, mut f_hi) = hi;
    for _ in 0..MAX_LINE_STEPS {
        // Minimiser of the quadratic through f_lo, dp_lo, f_hi, kept inside the middle 80 %.
        let w = a_hi - a_lo;
        let denom = 2.0 * (f_hi - f_lo - dp_lo * w);
        let mut a = if denom.abs() > 1e-300 { a_lo - dp_lo * w * w / denom } else { a_lo + 0.5 * w };
        let (lo_b, hi_b) = (a_lo.min(a_hi), a_lo.max(a_hi));
        let margin = 0.1 * (hi_b - lo_b);
        if !a.is_finite() || a < lo_b + margin || a > hi_b - margin {
            a = a_lo + 0.5 * w;
        }
        let (xa, fa, ga, dpa) = probe(b, a)?;
        if !fa.is_finite() || fa > f0 + C1 * a * dphi0 || fa >= f_lo {
            (a_hi, f_hi) = (a, fa);
        } else {
            if dpa.abs() <= -C2 * dphi0 {
                return Some(Step { x: xa, cost: fa, grad: ga });
            }
            if dpa * (a_hi - a_lo) >= 0.0 {
                (a_hi, f_hi) = (a_lo, f_lo);
            }
            (a_lo, f_lo, dp_lo) = (a, fa, dpa);
        }
        if (a_hi - a_lo).abs() < 1e-12 {
            break;
        }
    }
    None
}

/// Minimises `f` (cost and gradient) from `x0` within the evaluation budget.
pub(crate) fn minimize(f: &mut Objective, x0: &[f64], settings: &LbfgsSettings) -> LbfgsOutcome {
    let mut b = Budget { f, used: 0, max: settings.max_evaluations, best: (x0.to_vec(), f64::INFINITY) };
    let Some((mut cost, mut grad)) = b.eval(x0) else {
        return LbfgsOutcome { x: x0.to_vec(), cost: f64::NAN, evaluations: 0 };
    };
    let mut x = x0.to_vec();
    let mut history: Vec<(Vec<f64>, Vec<f64>, f64)> = Vec::new();
    loop {
        if dot(&grad, &grad).sqrt() <= settings.gradient_tolerance {
            break;
        }
        let (d, first) = direction(&grad, &history);
        let step = line_search(&mut b, &x, cost, &grad, &d, first);
        let progressed = step.as_ref().is_some_and(|s| cost - s.cost > settings.cost_tolerance * cost.abs().max(1.0));
        if let Some(step) = step {
            let s: Vec<f64> = step.x.iter().zip(&x).map(|(a, c)| a - c).collect();
            let y: Vec<f64> = step.grad.iter().zip(&grad).map(|(a, c)| a - c).collect();
            let sy = dot(&s, &y);
            if sy > 1e-12 * dot(&y, &y).max(1e-300) {
                history.push((s, y, 1.0 / sy));
                if history.len() > settings.memory {
                    history.remove(0);
                }
            }
            (x, cost, grad) = (step.x, step.cost, step.grad);
        }
        if !progressed {
            // A failed or stalled step: the quasi-Newton model may be stale; retry once
            // from steepest descent, stop if that stalls too.
            if history.is_empty() || b.used >= b.max {
                break;
            }
            history.clear();
        }
    }
    let (bx, bc) = b.best.clone();
    LbfgsOutcome { x: bx, cost: bc, evaluations: b.used }
}

/// Two-loop recursion: d = −H g; the first step length is 1 with history, else a step
/// of unit length along −g (one scaled unit ≈ one voxel of motion).
fn direction(grad: &[f64], history: &[(Vec<f64>, Vec<f64>, f64)]) -> (Vec<f64>, f64) {
    let mut q = grad.to_vec();
    if history.is_empty() {
        let n = dot(grad, grad).sqrt().max(1e-300);
        return (q.iter().map(|v| -v).collect(), 1.0 / n);
    }
    let mut alphas = Vec::with_capacity(history.len());
    for (s, y, rho) in history.iter().rev() {
        let a = rho * dot(s, &q);
        q.iter_mut().zip(y).for_each(|(qi, yi)| *qi -= a * yi);
        alphas.push(a);
    }
    let (s, y, _) = &history[history.len() - 1];
    let gamma = dot(s, y) / dot(y, y);
    q.iter_mut().for_each(|v| *v *= gamma);
    for ((s, y, rho), a) in history.iter().zip(alphas.iter().rev()) {
        let beta = rho * dot(y, &q);
        q.iter_mut().zip(s).for_each(|(qi, si)| *qi += (a - beta) * si);
    }
    let d: Vec<f64> = q.iter().map(|v| -v).collect();
    if dot(&d, grad) >= 0.0 {
        let n = dot(grad, grad).sqrt().max(1e-300);
        return (grad.iter().map(|v| -v).collect(), 1.0 / n);
    }
    (d, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimises_the_rosenbrock_function() {
        let mut f = |x: &[f64]| {
            let (a, b) = (x[0], x[1]);
            let c = (1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2);
            (c, vec![-2.0 * (1.0 - a) - 400.0 * a * (b - a * a), 200.0 * (b - a * a)])
        };
        let s = LbfgsSettings { memory: 5, max_evaluations: 500, gradient_tolerance: 1e-8, cost_tolerance: 0.0 };
        let out = minimize(&mut f, &[-1.2, 1.0], &s);
        assert!((out.x[0] - 1.0).abs() < 1e-5 && (out.x[1] - 1.0).abs() < 1e-5, "{:?}", out.x);
        assert!(out.evaluations <= 500);
    }

    #[test]
    fn respects_the_evaluation_cap_and_returns_the_best_point() {
        let mut calls = 0;
        let mut f = |x: &[f64]| {
            calls += 1;
            let c: f64 = x.iter().enumerate().map(|(i, v)| (i + 1) as f64 * (v - 1.0).powi(2)).sum();
            (c, x.iter().enumerate().map(|(i, v)| 2.0 * (i + 1) as f64 * (v - 1.0)).collect())
        };
        let s = LbfgsSettings { memory: 3, max_evaluations: 7, gradient_tolerance: 0.0, cost_tolerance: 0.0 };
        let out = minimize(&mut f, &[0.0; 6], &s);
        assert_eq!(out.evaluations, 7);
        assert_eq!(calls, 7);
        assert!(out.cost < 21.0 * 0.5, "cost {}", out.cost);
    }
}
