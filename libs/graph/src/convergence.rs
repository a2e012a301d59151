//! Convergence curves of a step: the scalar values its solvers report through vt-observe
//! (registration cost per iteration, FE Newton residuals, load factors …), kept per
//! (stage, name) and carried in the step message's `StepOutcome.convergence`, so viewers
//! (Rerun) and the audit see how each solve went, not only that it ended.

use std::sync::Mutex;

use vt_msgs::ConvergenceSeries;
use vt_observe::{Event, Observer};

/// Values measured in wall-clock time differ between runs; a curve is kept only when it is
/// as deterministic as the step (audits compare the curves bit for bit).
fn is_wall_clock(name: &str) -> bool {
    name.contains("seconds")
}

/// An observer that forwards every event to `inner` and keeps the reported values.
pub struct ConvergenceWatch<'a> {
    inner: &'a dyn Observer,
    series: Mutex<Vec<ConvergenceSeries>>,
}

impl<'a> ConvergenceWatch<'a> {
    pub fn new(inner: &'a dyn Observer) -> Self {
        ConvergenceWatch { inner, series: Mutex::new(Vec::new()) }
    }

    /// The curves in the order their first value came.
    pub fn into_series(self) -> Vec<ConvergenceSeries> {
        self.series.into_inner().unwrap_or_else(|p| p.into_inner())
    }

    fn keep(&self, stage: &str, name: &str, iteration: u64, value: f64) {
        let mut series = self.series.lock().unwrap_or_else(|p| p.into_inner());
        let index = match series.iter().position(|s| s.stage == stage && s.name == name) {
            Some(i) => i,
            None => {
                series.push(ConvergenceSeries {
                    stage: stage.to_string(),
                    name: name.to_string(),
                    ..Default::default()
                });
                series.len() - 1
            }
        };
        series[index].iterations.push(iteration);
        series[index].values.push(value);
    }
}

impl Observer for ConvergenceWatch<'_> {
    fn event(&self, event: Event<'_>) {
        if let Event::Value { stage, name, iteration, value } = &event {
            if !is_wall_clock(name) {
                self.keep(stage, name, *iteration, *value);
            }
        }
        self.inner.event(event);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vt_observe::{Silent, Stage};

    struct Count(Mutex<usize>);
    impl Observer for Count {
        fn event(&self, _: Event<'_>) {
            *self.0.lock().unwrap() += 1;
        }
    }

    #[test]
    fn keeps_values_per_stage_and_name_in_order_and_forwards_everything() {
        let count = Count(Mutex::new(0));
        let watch = ConvergenceWatch::new(&count);
        {
            let affine = Stage::start(&watch, "affine", 0);
            affine.value("ncc", 1, -0.5);
            affine.value("ncc", 2, -0.75);
            affine.value("linear solve seconds", 2, 0.01);
            let fe = Stage::start(&watch, "fe", 0);
            fe.value("residual", 7, 1e-3);
            affine.value("ncc", 3, -0.8);
        }
        // 2 starts, 4 values kept + 1 dropped, 2 ends: every event reached the inner observer.
        assert_eq!(*count.0.lock().unwrap(), 2 + 5 + 2);
        let series = watch.into_series();
        assert_eq!(series.len(), 2);
        assert_eq!((series[0].stage.as_str(), series[0].name.as_str()), ("affine", "ncc"));
        assert_eq!(series[0].iterations, vec![1, 2, 3]);
        assert_eq!(series[0].values, vec![-0.5, -0.75, -0.8]);
        assert_eq!((series[1].stage.as_str(), series[1].name.as_str()), ("fe", "residual"));
        assert_eq!(series[1].values, vec![1e-3]);
        assert!(ConvergenceWatch::new(&Silent).into_series().is_empty());
    }
}
