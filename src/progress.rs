//! The CLI's observer: library stages become progress bars on stderr.

use std::collections::HashMap;
use std::sync::Mutex;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use vt_observe::{Event, Observer};

/// Shows one bar per running stage; notes are printed above the bars.
/// With `quiet`, nothing is drawn (for scripts and CI logs).
pub struct ProgressBars {
    multi: MultiProgress,
    bars: Mutex<HashMap<String, ProgressBar>>,
}

impl ProgressBars {
    pub fn new(quiet: bool) -> Self {
        let target = if quiet { ProgressDrawTarget::hidden() } else { ProgressDrawTarget::stderr() };
        ProgressBars { multi: MultiProgress::with_draw_target(target), bars: Mutex::new(HashMap::new()) }
    }

    fn style(total: u64) -> ProgressStyle {
        let template = if total > 0 {
            "{spinner} {msg:<28} [{bar:30}] {pos}/{len} {elapsed}"
        } else {
            "{spinner} {msg:<28} {elapsed}"
        };
        ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar()).progress_chars("=> ")
    }
}

impl Observer for ProgressBars {
    fn event(&self, event: Event<'_>) {
        // A poisoned lock only means another thread panicked while drawing; keep going.
        let mut bars = self.bars.lock().unwrap_or_else(|p| p.into_inner());
        match event {
            Event::StageStarted { stage, total } => {
                let bar = self.multi.add(ProgressBar::new(total));
                bar.set_style(Self::style(total));
                bar.set_message(stage.to_string());
                bars.insert(stage.to_string(), bar);
            }
            Event::Progress { stage, done } => {
                if let Some(bar) = bars.get(stage) {
                    bar.set_position(done);
                }
            }
            Event::StageFinished { stage } => {
                if let Some(bar) = bars.remove(stage) {
                    bar.finish_and_clear();
                }
            }
            Event::Value { .. } => {}
            Event::Note { stage, text } => {
                let _ = self.multi.println(format!("{stage}: {text}"));
            }
        }
    }
}
