//! Wall time per step, and one observer stage per step so a front end shows a bar per
//! step with its time. Times are reported, never used in a computed value.

use std::collections::BTreeMap;
use std::time::Instant;

use vt_observe::{Observer, Stage};

/// Step name → seconds (report.json `timings_s`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Timings(pub BTreeMap<String, f64>);

impl Timings {
    /// Runs `work` inside the observer stage `stage` and adds its wall time to `key`.
    pub fn step<T>(&mut self, key: &str, stage: &'static str, observer: &dyn Observer, work: impl FnOnce() -> T) -> T {
        let guard = Stage::start(observer, stage, 1);
        let start = Instant::now();
        let out = work();
        *self.0.entry(key.to_string()).or_insert(0.0) += start.elapsed().as_secs_f64();
        guard.progress(1);
        out
    }
}
