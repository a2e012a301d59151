//! Pipeline progress (vt-observe events) as Progress messages: what the nodes publish on
//! `progress` and the worker turns into action feedback.

use std::collections::HashMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use tokio::sync::mpsc::UnboundedSender;
use vt_msgs::{CaseHeader, Progress};
use vt_observe::{Event, Observer};

/// At most one message per stage in this interval (the FE and registration loops report
/// every iteration), except stage starts and ends, which always go out.
const MIN_INTERVAL: Duration = Duration::from_millis(250);

/// An [`Observer`] that sends Progress messages of one case into a channel (the node's
/// publishing task drains it). Usable from the blocking threads the steps run on.
pub struct ProgressObserver {
    header: CaseHeader,
    tx: UnboundedSender<Progress>,
    stages: Mutex<HashMap<String, StageState>>,
}

struct StageState {
    total: u64,
    last_sent: Option<Instant>,
}

impl ProgressObserver {
    /// `header` is copied into every message (case id, run id, node).
    pub fn new(header: CaseHeader, tx: UnboundedSender<Progress>) -> Self {
        ProgressObserver { header, tx, stages: Mutex::new(HashMap::new()) }
    }

    fn send(&self, stage: &str, fraction: f64, message: String) {
        let mut header = self.header.clone();
        header.header.stamp = crate::now();
        // A closed channel means the node is shutting down; the step's result no longer matters.
        let _ = self.tx.send(Progress { header, stage: stage.to_string(), fraction, message });
    }
}

impl Observer for ProgressObserver {
    fn event(&self, event: Event<'_>) {
        let mut stages = self.stages.lock().unwrap_or_else(|p| p.into_inner());
        match event {
            Event::StageStarted { stage, total } => {
                stages.insert(stage.to_string(), StageState { total, last_sent: Some(Instant::now()) });
                drop(stages);
                self.send(stage, if total > 0 { 0.0 } else { -1.0 }, format!("{stage} started"));
            }
            Event::Progress { stage, done } => {
                let Some(state) = stages.get_mut(stage) else { return };
                if state.last_sent.is_some_and(|t| t.elapsed() < MIN_INTERVAL) {
                    return;
                }
                state.last_sent = Some(Instant::now());
                let (fraction, message) = if state.total > 0 {
                    ((done as f64 / state.total as f64).min(1.0), format!("{done}/{}", state.total))
                } else {
                    (-1.0, format!("{done}"))
                };
                drop(stages);
                self.send(stage, fraction, message);
            }
            Event::StageFinished { stage } => {
                stages.remove(stage);
                drop(stages);
                self.send(stage, 1.0, format!("{stage} done"));
            }
            Event::Note { stage, text } => {
                drop(stages);
                self.send(stage, -1.0, text.to_string());
            }
            Event::Value { .. } => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vt_observe::Stage;

    #[test]
    fn stages_give_start_progress_and_end_with_fractions() {
        let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
        let mut header = CaseHeader::default();
        header.case_id = "c1".into();
        let observer = ProgressObserver::new(header, tx);
        {
            let stage = Stage::start(&observer, "FE closure", 4);
            std::thread::sleep(MIN_INTERVAL + Duration::from_millis(20));
            stage.progress(1);
            // Too soon after the last one: dropped.
            stage.progress(2);
        }
        let got: Vec<(String, f64)> =
            std::iter::from_fn(|| rx.try_recv().ok()).map(|p| (p.message, p.fraction)).collect();
        assert_eq!(
            got,
            vec![("FE closure started".into(), 0.0), ("1/4".into(), 0.25), ("FE closure done".into(), 1.0)]
        );
    }
}
