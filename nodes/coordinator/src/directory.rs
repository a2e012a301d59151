//! The workers the coordinator has heard from: the newest heartbeat of each and when it came.
//! A worker is alive while its heartbeats keep coming (within the timeout) and it has not
//! said it is stopping. Pure logic on given instants, so it is tested without a clock.

use std::collections::{BTreeMap, BTreeSet};
use std::time::{Duration, Instant};

use vt_msgs::WorkerStatus;

use crate::ledger::WorkerSlot;

pub struct Directory {
    timeout: Duration,
    workers: BTreeMap<String, (WorkerStatus, Instant)>,
    /// Workers that were alive at the last look (so a loss is reported once).
    alive_before: BTreeSet<String>,
}

impl Directory {
    pub fn new(timeout: Duration) -> Self {
        Directory { timeout, workers: BTreeMap::new(), alive_before: BTreeSet::new() }
    }

    pub fn heard(&mut self, status: WorkerStatus, at: Instant) {
        self.workers.insert(status.worker.clone(), (status, at));
    }

    fn is_alive(&self, status: &WorkerStatus, seen: Instant, now: Instant) -> bool {
        status.state != WorkerStatus::STATE_STOPPING && now.saturating_duration_since(seen) <= self.timeout
    }

    /// The live workers' newest statuses, by name.
    pub fn alive(&self, now: Instant) -> Vec<&WorkerStatus> {
        self.workers.values().filter(|(s, seen)| self.is_alive(s, *seen, now)).map(|(s, _)| s).collect()
    }

    /// Capacity of each live worker for the ledger: its own capacity less the cases it says it
    /// runs for someone else (`ours(worker, case)` is false: not this coordinator's running
    /// attempt there). Without that, a coordinator restarted while a worker still ran a goal of
    /// its predecessor sent it goals it had to refuse, and each refusal used up an attempt: the
    /// case failed after three refusals in 0.6 s (found by the coordinator-restart fault test).
    /// A heartbeat that still lists a case of ours that just ended costs one heartbeat period.
    pub fn slots(&self, now: Instant, ours: impl Fn(&str, &str) -> bool) -> Vec<WorkerSlot> {
        self.alive(now)
            .into_iter()
            .map(|s| {
                let foreign = s.active_cases.iter().filter(|case| !ours(&s.worker, case)).count();
                WorkerSlot { name: s.worker.clone(), capacity: (s.capacity.max(1) as usize).saturating_sub(foreign) }
            })
            .collect()
    }

    pub fn status(&self, worker: &str) -> Option<&WorkerStatus> {
        self.workers.get(worker).map(|(s, _)| s)
    }

    /// How many workers were ever heard.
    pub fn ever_seen(&self) -> usize {
        self.workers.len()
    }

    /// Workers alive at the previous call and not now, with the reason; each reported once
    /// (a worker heard again later is alive again, and can be lost again).
    pub fn newly_lost(&mut self, now: Instant) -> Vec<(String, String)> {
        let alive: BTreeSet<String> = self.alive(now).into_iter().map(|s| s.worker.clone()).collect();
        let lost = self
            .alive_before
            .difference(&alive)
            .map(|name| {
                let reason = match self.workers.get(name) {
                    Some((s, _)) if s.state == WorkerStatus::STATE_STOPPING => "it is stopping".to_string(),
                    Some((_, seen)) => format!(
                        "no heartbeat for {:.1} s (timeout {:.1} s)",
                        now.saturating_duration_since(*seen).as_secs_f64(),
                        self.timeout.as_secs_f64()
                    ),
                    None => "unknown".to_string(),
                };
                (name.clone(), reason)
            })
            .collect();
        self.alive_before = alive;
        lost
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(name: &str, state: u8) -> WorkerStatus {
        WorkerStatus {
            worker: name.into(),
            action: format!("/{name}/process_case"),
            capacity: 2,
            state,
            ..Default::default()
        }
    }

    #[test]
    fn a_silent_worker_is_lost_once_and_alive_again_when_heard() {
        let t0 = Instant::now();
        let s = Duration::from_secs(1);
        let mut d = Directory::new(5 * s);
        d.heard(status("a", WorkerStatus::STATE_READY), t0);
        d.heard(status("b", WorkerStatus::STATE_BUSY), t0);
        assert!(d.newly_lost(t0 + s).is_empty());
        assert_eq!(d.slots(t0 + s, |_, _| true).len(), 2);
        d.heard(status("b", WorkerStatus::STATE_READY), t0 + 4 * s);
        // a was last heard at t0: at t0 + 6 s it is over the 5 s timeout, b is not.
        let lost = d.newly_lost(t0 + 6 * s);
        assert_eq!(lost.len(), 1);
        assert_eq!(lost[0].0, "a");
        assert!(lost[0].1.contains("6.0 s"), "{}", lost[0].1);
        assert!(d.newly_lost(t0 + 7 * s).is_empty(), "reported once");
        d.heard(status("a", WorkerStatus::STATE_READY), t0 + 8 * s);
        assert_eq!(d.alive(t0 + 8 * s).len(), 2);
        assert!(d.newly_lost(t0 + 8 * s).is_empty());
    }

    #[test]
    fn cases_a_worker_runs_for_another_coordinator_take_its_room() {
        let t0 = Instant::now();
        let mut d = Directory::new(Duration::from_secs(5));
        let mut busy = status("a", WorkerStatus::STATE_READY);
        busy.active_cases = vec!["c1".into(), "c2".into()];
        d.heard(busy, t0);
        let capacity = |ours: &dyn Fn(&str, &str) -> bool| d.slots(t0, ours)[0].capacity;
        // Both ours: the ledger counts them itself; one ours: one slot left for others; none: full.
        assert_eq!(capacity(&|w, _| w == "a"), 2);
        assert_eq!(capacity(&|_, c| c == "c1"), 1);
        assert_eq!(capacity(&|_, _| false), 0);
    }

    #[test]
    fn a_stopping_worker_is_lost_at_once() {
        let t0 = Instant::now();
        let mut d = Directory::new(Duration::from_secs(5));
        d.heard(status("a", WorkerStatus::STATE_READY), t0);
        assert!(d.newly_lost(t0).is_empty());
        d.heard(status("a", WorkerStatus::STATE_STOPPING), t0);
        assert_eq!(d.newly_lost(t0), vec![("a".to_string(), "it is stopping".to_string())]);
        assert_eq!(d.ever_seen(), 1);
    }
}
