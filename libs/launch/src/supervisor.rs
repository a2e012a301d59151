//! The supervisor: runs a launch file's nodes as child processes, restarts them by policy, forwards the
//! launcher's SIGINT/SIGTERM, and stops the graph (SIGTERM, `stop_timeout_s`, SIGKILL, reap) when a
//! `stops_graph` node ends, when every node has ended, or when asked.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::error::LaunchError;
use crate::file::{LaunchFile, LaunchNode, RestartPolicy};
use crate::output::{OutputSink, StdioSink, Stream};
use crate::process::{become_subreaper, spawn, NodeExit, Running};
use crate::signals::{self, signal_name};

/// The directory of the node binaries, when set (else the directory of the running executable).
pub const NODE_DIR_ENV: &str = "VALVETRACK_NODE_DIR";

const POLL: Duration = Duration::from_millis(10);
/// How long a SIGKILLed process may take to disappear before it is reported as not reaped.
const REAP_TIMEOUT: Duration = Duration::from_secs(10);

/// How to run a graph.
#[derive(Clone)]
pub struct GraphOptions {
    /// Added to every node's environment after ROS_DOMAIN_ID and ROS_LOCALHOST_ONLY (so it can override them).
    pub extra_env: Vec<(String, String)>,
    /// Receives the prefixed output lines.
    pub sink: Arc<dyn OutputSink>,
    /// Where the node binaries are; `None`: `VALVETRACK_NODE_DIR`, else beside the current executable.
    pub node_dir: Option<PathBuf>,
    /// Catch SIGINT/SIGTERM in this process, forward them to the nodes and stop the graph (for the CLI).
    pub handle_signals: bool,
}

impl Default for GraphOptions {
    fn default() -> GraphOptions {
        GraphOptions { extra_env: Vec::new(), sink: Arc::new(StdioSink), node_dir: None, handle_signals: false }
    }
}

/// How one node ended.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeOutcome {
    pub name: String,
    pub binary: String,
    /// The last run's end.
    pub exit: NodeExit,
    pub restarts: u32,
    /// The last run ended after the supervisor had asked it to stop.
    pub stopped_by_us: bool,
    /// Exited non-zero or by a signal other than our stop, with no restart left.
    pub failed: bool,
}

impl NodeOutcome {
    /// `vt-fesim, exit code 3 after 2 restarts`, for messages.
    pub fn describe(&self) -> String {
        let restarts = match self.restarts {
            0 => String::new(),
            1 => " after 1 restart".to_string(),
            n => format!(" after {n} restarts"),
        };
        format!("{}, {}{restarts}", self.binary, self.exit)
    }
}

/// Why the graph ended.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// This `stops_graph` node ended.
    NodeEnded(String),
    /// Every node had ended.
    AllEnded,
    /// `Graph::stop` was called.
    Requested,
    /// The launcher received this signal.
    Signal(i32),
}

/// The end of a graph.
#[derive(Clone, Debug, PartialEq)]
pub struct GraphOutcome {
    pub graph: String,
    pub domain_id: u32,
    pub reason: StopReason,
    /// In launch-file order.
    pub nodes: Vec<NodeOutcome>,
}

impl GraphOutcome {
    /// No node failed.
    pub fn success(&self) -> bool {
        self.nodes.iter().all(|n| !n.failed)
    }

    pub fn failures(&self) -> impl Iterator<Item = &NodeOutcome> {
        self.nodes.iter().filter(|n| n.failed)
    }

    pub fn node(&self, name: &str) -> Option<&NodeOutcome> {
        self.nodes.iter().find(|n| n.name == name)
    }
}

/// A running graph. Dropping it stops the graph and waits for it.
pub struct Graph {
    domain_id: u32,
    stop_requested: Arc<AtomicBool>,
    pids: Arc<Mutex<Vec<(String, u32)>>>,
    thread: Option<JoinHandle<GraphOutcome>>,
}

impl Graph {
    /// Checks that every binary exists, starts every node, and returns while they run.
    pub fn start(file: &LaunchFile, options: GraphOptions) -> Result<Graph, LaunchError> {
        if file.security.is_some() {
            return Err(LaunchError::SecurityUnavailable { file: file.name.clone() });
        }
        let dir = node_dir(options.node_dir.as_deref())?;
        let mut slots = Vec::with_capacity(file.nodes.len());
        for node in &file.nodes {
            let binary = dir.join(node.args.kind().binary());
            if !binary.is_file() {
                return Err(LaunchError::MissingBinary {
                    node: node.name().to_string(),
                    binary: node.args.kind().binary().to_string(),
                    looked_in: dir,
                });
            }
            slots.push(Slot::new(node.clone(), binary));
        }
        become_subreaper()?;
        let domain_id = file.resolve_domain_id()?;
        if options.handle_signals {
            // Released by the supervisor thread when the graph has stopped.
            signals::install()?;
        }
        let mut env = vec![
            ("ROS_DOMAIN_ID".to_string(), domain_id.to_string()),
            ("ROS_LOCALHOST_ONLY".to_string(), if file.localhost_only { "1" } else { "0" }.to_string()),
        ];
        env.extend(options.extra_env.iter().cloned());
        let stop_requested = Arc::new(AtomicBool::new(false));
        let pids = Arc::new(Mutex::new(Vec::new()));
        let mut supervisor = Supervisor {
            graph: file.name.clone(),
            domain_id,
            stop_timeout: Duration::from_secs_f64(file.stop_timeout_s),
            env,
            sink: options.sink.clone(),
            handle_signals: options.handle_signals,
            stop_requested: stop_requested.clone(),
            pids: pids.clone(),
            slots,
        };
        // Every node is started from the supervisor thread: PR_SET_PDEATHSIG follows the thread that forked.
        let (started_tx, started_rx) = mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("vt-launch-supervisor".to_string())
            .spawn(move || {
                let started = supervisor.start_all();
                let failed = started.is_err();
                let _ = started_tx.send(started);
                supervisor.run(failed)
            })
            .map_err(|source| {
                if options.handle_signals {
                    signals::release();
                }
                LaunchError::System { what: "start the supervisor thread".to_string(), source }
            })?;
        let graph = Graph { domain_id, stop_requested, pids, thread: Some(thread) };
        match started_rx.recv() {
            Ok(Ok(())) => Ok(graph),
            Ok(Err(e)) => Err(e),
            Err(_) => Err(LaunchError::System {
                what: "start the graph".to_string(),
                source: std::io::Error::other("the supervisor thread ended early"),
            }),
        }
    }

    pub fn domain_id(&self) -> u32 {
        self.domain_id
    }

    /// (node name, pid) of every process started so far, restarts included.
    pub fn started_pids(&self) -> Vec<(String, u32)> {
        self.pids.lock().map(|p| p.clone()).unwrap_or_default()
    }

    /// Asks the graph to stop (SIGTERM, wait, SIGKILL); returns at once. `wait` gives the outcome.
    pub fn stop(&self) {
        self.stop_requested.store(true, Ordering::SeqCst);
    }

    /// Waits for the graph to end.
    pub fn wait(mut self) -> GraphOutcome {
        self.join()
    }

    fn join(&mut self) -> GraphOutcome {
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(outcome)) => outcome,
            Some(Err(panic)) => std::panic::resume_unwind(panic),
            None => unreachable!("a graph is joined once: by wait, or by drop when wait was not called"),
        }
    }
}

impl Drop for Graph {
    fn drop(&mut self) {
        if self.thread.is_some() {
            self.stop();
            let _ = self.join();
        }
    }
}

fn node_dir(explicit: Option<&Path>) -> Result<PathBuf, LaunchError> {
    if let Some(dir) = explicit {
        return Ok(dir.to_path_buf());
    }
    if let Some(dir) = std::env::var_os(NODE_DIR_ENV).filter(|d| !d.is_empty()) {
        return Ok(PathBuf::from(dir));
    }
    let exe = std::env::current_exe()
        .map_err(|source| LaunchError::System { what: "find the current executable".to_string(), source })?;
    Ok(exe.parent().map(Path::to_path_buf).unwrap_or_default())
}

/// One node across its restarts.
struct Slot {
    node: LaunchNode,
    binary: PathBuf,
    running: Option<Running>,
    restart_at: Option<Instant>,
    restarts: u32,
    last_exit: Option<NodeExit>,
    stopped_by_us: bool,
    failed: bool,
    done: bool,
}

impl Slot {
    fn new(node: LaunchNode, binary: PathBuf) -> Slot {
        Slot {
            node,
            binary,
            running: None,
            restart_at: None,
            restarts: 0,
            last_exit: None,
            stopped_by_us: false,
            failed: false,
            done: false,
        }
    }

    fn outcome(&self) -> NodeOutcome {
        NodeOutcome {
            name: self.node.name().to_string(),
            binary: self.node.args.kind().binary().to_string(),
            exit: self.last_exit.unwrap_or(NodeExit::NotReaped),
            restarts: self.restarts,
            stopped_by_us: self.stopped_by_us,
            failed: self.failed,
        }
    }

    /// Whether this end calls for a restart under the node's policy.
    fn wants_restart(&self, exit: NodeExit) -> bool {
        let restart = &self.node.restart;
        let by_policy = match restart.policy {
            RestartPolicy::Never => false,
            RestartPolicy::OnFailure => !exit.is_clean(),
            RestartPolicy::Always => true,
        };
        by_policy && self.restarts < restart.max_restarts
    }
}

struct Supervisor {
    graph: String,
    domain_id: u32,
    stop_timeout: Duration,
    env: Vec<(String, String)>,
    sink: Arc<dyn OutputSink>,
    handle_signals: bool,
    stop_requested: Arc<AtomicBool>,
    pids: Arc<Mutex<Vec<(String, u32)>>>,
    slots: Vec<Slot>,
}

impl Supervisor {
    fn log(&self, message: &str) {
        self.sink.line(Stream::Stderr, &format!("[launch] {message}"));
    }

    fn start_all(&mut self) -> Result<(), LaunchError> {
        self.log(&format!("graph `{}` on ROS domain {}: {} nodes", self.graph, self.domain_id, self.slots.len()));
        for index in 0..self.slots.len() {
            self.start_node(index)?;
        }
        Ok(())
    }

    fn start_node(&mut self, index: usize) -> Result<(), LaunchError> {
        let slot = &self.slots[index];
        let running = spawn(slot.node.name(), &slot.binary, &slot.node.args.to_command_line(), &self.env, &self.sink)?;
        if let Ok(mut pids) = self.pids.lock() {
            pids.push((slot.node.name().to_string(), running.pid()));
        }
        self.slots[index].running = Some(running);
        Ok(())
    }

    /// Supervises until the graph ends; `start_failed`: stop at once (what did start is stopped and reaped).
    fn run(mut self, start_failed: bool) -> GraphOutcome {
        let reason = if start_failed { StopReason::Requested } else { self.supervise() };
        let first_signal = match reason {
            StopReason::Signal(signal) => signal,
            _ => libc::SIGTERM,
        };
        self.stop_all(first_signal);
        if self.handle_signals {
            signals::release();
        }
        match &reason {
            _ if start_failed => self.log("a node could not start: graph stopped"),
            StopReason::Signal(signal) => self.log(&format!("graph stopped on {}", signal_name(*signal))),
            StopReason::NodeEnded(name) => self.log(&format!("graph stopped: node `{name}` ended")),
            StopReason::AllEnded => self.log("graph ended: every node has ended"),
            StopReason::Requested => self.log("graph stopped on request"),
        }
        GraphOutcome {
            graph: self.graph.clone(),
            domain_id: self.domain_id,
            reason,
            nodes: self.slots.iter().map(Slot::outcome).collect(),
        }
    }

    fn pending_stop(&self) -> Option<StopReason> {
        if self.handle_signals {
            if let Some(signal) = signals::take_pending() {
                return Some(StopReason::Signal(signal));
            }
        }
        self.stop_requested.load(Ordering::SeqCst).then_some(StopReason::Requested)
    }

    fn supervise(&mut self) -> StopReason {
        loop {
            if let Some(reason) = self.pending_stop() {
                return reason;
            }
            for index in 0..self.slots.len() {
                if let Some(reason) = self.poll_node(index) {
                    return reason;
                }
            }
            if self.slots.iter().all(|s| s.done) {
                return StopReason::AllEnded;
            }
            std::thread::sleep(POLL);
        }
    }

    /// Notices an exit (restart or end) and performs a due restart; a `stops_graph` node's end stops the graph.
    fn poll_node(&mut self, index: usize) -> Option<StopReason> {
        let slot = &mut self.slots[index];
        if slot.running.as_ref().is_some_and(Running::has_exited) {
            let exit = slot.running.take().map_or(NodeExit::NotReaped, Running::reap);
            slot.last_exit = Some(exit);
            let name = slot.node.name().to_string();
            if slot.wants_restart(exit) {
                let delay = slot.node.restart.delay_s;
                slot.restart_at = Some(Instant::now() + Duration::from_secs_f64(delay));
                let (n, max) = (slot.restarts + 1, slot.node.restart.max_restarts);
                self.log(&format!("node `{name}` ended ({exit}); restart {n} of {max} in {delay} s"));
            } else {
                slot.done = true;
                slot.failed = !exit.is_clean();
                let stops_graph = slot.node.stops_graph;
                self.log(&format!("node `{name}` ended ({exit})"));
                if stops_graph {
                    return Some(StopReason::NodeEnded(name));
                }
            }
        }
        let slot = &mut self.slots[index];
        if slot.restart_at.is_some_and(|at| Instant::now() >= at) {
            slot.restart_at = None;
            slot.restarts += 1;
            let (name, n) = (slot.node.name().to_string(), slot.restarts);
            match self.start_node(index) {
                Ok(()) => self.log(&format!("node `{name}` restarted (restart {n})")),
                Err(e) => self.log(&format!("{e}")),
            }
            if self.slots[index].running.is_none() {
                let slot = &mut self.slots[index];
                slot.done = true;
                slot.failed = true;
                if slot.node.stops_graph {
                    return Some(StopReason::NodeEnded(slot.node.name().to_string()));
                }
            }
        }
        None
    }

    /// Sends `first_signal` to every running node, waits up to `stop_timeout`, SIGKILLs what remains and reaps
    /// everything. A second SIGINT/SIGTERM to the launcher skips the wait.
    fn stop_all(&mut self, first_signal: i32) {
        for slot in &mut self.slots {
            slot.restart_at = None;
            slot.done = true;
            if let Some(running) = &slot.running {
                running.signal_group(first_signal);
                slot.stopped_by_us = true;
            }
        }
        let deadline = Instant::now() + self.stop_timeout;
        while self.slots.iter().any(|s| s.running.is_some()) && Instant::now() < deadline {
            if self.handle_signals && signals::take_pending().is_some() {
                self.log("second signal: killing the remaining nodes");
                break;
            }
            for slot in &mut self.slots {
                if slot.running.as_ref().is_some_and(Running::has_exited) {
                    slot.last_exit = slot.running.take().map(Running::reap);
                }
            }
            std::thread::sleep(POLL);
        }
        for index in 0..self.slots.len() {
            if let Some(running) = self.slots[index].running.take() {
                let name = self.slots[index].node.name().to_string();
                self.log(&format!("node `{name}` still running after {:?}: SIGKILL", self.stop_timeout));
                let exit = running.kill_and_reap(REAP_TIMEOUT);
                self.slots[index].last_exit = Some(exit);
                if exit == NodeExit::NotReaped {
                    self.log(&format!("node `{name}` did not end {REAP_TIMEOUT:?} after SIGKILL"));
                    self.slots[index].failed = true;
                }
            }
        }
    }
}
