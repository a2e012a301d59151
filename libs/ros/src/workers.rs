//! Worker heartbeats on /valvetrack/workers and the coordinator's directory of live workers.
//!
//! The bookkeeping ([`WorkerTable`]) is pure and takes the time as an argument, so it is tested with a fake
//! clock; [`WorkerDirectory`] feeds it from DDS with the real one.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant, SystemTime};

use tokio::task::JoinHandle;
use vt_msgs::{Time, WorkerStatus};

use crate::error::RosError;
use crate::runtime::NodeRuntime;
use crate::shutdown::Shutdown;
use crate::topics::WORKERS;

/// When each worker was last heard of, and what it said.
#[derive(Debug, Default)]
pub struct WorkerTable {
    entries: BTreeMap<String, (WorkerStatus, Instant)>,
}

impl WorkerTable {
    pub fn new() -> WorkerTable {
        WorkerTable::default()
    }

    /// Records a heartbeat received at `now` (one without a worker name is ignored).
    pub fn observe(&mut self, status: WorkerStatus, now: Instant) {
        if !status.worker.is_empty() {
            self.entries.insert(status.worker.clone(), (status, now));
        }
    }

    /// Workers heard within `within` before `now` that are not stopping, by name.
    pub fn alive(&self, within: Duration, now: Instant) -> Vec<WorkerStatus> {
        self.entries
            .values()
            .filter(|(status, seen)| {
                status.state != WorkerStatus::STATE_STOPPING && now.saturating_duration_since(*seen) <= within
            })
            .map(|(status, _)| status.clone())
            .collect()
    }

    /// Workers known but not alive (silent for longer than `within`, or stopping), by name.
    pub fn gone(&self, within: Duration, now: Instant) -> Vec<String> {
        let alive: Vec<String> = self.alive(within, now).into_iter().map(|s| s.worker).collect();
        self.entries.keys().filter(|name| !alive.contains(name)).cloned().collect()
    }

    pub fn last_seen(&self, worker: &str) -> Option<Instant> {
        self.entries.get(worker).map(|(_, seen)| *seen)
    }

    pub fn forget(&mut self, worker: &str) {
        self.entries.remove(worker);
    }
}

/// The time now as a ROS stamp.
pub fn stamp_now() -> Time {
    Time::from_nanos(SystemTime::now().duration_since(SystemTime::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64))
}

/// A running heartbeat; dropping it stops it without a goodbye, [`Heartbeat::stop`] says STATE_STOPPING first.
pub struct Heartbeat {
    stop: Shutdown,
    task: Option<JoinHandle<()>>,
}

impl Heartbeat {
    /// Publishes a last status with STATE_STOPPING and ends (within 2 s).
    pub async fn stop(mut self) {
        self.stop.set();
        if let Some(task) = self.task.take() {
            let _ = tokio::time::timeout(Duration::from_secs(2), task).await;
        }
    }
}

impl Drop for Heartbeat {
    fn drop(&mut self) {
        if let Some(task) = self.task.take() {
            task.abort();
        }
    }
}

/// Live workers as the coordinator sees them.
pub struct WorkerDirectory {
    table: Arc<Mutex<WorkerTable>>,
    task: JoinHandle<()>,
}

impl Drop for WorkerDirectory {
    fn drop(&mut self) {
        self.task.abort();
    }
}

fn locked(table: &Mutex<WorkerTable>) -> MutexGuard<'_, WorkerTable> {
    // The table stays consistent even if a holder panicked (every update is a single insert).
    table.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

impl WorkerDirectory {
    /// Workers heard within `within`, not stopping.
    pub fn alive(&self, within: Duration) -> Vec<WorkerStatus> {
        locked(&self.table).alive(within, Instant::now())
    }

    /// Workers known but silent for longer than `within` (or stopping).
    pub fn gone(&self, within: Duration) -> Vec<String> {
        locked(&self.table).gone(within, Instant::now())
    }

    pub fn forget(&self, worker: &str) {
        locked(&self.table).forget(worker)
    }

    /// Waits up to `limit` until at least `count` workers are alive.
    pub async fn wait_for(&self, count: usize, within: Duration, limit: Duration) -> Option<Vec<WorkerStatus>> {
        let deadline = Instant::now() + limit;
        loop {
            let alive = self.alive(within);
            if alive.len() >= count {
                return Some(alive);
            }
            if Instant::now() >= deadline {
                return None;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }
}

impl NodeRuntime {
    /// Publishes `status_fn()` on /valvetrack/workers every `period` (stamped now) until the node's shutdown
    /// signal or [`Heartbeat::stop`]; then once more with STATE_STOPPING so the coordinator stops at once.
    pub fn heartbeat<F>(&mut self, mut status_fn: F, period: Duration) -> Result<Heartbeat, RosError>
    where
        F: FnMut() -> WorkerStatus + Send + 'static,
    {
        let publisher = self.publisher::<WorkerStatus>(&WORKERS)?;
        let logger = self.logger().clone();
        let node_shutdown = self.shutdown().clone();
        let stop = Shutdown::new();
        let own_stop = stop.clone();
        let task = tokio::spawn(async move {
            loop {
                let mut status = status_fn();
                status.header.stamp = stamp_now();
                if let Err(e) = publisher.publish(status).await {
                    logger.warn(&format!("heartbeat not sent: {e}"));
                }
                tokio::select! {
                    _ = tokio::time::sleep(period) => {}
                    _ = node_shutdown.wait() => break,
                    _ = own_stop.wait() => break,
                }
            }
            let mut last = status_fn();
            last.header.stamp = stamp_now();
            last.state = WorkerStatus::STATE_STOPPING;
            if let Err(e) = publisher.publish(last).await {
                logger.warn(&format!("last heartbeat not sent: {e}"));
            }
        });
        Ok(Heartbeat { stop, task: Some(task) })
    }

    /// Subscribes to /valvetrack/workers and keeps the table of workers up to date in the background.
    pub fn worker_directory(&mut self) -> Result<WorkerDirectory, RosError> {
        let subscription = self.subscription_with_depth::<WorkerStatus>(&WORKERS, Some(64))?;
        let logger = self.logger().clone();
        let table = Arc::new(Mutex::new(WorkerTable::new()));
        let shared = table.clone();
        let task = tokio::spawn(async move {
            loop {
                match subscription.next(Duration::from_secs(3600)).await {
                    Ok((status, _)) => locked(&shared).observe(status, Instant::now()),
                    Err(RosError::ReceiveTimeout { .. }) => {}
                    Err(e) => {
                        logger.error(&e.to_string());
                        tokio::time::sleep(Duration::from_millis(50)).await;
                    }
                }
            }
        });
        Ok(WorkerDirectory { table, task })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn status(worker: &str, state: u8) -> WorkerStatus {
        WorkerStatus { worker: worker.into(), capacity: 1, state, ..Default::default() }
    }

    #[test]
    fn workers_are_alive_while_heard_within_the_window() {
        let t0 = Instant::now();
        let s = Duration::from_secs;
        let mut table = WorkerTable::new();
        table.observe(status("w1", WorkerStatus::STATE_READY), t0);
        table.observe(status("w2", WorkerStatus::STATE_BUSY), t0 + s(2));
        table.observe(status("", WorkerStatus::STATE_READY), t0 + s(2));
        let names = |v: Vec<WorkerStatus>| v.into_iter().map(|w| w.worker).collect::<Vec<_>>();
        assert_eq!(names(table.alive(s(5), t0 + s(5))), ["w1", "w2"]);
        // w1 silent for 5.001 s: gone; w2 heard 3.001 s ago: alive.
        let later = t0 + s(5) + Duration::from_millis(1);
        assert_eq!(names(table.alive(s(5), later)), ["w2"]);
        assert_eq!(table.gone(s(5), later), ["w1"]);
        // A new heartbeat brings it back; a stopping worker is gone at once.
        table.observe(status("w1", WorkerStatus::STATE_READY), t0 + s(6));
        table.observe(status("w2", WorkerStatus::STATE_STOPPING), t0 + s(6));
        assert_eq!(names(table.alive(s(5), t0 + s(6))), ["w1"]);
        assert_eq!(table.gone(s(5), t0 + s(6)), ["w2"]);
        assert_eq!(table.last_seen("w1"), Some(t0 + s(6)));
        table.forget("w2");
        assert!(table.gone(s(5), t0 + s(6)).is_empty());
    }
}
