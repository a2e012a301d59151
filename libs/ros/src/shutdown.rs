//! The shutdown signal: set once by SIGINT/SIGTERM (or by the node itself), awaited by any task.

use std::sync::Arc;
use std::time::Duration;

use tokio::sync::watch;

use crate::error::RosError;

/// A flag that goes from unset to set once and wakes every waiter.
#[derive(Clone, Debug)]
pub struct Shutdown {
    flag: Arc<watch::Sender<bool>>,
}

impl Default for Shutdown {
    fn default() -> Self {
        Shutdown::new()
    }
}

impl Shutdown {
    pub fn new() -> Shutdown {
        Shutdown { flag: Arc::new(watch::channel(false).0) }
    }

    /// Sets the signal (idempotent).
    pub fn set(&self) {
        self.flag.send_replace(true);
    }

    pub fn is_set(&self) -> bool {
        *self.flag.borrow()
    }

    /// Resolves once the signal is set (at once if it already is). A node's main loop awaits this next to its
    /// work; everything else waits with [`Shutdown::wait_timeout`].
    pub async fn wait(&self) {
        let mut rx = self.flag.subscribe();
        // The sender lives in `self`, so the channel cannot close while we wait.
        let _ = rx.wait_for(|set| *set).await;
    }

    /// Waits at most `limit`; true when the signal is set.
    pub async fn wait_timeout(&self, limit: Duration) -> bool {
        tokio::time::timeout(limit, self.wait()).await.is_ok()
    }

    /// Sets the signal on the first SIGINT or SIGTERM (in a spawned task).
    pub(crate) fn install_signal_handlers(&self) -> Result<(), RosError> {
        use tokio::signal::unix::{signal, SignalKind};
        let fail = |signal: &'static str| move |e: std::io::Error| RosError::Signal { signal, message: e.to_string() };
        let mut term = signal(SignalKind::terminate()).map_err(fail("SIGTERM"))?;
        let mut int = signal(SignalKind::interrupt()).map_err(fail("SIGINT"))?;
        let me = self.clone();
        tokio::spawn(async move {
            tokio::select! {
                _ = term.recv() => {}
                _ = int.recv() => {}
            }
            me.set();
        });
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn waiters_wake_when_set() {
        let s = Shutdown::new();
        assert!(!s.is_set());
        assert!(!s.wait_timeout(Duration::from_millis(20)).await);
        let waiter = tokio::spawn({
            let s = s.clone();
            async move { s.wait_timeout(Duration::from_secs(5)).await }
        });
        tokio::time::sleep(Duration::from_millis(10)).await;
        s.set();
        assert!(waiter.await.unwrap());
        assert!(s.is_set());
        assert!(s.wait_timeout(Duration::from_millis(1)).await);
    }
}
