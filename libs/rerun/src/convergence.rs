//! A step's convergence curves (`StepOutcome.convergence`) as Rerun time series on the
//! `iteration` timeline: one entity per (step, stage, name) with its SeriesLines name, costs
//! and residuals under `convergence/`, the solvers' other values under `solver/`. The
//! x value is the solver's own iteration counter where it rises through the series, else the
//! sample's position (a registration restarts its counter on every pyramid level). Residuals
//! span orders of magnitude and Rerun's plots are linear: series named `…residual…` are shown
//! as log10 of the value.

use rerun::{RecordingStream, Scalars, SeriesLines};
use vt_msgs::ConvergenceSeries;

use crate::paths;
use crate::RerunError;

/// The x values of a series: its iterations where they rise strictly, else 0, 1, 2, ….
pub fn x_values(series: &ConvergenceSeries) -> Vec<i64> {
    let rising = series.iterations.windows(2).all(|w| w[0] < w[1]) && series.iterations.len() == series.values.len();
    if rising && series.iterations.iter().all(|&i| i <= i64::MAX as u64) {
        series.iterations.iter().map(|&i| i as i64).collect()
    } else {
        (0..series.values.len() as i64).collect()
    }
}

/// Whether a series is shown as log10 of its values.
pub fn is_logarithmic(series: &ConvergenceSeries) -> bool {
    series.name.contains("residual")
}

/// The values shown: log10 |v| for residuals (NaN for 0), else the values.
pub fn shown_values(series: &ConvergenceSeries) -> Vec<f64> {
    if is_logarithmic(series) {
        series.values.iter().map(|v| if *v == 0.0 { f64::NAN } else { v.abs().log10() }).collect()
    } else {
        series.values.clone()
    }
}

/// Whether a series is a convergence curve proper (a cost or a residual, under
/// `convergence/`) rather than a solver's step bookkeeping (pyramid level, load factor, time
/// step, iteration counts, under `solver/`).
pub fn is_curve(series: &ConvergenceSeries) -> bool {
    series.name.contains("cost") || series.name.contains("residual")
}

/// Logs every series of `step`.
pub fn log_convergence(rec: &RecordingStream, step: &str, series: &[ConvergenceSeries]) -> Result<(), RerunError> {
    for s in series {
        let root = if is_curve(s) { paths::CONVERGENCE } else { paths::SOLVER };
        let entity = paths::series(root, step, &s.stage, &s.name);
        let name = if is_logarithmic(s) {
            format!("{}: log10 {}", s.stage, s.name)
        } else {
            format!("{}: {}", s.stage, s.name)
        };
        rec.log_static(entity.as_str(), &SeriesLines::new().with_names([name]))
            .map_err(|e| RerunError::log(&entity, e))?;
        for (x, v) in x_values(s).into_iter().zip(shown_values(s)) {
            rec.set_time_sequence(paths::ITERATION_TIMELINE, x);
            let r = rec.log(entity.as_str(), &Scalars::single(v));
            rec.disable_timeline(paths::ITERATION_TIMELINE);
            r.map_err(|e| RerunError::log(&entity, e))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(name: &str, iterations: Vec<u64>, values: Vec<f64>) -> ConvergenceSeries {
        ConvergenceSeries { stage: "s".into(), name: name.into(), iterations, values }
    }

    #[test]
    fn x_follows_rising_iterations_else_the_sample_index() {
        assert_eq!(x_values(&series("cost", vec![2, 5, 9], vec![1.0; 3])), vec![2, 5, 9]);
        // Restarted per pyramid level.
        assert_eq!(x_values(&series("cost", vec![0, 1, 0, 1], vec![1.0; 4])), vec![0, 1, 2, 3]);
        let r = series("residual", vec![1, 2, 3], vec![100.0, 1e-3, 0.0]);
        let shown = shown_values(&r);
        assert_eq!(&shown[..2], &[2.0, -3.0]);
        assert!(shown[2].is_nan());
        assert_eq!(shown_values(&series("load factor", vec![1], vec![0.5])), vec![0.5]);
    }
}
