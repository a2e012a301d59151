//! How long-running library code reports what it is doing.
//!
//! Libraries never print. They take an `&dyn Observer` and report stages, progress
//! and scalar values (iterations, metric values, residuals). The CLI turns these
//! into progress bars, the nodes into feedback messages, the recorder into logs.
//! Observers must be `Sync`: rayon workers may report progress concurrently.

/// Something a library reports while it works.
#[derive(Debug, Clone, PartialEq)]
pub enum Event<'a> {
    /// A named stage starts; `total` units of work are expected (0 if unknown).
    StageStarted { stage: &'a str, total: u64 },
    /// `done` of the stage's `total` units are finished.
    Progress { stage: &'a str, done: u64 },
    /// The stage is over.
    StageFinished { stage: &'a str },
    /// A scalar value at some iteration (a metric, a residual, an energy).
    Value { stage: &'a str, name: &'a str, iteration: u64, value: f64 },
    /// A human-readable note (a warning, a decision taken).
    Note { stage: &'a str, text: &'a str },
}

/// Receives events. Implementations decide what to show or keep.
pub trait Observer: Sync {
    fn event(&self, event: Event<'_>);
}

/// Discards everything: for tests and callers that do not care.
pub struct Silent;

impl Observer for Silent {
    fn event(&self, _event: Event<'_>) {}
}

/// Brackets a stage: reports `StageStarted` now and `StageFinished` when dropped,
/// so a stage is closed even when the work returns early with an error.
pub struct Stage<'o> {
    observer: &'o dyn Observer,
    name: &'static str,
}

impl<'o> Stage<'o> {
    pub fn start(observer: &'o dyn Observer, name: &'static str, total: u64) -> Self {
        observer.event(Event::StageStarted { stage: name, total });
        Stage { observer, name }
    }

    pub fn progress(&self, done: u64) {
        self.observer.event(Event::Progress { stage: self.name, done });
    }

    pub fn value(&self, name: &str, iteration: u64, value: f64) {
        self.observer.event(Event::Value { stage: self.name, name, iteration, value });
    }

    pub fn note(&self, text: &str) {
        self.observer.event(Event::Note { stage: self.name, text });
    }
}

impl Drop for Stage<'_> {
    fn drop(&mut self) {
        self.observer.event(Event::StageFinished { stage: self.name });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    struct Collect(Mutex<Vec<String>>);
    impl Observer for Collect {
        fn event(&self, e: Event<'_>) {
            self.0.lock().unwrap().push(format!("{e:?}"));
        }
    }

    #[test]
    fn stage_is_closed_on_early_return() {
        let c = Collect(Mutex::new(Vec::new()));
        let work = |fail: bool| -> Result<(), ()> {
            let s = Stage::start(&c, "work", 2);
            s.progress(1);
            if fail {
                return Err(());
            }
            s.progress(2);
            Ok(())
        };
        assert!(work(true).is_err());
        let log = c.0.lock().unwrap();
        assert_eq!(log.len(), 3);
        assert!(log[2].contains("StageFinished"));
    }
}
