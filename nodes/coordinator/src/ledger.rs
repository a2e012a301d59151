//! The coordinator's book of cases: which are waiting, which worker runs which attempt,
//! which are done. Pure logic (no DDS, no clock of its own), so the rules that make a cohort
//! finish every case exactly once are tested directly:
//!
//! - a case runs on at most one worker at a time (one current attempt);
//! - a worker gets at most `min(capacity, max_per_worker)` cases;
//! - a result counts only if it comes from the current attempt; a late result of an
//!   abandoned attempt (a worker presumed dead that comes back) is ignored, so no case is
//!   reported twice;
//! - the cases of a lost worker go back to the queue (front, in their order) until
//!   `max_attempts` is used up, then the case fails with the reasons of every attempt.

use std::collections::BTreeMap;

/// A worker as the directory sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkerSlot {
    pub name: String,
    pub capacity: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub enum CaseState {
    Waiting,
    Running { worker: String, attempt: u32 },
    Done { worker: String },
    Failed { error: String },
}

#[derive(Debug, Clone, PartialEq)]
pub struct CaseEntry {
    pub id: String,
    pub path: String,
    pub out_dir: String,
    pub state: CaseState,
    /// Attempts started so far.
    pub attempts: u32,
    /// Why earlier attempts ended without a result.
    pub history: Vec<String>,
}

/// What became of a result handed to [`Ledger::finish`].
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// The case's result: record it.
    Accepted,
    /// Not the current attempt (or the case is already finished): drop it.
    Ignored(String),
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LedgerError {
    #[error("case {id} is listed twice (paths {first} and {second}); case ids must be unique in a cohort")]
    Duplicate { id: String, first: String, second: String },
}

#[derive(Debug, Default)]
pub struct Ledger {
    cases: Vec<CaseEntry>,
    /// Waiting case indices, in the order they are handed out.
    queue: Vec<usize>,
    max_attempts: u32,
}

impl Ledger {
    pub fn new(max_attempts: u32) -> Self {
        Ledger { max_attempts: max_attempts.max(1), ..Default::default() }
    }

    pub fn add(&mut self, id: &str, path: &str, out_dir: &str) -> Result<(), LedgerError> {
        if let Some(existing) = self.cases.iter().find(|c| c.id == id) {
            return Err(LedgerError::Duplicate { id: id.into(), first: existing.path.clone(), second: path.into() });
        }
        self.queue.push(self.cases.len());
        self.cases.push(CaseEntry {
            id: id.into(),
            path: path.into(),
            out_dir: out_dir.into(),
            state: CaseState::Waiting,
            attempts: 0,
            history: Vec::new(),
        });
        Ok(())
    }

    pub fn cases(&self) -> &[CaseEntry] {
        &self.cases
    }

    pub fn get(&self, id: &str) -> Option<&CaseEntry> {
        self.cases.iter().find(|c| c.id == id)
    }

    /// Cases running on `worker`.
    pub fn load(&self, worker: &str) -> usize {
        self.cases.iter().filter(|c| matches!(&c.state, CaseState::Running { worker: w, .. } if w == worker)).count()
    }

    /// The next (case, worker, attempt) to start, if a case waits and a worker has room:
    /// the least loaded worker (ties by name, so the choice is reproducible). The case is
    /// marked running.
    pub fn assign(&mut self, workers: &[WorkerSlot], max_per_worker: usize) -> Option<(CaseEntry, String, u32)> {
        self.assign_where(workers, max_per_worker, |_| true)
    }

    /// [`Ledger::assign`] of the first waiting case `allowed` lets go (by case id); the others
    /// keep their place in the queue.
    pub fn assign_where(
        &mut self,
        workers: &[WorkerSlot],
        max_per_worker: usize,
        allowed: impl Fn(&str) -> bool,
    ) -> Option<(CaseEntry, String, u32)> {
        let position = self.queue.iter().position(|&i| allowed(&self.cases[i].id))?;
        let index = self.queue[position];
        let worker = workers
            .iter()
            .map(|w| (self.load(&w.name), w))
            .filter(|(load, w)| *load < w.capacity.min(max_per_worker))
            .min_by(|(a, w1), (b, w2)| a.cmp(b).then_with(|| w1.name.cmp(&w2.name)))
            .map(|(_, w)| w.name.clone())?;
        self.queue.remove(position);
        let case = &mut self.cases[index];
        case.attempts += 1;
        case.state = CaseState::Running { worker: worker.clone(), attempt: case.attempts };
        Some((case.clone(), worker, case.attempts))
    }

    /// The attempt ended without a result (the goal was rejected, the worker was lost, the
    /// call timed out): the case waits again, first in line, or fails when its attempts are
    /// used up. Returns true when it went back to the queue.
    pub fn abandon(&mut self, id: &str, attempt: u32, reason: &str) -> bool {
        let max_attempts = self.max_attempts;
        let Some(index) = self.index_of_attempt(id, attempt) else {
            return false;
        };
        let case = &mut self.cases[index];
        case.history.push(format!("attempt {attempt}: {reason}"));
        if case.attempts >= max_attempts {
            case.state = CaseState::Failed {
                error: format!("gave up after {} attempts: {}", case.attempts, case.history.join("; ")),
            };
            false
        } else {
            case.state = CaseState::Waiting;
            self.queue.insert(0, index);
            true
        }
    }

    /// Every case running on `worker` goes back to the queue (see [`Ledger::abandon`]), in
    /// case order. Returns the ids of the cases concerned.
    pub fn worker_lost(&mut self, worker: &str, reason: &str) -> Vec<String> {
        let running: Vec<(String, u32)> = self
            .cases
            .iter()
            .filter_map(|c| match &c.state {
                CaseState::Running { worker: w, attempt } if w == worker => Some((c.id.clone(), *attempt)),
                _ => None,
            })
            .collect();
        // Abandoned in reverse so the queue's front keeps the cases in their order.
        for (id, attempt) in running.iter().rev() {
            self.abandon(id, *attempt, reason);
        }
        running.into_iter().map(|(id, _)| id).collect()
    }

    /// A worker returned a result for (case, attempt). `error` is the case's fatal error, if
    /// any: the case then fails (the worker ran it; running it again would fail the same way).
    pub fn finish(&mut self, id: &str, attempt: u32, worker: &str, error: Option<String>) -> Verdict {
        let Some(index) = self.index_of_attempt(id, attempt) else {
            let state = self.get(id).map(|c| format!("{:?}", c.state)).unwrap_or_else(|| "unknown".into());
            return Verdict::Ignored(format!(
                "result of case {id} attempt {attempt} from {worker} ignored: not its current attempt (case is {state})"
            ));
        };
        let case = &mut self.cases[index];
        case.state = match error {
            None => CaseState::Done { worker: worker.into() },
            Some(error) => CaseState::Failed { error },
        };
        Verdict::Accepted
    }

    /// A waiting case is already done without running it (its complete result was found,
    /// made by `source`). Returns false when the case is not waiting (running cases keep their
    /// attempt: its result comes through the ledger as usual).
    pub fn adopt(&mut self, id: &str, source: &str) -> bool {
        let Some(index) = self.cases.iter().position(|c| c.id == id && c.state == CaseState::Waiting) else {
            return false;
        };
        self.queue.retain(|&i| i != index);
        self.cases[index].state = CaseState::Done { worker: source.into() };
        true
    }

    /// Whether `case` runs on `worker` (an attempt of this ledger).
    pub fn runs_on(&self, worker: &str, case: &str) -> bool {
        self.cases
            .iter()
            .any(|c| c.id == case && matches!(&c.state, CaseState::Running { worker: w, .. } if w == worker))
    }

    fn index_of_attempt(&self, id: &str, attempt: u32) -> Option<usize> {
        self.cases
            .iter()
            .position(|c| c.id == id && matches!(c.state, CaseState::Running { attempt: a, .. } if a == attempt))
    }

    /// Every case is done or failed.
    pub fn finished(&self) -> bool {
        self.cases.iter().all(|c| matches!(c.state, CaseState::Done { .. } | CaseState::Failed { .. }))
    }

    /// (done, failed, running, waiting).
    pub fn counts(&self) -> (usize, usize, usize, usize) {
        let mut counts = BTreeMap::<u8, usize>::new();
        for c in &self.cases {
            let key = match c.state {
                CaseState::Done { .. } => 0,
                CaseState::Failed { .. } => 1,
                CaseState::Running { .. } => 2,
                CaseState::Waiting => 3,
            };
            *counts.entry(key).or_default() += 1;
        }
        let get = |k| counts.get(&k).copied().unwrap_or(0);
        (get(0), get(1), get(2), get(3))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slots(names: &[(&str, usize)]) -> Vec<WorkerSlot> {
        names.iter().map(|(n, c)| WorkerSlot { name: n.to_string(), capacity: *c }).collect()
    }

    fn cohort(n: usize) -> Ledger {
        let mut l = Ledger::new(3);
        for k in 0..n {
            l.add(&format!("c{k}"), &format!("/cases/c{k}"), &format!("/out/c{k}")).unwrap();
        }
        l
    }

    #[test]
    fn assigns_to_the_least_loaded_worker_within_the_limits() {
        let mut l = cohort(5);
        let w = slots(&[("b", 4), ("a", 4)]);
        let got: Vec<(String, String)> =
            std::iter::from_fn(|| l.assign(&w, 2)).map(|(c, worker, _)| (c.id, worker)).collect();
        // Two per worker at most: 4 of 5 start, alternating, ties broken by name.
        assert_eq!(
            got,
            [("c0", "a"), ("c1", "b"), ("c2", "a"), ("c3", "b")].map(|(c, w)| (c.to_string(), w.to_string()))
        );
        assert_eq!(l.counts(), (0, 0, 4, 1));
        // A worker's own capacity is a limit too.
        let mut l = cohort(3);
        assert_eq!(std::iter::from_fn(|| l.assign(&slots(&[("a", 1)]), 8)).count(), 1);
    }

    #[test]
    fn a_lost_worker_s_case_runs_again_elsewhere_and_its_late_result_is_ignored() {
        let mut l = cohort(2);
        let w = slots(&[("a", 1), ("b", 1)]);
        let (c0, w0, a0) = l.assign(&w, 1).unwrap();
        let (c1, w1, a1) = l.assign(&w, 1).unwrap();
        assert_eq!((w0.as_str(), w1.as_str()), ("a", "b"));
        assert_eq!(l.worker_lost("a", "no heartbeat for 5 s"), vec![c0.id.clone()]);
        // Only b is left; it finishes c1 and then gets c0 again (attempt 2).
        assert_eq!(l.assign(&slots(&[("b", 1)]), 1), None);
        assert_eq!(l.finish(&c1.id, a1, "b", None), Verdict::Accepted);
        let (again, worker, attempt) = l.assign(&slots(&[("b", 1)]), 1).unwrap();
        assert_eq!((again.id.as_str(), worker.as_str(), attempt), ("c0", "b", 2));
        // The dead worker's first attempt reports after all: ignored.
        assert!(matches!(l.finish("c0", a0, "a", None), Verdict::Ignored(_)));
        assert_eq!(l.finish("c0", 2, "b", None), Verdict::Accepted);
        // And a second report of the same attempt too.
        assert!(matches!(l.finish("c0", 2, "b", None), Verdict::Ignored(_)));
        assert!(l.finished());
        assert_eq!(l.counts(), (2, 0, 0, 0));
        assert_eq!(l.get("c0").unwrap().history, vec!["attempt 1: no heartbeat for 5 s".to_string()]);
    }

    #[test]
    fn a_case_fails_after_its_attempts_are_used_up_and_keeps_its_reasons() {
        let mut l = cohort(1);
        let w = slots(&[("a", 1)]);
        for k in 1..=3 {
            let (_, _, attempt) = l.assign(&w, 1).unwrap();
            assert_eq!(attempt, k);
            assert_eq!(l.abandon("c0", attempt, &format!("reason {k}")), k < 3);
        }
        assert!(l.finished());
        match &l.get("c0").unwrap().state {
            CaseState::Failed { error } => {
                assert!(error.contains("3 attempts") && error.contains("reason 1") && error.contains("reason 3"))
            }
            s => panic!("{s:?}"),
        }
    }

    #[test]
    fn requeued_cases_go_first_in_their_order_and_fatal_results_fail_the_case() {
        let mut l = cohort(4);
        let w = slots(&[("a", 2), ("b", 2)]);
        let started: Vec<_> = std::iter::from_fn(|| l.assign(&w, 2)).collect();
        assert_eq!(started.len(), 4);
        l.worker_lost("a", "gone");
        let next: Vec<String> = std::iter::from_fn(|| l.assign(&slots(&[("c", 2)]), 2)).map(|(c, _, _)| c.id).collect();
        assert_eq!(next, ["c0", "c2"]);
        assert_eq!(l.finish("c1", 1, "b", Some("bad case".into())), Verdict::Accepted);
        assert_eq!(l.get("c1").unwrap().state, CaseState::Failed { error: "bad case".into() });
        assert!(!l.finished());
    }

    #[test]
    fn an_adopted_case_is_done_without_running_and_only_a_waiting_case_is_adopted() {
        let mut l = cohort(3);
        let w = slots(&[("a", 1)]);
        let (c0, _, _) = l.assign(&w, 1).unwrap();
        assert!(l.runs_on("a", &c0.id) && !l.runs_on("b", &c0.id) && !l.runs_on("a", "c1"));
        assert!(!l.adopt("c0", "out dir"), "a running case keeps its attempt");
        assert!(l.adopt("c1", "out dir"));
        assert!(!l.adopt("c1", "out dir"), "once");
        assert_eq!(l.get("c1").unwrap().state, CaseState::Done { worker: "out dir".into() });
        // c1 left the queue: the next case handed out is c2.
        assert_eq!(l.finish("c0", 1, "a", None), Verdict::Accepted);
        assert_eq!(l.assign(&w, 1).unwrap().0.id, "c2");
        assert_eq!(l.counts(), (2, 0, 1, 0));
    }

    #[test]
    fn a_held_case_keeps_its_place_while_the_next_one_starts() {
        let mut l = cohort(3);
        let w = slots(&[("a", 2)]);
        assert_eq!(l.assign_where(&w, 2, |id| id != "c0").unwrap().0.id, "c1");
        assert_eq!(l.assign_where(&w, 2, |id| id != "c0").unwrap().0.id, "c2");
        // Only the held case waits; once let go it starts where there is room.
        assert_eq!(l.assign_where(&slots(&[("b", 1)]), 1, |id| id != "c0"), None);
        assert_eq!(l.assign(&slots(&[("b", 1)]), 1).unwrap().0.id, "c0");
    }

    #[test]
    fn duplicate_case_ids_are_refused() {
        let mut l = cohort(1);
        let e = l.add("c0", "/elsewhere", "/out").unwrap_err();
        assert!(e.to_string().contains("/cases/c0") && e.to_string().contains("/elsewhere"));
    }
}
