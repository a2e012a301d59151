//! The skeleton every node shares: its `main`, forwarding subscriptions into one inbox,
//! the per-run collection of inputs, publishing progress, and running a pipeline step off
//! the async threads.

use std::collections::HashMap;
use std::future::Future;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use tokio::sync::mpsc::{unbounded_channel, UnboundedSender};
use vt_launch::{NodeArgs, NodeKind};
use vt_msgs::{Progress, RosMessage};
use vt_ros::transfer::LargeSubscription;
use vt_ros::{Logger, NodeRuntime, Shutdown, TopicPublisher, TopicSpec, TopicSubscription};

/// How long a receive waits before it looks at the shutdown signal again.
const POLL: Duration = Duration::from_secs(1);

/// A node's `main`: parses its `--ros-args` command line, starts the runtime, runs `body`
/// until it returns (normally after the shutdown signal). Exit status: 0 on a clean stop,
/// 1 when `body` failed, 2 for a bad command line or a runtime that could not start.
pub fn node_main<F, Fut>(kind: NodeKind, body: F) -> ExitCode
where
    F: FnOnce(NodeRuntime) -> Fut,
    Fut: Future<Output = anyhow::Result<()>>,
{
    let name = kind.name();
    let args = match NodeArgs::parse(kind, std::env::args().skip(1)) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{name}: {e}");
            return ExitCode::from(2);
        }
    };
    let runtime = match tokio::runtime::Builder::new_multi_thread().enable_all().build() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("{name}: cannot start the async runtime: {e}");
            return ExitCode::from(2);
        }
    };
    runtime.block_on(async move {
        let node = match NodeRuntime::start(name, args).await {
            Ok(n) => n,
            Err(e) => {
                eprintln!("{name}: {e}");
                return ExitCode::from(2);
            }
        };
        let logger = node.logger().clone();
        match body(node).await {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                logger.error(&format!("{e:#}"));
                ExitCode::from(1)
            }
        }
    })
}

/// Forwards every message of a small topic into `inbox` (as `wrap(message)`) until shutdown.
pub fn forward<T, I>(
    sub: TopicSubscription<T>,
    inbox: UnboundedSender<I>,
    wrap: fn(T) -> I,
    stop: Shutdown,
    log: Logger,
) where
    T: RosMessage + Send + Sync + 'static,
    I: Send + 'static,
{
    tokio::spawn(async move {
        while !stop.is_set() {
            match sub.next(POLL).await {
                Ok((message, _)) => {
                    if inbox.send(wrap(message)).is_err() {
                        break;
                    }
                }
                Err(vt_ros::RosError::ReceiveTimeout { .. }) => {}
                Err(e) => {
                    log.warn(&format!("{}: {e}", sub.topic()));
                    tokio::time::sleep(POLL).await;
                }
            }
        }
    });
}

/// [`forward`] for a large (chunked) topic.
pub fn forward_large<T, I>(
    sub: LargeSubscription<T>,
    inbox: UnboundedSender<I>,
    wrap: fn(T) -> I,
    stop: Shutdown,
    log: Logger,
) where
    T: RosMessage + Send + 'static,
    I: Send + 'static,
{
    tokio::spawn(async move {
        let mut sub = sub;
        while !stop.is_set() {
            match sub.next(POLL).await {
                Ok((message, _)) => {
                    if inbox.send(wrap(message)).is_err() {
                        break;
                    }
                }
                Err(vt_ros::RosError::ReceiveTimeout { .. }) => {}
                Err(e) => log.warn(&format!("{}: {e}", sub.topic())),
            }
        }
    });
}

/// The messages of each run gathered so far (`S` holds a node's inputs). Runs that never
/// complete (their worker's other nodes died) are dropped after `keep`.
pub struct Runs<S> {
    runs: HashMap<String, (S, Instant)>,
    keep: Duration,
}

impl<S: Default> Runs<S> {
    pub fn new(keep: Duration) -> Self {
        Runs { runs: HashMap::new(), keep }
    }

    /// The inputs of `run_id` so far (created empty).
    pub fn entry(&mut self, run_id: &str) -> &mut S {
        self.runs.retain(|_, (_, seen)| seen.elapsed() < self.keep);
        let slot = self.runs.entry(run_id.to_string()).or_insert_with(|| (S::default(), Instant::now()));
        slot.1 = Instant::now();
        &mut slot.0
    }

    /// Takes the inputs of `run_id` when `ready` says they are complete.
    pub fn take_if(&mut self, run_id: &str, ready: impl Fn(&S) -> bool) -> Option<S> {
        if self.runs.get(run_id).is_some_and(|(s, _)| ready(s)) {
            self.runs.remove(run_id).map(|(s, _)| s)
        } else {
            None
        }
    }
}

/// A publisher task for progress: the returned sender takes Progress messages from any
/// thread (the steps' observers) and they go out in order.
pub fn progress_sender(publisher: TopicPublisher<Progress>, log: Logger) -> UnboundedSender<Progress> {
    let (tx, mut rx) = unbounded_channel::<Progress>();
    tokio::spawn(async move {
        while let Some(p) = rx.recv().await {
            if let Err(e) = publisher.publish(p).await {
                log.debug(&format!("progress not sent: {e}"));
            }
        }
    });
    tx
}

/// How many readers a large topic's publisher waits for: its consumers in the worker's
/// graph (watchers such as the recorder and the inspect node are welcome but not waited for).
pub fn min_readers(spec: &TopicSpec) -> usize {
    spec.consumers.iter().filter(|k| !matches!(k, NodeKind::Record | NodeKind::Inspect | NodeKind::Coordinator)).count()
}

/// How long a node keeps the inputs of a run that does not complete.
pub const KEEP_RUNS: Duration = Duration::from_secs(3600);

/// The next input, or `None` once the shutdown signal is set (or every sender is gone).
pub async fn next_input<I>(inbox: &mut tokio::sync::mpsc::UnboundedReceiver<I>, stop: &Shutdown) -> Option<I> {
    tokio::select! {
        _ = stop.wait() => None,
        input = inbox.recv() => input,
    }
}
