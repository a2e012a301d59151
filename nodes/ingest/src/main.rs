//! The ingest node, a worker's front door: it serves the worker's ProcessCase action,
//! announces the worker on /valvetrack/workers, and for each accepted case reads the case
//! and publishes its inputs (case/info, the frames and segmentations, an imported surface),
//! passes the graph's progress back as action feedback, and returns the run's report as the
//! action's result once case/report has it.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::process::ExitCode;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::sync::{mpsc, oneshot};
use vt_launch::NodeKind;
use vt_msgs::{
    CaseReport, Header, ProcessCaseFeedback, ProcessCaseGoal, ProcessCaseResult, Progress, Volume, WorkerStatus,
};
use vt_nodes::case_action::{CaseActionServer, RunningGoal};
use vt_nodes::{failure_report, forward, min_readers, node_main, shared, SharedLarge};
use vt_pipeline::PipelineParams;
use vt_ros::{topics, Logger, NodeRuntime, TopicPublisher, TopicSpec};

fn main() -> ExitCode {
    node_main(NodeKind::Ingest, run)
}

/// Where a run's progress and report go: the task that serves its goal.
#[derive(Default)]
struct Waiters {
    progress: HashMap<String, mpsc::UnboundedSender<Progress>>,
    reports: HashMap<String, oneshot::Sender<CaseReport>>,
}

type Shared<T> = Arc<Mutex<T>>;

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// Everything a case task needs.
struct Worker {
    node: String,
    log: Logger,
    server: CaseActionServer,
    waiters: Shared<Waiters>,
    /// run id → case id of the cases being worked on.
    active: Shared<BTreeMap<String, String>>,
    infos: TopicPublisher<vt_msgs::CaseInfo>,
    surfaces: TopicPublisher<vt_msgs::TriangleMesh>,
    open: SharedLarge<Volume>,
    closed: SharedLarge<Volume>,
    open_segmentations: SharedLarge<Volume>,
    closed_segmentations: SharedLarge<Volume>,
}

enum Routed {
    Progress(Progress),
    Report(CaseReport),
}

async fn run(mut rt: NodeRuntime) -> anyhow::Result<()> {
    let (stop, log) = (rt.shutdown().clone(), rt.logger().clone());
    let capacity = rt.args().get_int("max_cases").max(1) as usize;
    let period = Duration::from_secs_f64(rt.args().get_f64("heartbeat_period_s").max(0.05));
    let name = match rt.args().get_str("worker_name") {
        "" => format!("{}-{}", host_name(), std::process::id()),
        n => n.to_string(),
    };
    let namespace = rt.namespace().to_string();
    let server = CaseActionServer::new(rt.ros_node(), &namespace)?;
    let worker = Arc::new(Worker {
        node: rt.full_name(),
        log: log.clone(),
        server: server.clone(),
        waiters: Arc::default(),
        active: Arc::default(),
        infos: rt.publisher(&topics::CASE_INFO)?,
        surfaces: rt.publisher(&topics::IMPORTED_SURFACE)?,
        open: shared(rt.large_publisher(&topics::OPEN_FRAME)?),
        closed: shared(rt.large_publisher(&topics::CLOSED_FRAME)?),
        open_segmentations: shared(rt.large_publisher(&topics::OPEN_SEGMENTATION)?),
        closed_segmentations: shared(rt.large_publisher(&topics::CLOSED_SEGMENTATION)?),
    });
    let (tx, mut routed) = mpsc::unbounded_channel();
    forward(rt.subscription(&topics::PROGRESS)?, tx.clone(), Routed::Progress, stop.clone(), log.clone());
    forward(rt.subscription(&topics::CASE_REPORT)?, tx, Routed::Report, stop.clone(), log.clone());
    let router = worker.clone();
    tokio::spawn(async move {
        while let Some(message) = routed.recv().await {
            route(&router.waiters, message);
        }
    });
    let heartbeats = rt.publisher::<WorkerStatus>(&topics::WORKERS)?;
    let status = {
        let (worker, name, action) = (worker.clone(), name.clone(), server.name().to_string());
        move |state: u8| WorkerStatus {
            header: Header { stamp: vt_nodes::now(), frame_id: String::new() },
            worker: name.clone(),
            action: action.clone(),
            host: host_name(),
            version: env!("CARGO_PKG_VERSION").into(),
            capacity: capacity as u32,
            active_cases: lock(&worker.active).values().cloned().collect(),
            state,
        }
    };
    let cancels = server.clone();
    tokio::spawn(async move {
        let e = cancels.serve_cancels().await;
        // Without cancel handling the worker still runs its cases; say why cancels stopped.
        eprintln!("cancel requests are no longer served: {e}");
    });
    log.info(&format!("worker {name} ready: action {}, {capacity} case(s) at a time", server.name()));
    let mut beat = tokio::time::interval(period);
    loop {
        let active = worker.active.clone();
        let accept = move |_: &ProcessCaseGoal| lock(&active).len() < capacity;
        tokio::select! {
            _ = stop.wait() => break,
            _ = beat.tick() => {
                let state = if lock(&worker.active).len() < capacity { WorkerStatus::STATE_READY } else { WorkerStatus::STATE_BUSY };
                if let Err(e) = heartbeats.publish(status(state)).await {
                    log.warn(&format!("heartbeat not sent: {e}"));
                }
            }
            goal = server.next_goal(accept) => match goal {
                Ok(goal) => {
                    lock(&worker.active).insert(goal.goal.run_id.clone(), goal.goal.case_id.clone());
                    tokio::spawn(serve(worker.clone(), goal));
                }
                Err(e) => log.warn(&format!("goal not taken: {e}")),
            }
        }
    }
    // Tell coordinators this worker takes no more cases; they re-assign what it was running.
    let _ = heartbeats.publish(status(WorkerStatus::STATE_STOPPING)).await;
    log.info("stopping");
    Ok(())
}

fn route(waiters: &Mutex<Waiters>, message: Routed) {
    let mut w = lock(waiters);
    match message {
        Routed::Progress(p) => {
            if let Some(tx) = w.progress.get(&p.header.run_id) {
                let _ = tx.send(p);
            }
        }
        Routed::Report(r) => {
            if let Some(tx) = w.reports.remove(&r.header.run_id) {
                let _ = tx.send(r);
            }
        }
    }
}

/// Serves one goal to the end: the result is sent whatever happens.
async fn serve(worker: Arc<Worker>, goal: RunningGoal) {
    let run_id = goal.goal.run_id.clone();
    let (progress_tx, mut progress) = mpsc::unbounded_channel();
    let (report_tx, report) = oneshot::channel();
    {
        let mut w = lock(&worker.waiters);
        w.progress.insert(run_id.clone(), progress_tx);
        w.reports.insert(run_id.clone(), report_tx);
    }
    let (case_goal, mut cancelled) = (goal.goal.clone(), goal.cancelled.clone());
    let outcome = {
        let work = process(&worker, &case_goal, report);
        let mut work = std::pin::pin!(work);
        loop {
            tokio::select! {
                r = &mut work => break r,
                Some(p) = progress.recv() => worker.server.feedback(&goal, ProcessCaseFeedback { progress: p }).await,
                Ok(()) = cancelled.changed() => break Err("cancelled by the client".to_string()),
            }
        }
    };
    {
        let mut w = lock(&worker.waiters);
        w.progress.remove(&run_id);
        w.reports.remove(&run_id);
    }
    lock(&worker.active).remove(&run_id);
    let result = match outcome {
        Ok(report) => {
            let ok = !report.report_json.is_empty();
            ProcessCaseResult { ok, error: report.errors.join("; "), report: summary(report) }
        }
        Err(error) => {
            worker.log.error(&format!("case {} run {run_id}: {error}", goal.goal.case_id));
            let report = failure_report(&goal.goal.case_id, &run_id, &worker.node, "worker", &error);
            ProcessCaseResult { ok: false, error: clip(&error), report: summary(report) }
        }
    };
    let case = goal.goal.case_id.clone();
    match worker.server.finish(goal, result).await {
        Ok(()) => worker.log.info(&format!("case {case} run {run_id}: result sent")),
        Err(e) => worker.log.error(&e.to_string()),
    }
}

/// The report as the action's result: the headline numbers, the errors and where the files
/// are, without report.json itself or the input hashes (those are in the files and the
/// recording). It crosses machines, and RustDDS 0.15.1 loses samples that need DDS
/// fragmentation on a 1500-byte MTU, so it must stay within one datagram (≈ 1.4 kB).
fn summary(mut report: CaseReport) -> CaseReport {
    report.report_json.clear();
    report.header.provenance.input_hashes.clear();
    report.errors = report.errors.iter().map(|e| clip(e)).collect();
    report
}

/// At most 160 characters of an error text (the whole text is in the report and the logs).
fn clip(text: &str) -> String {
    match text.char_indices().nth(160) {
        Some((i, _)) => format!("{}…", &text[..i]),
        None => text.to_string(),
    }
}

/// Reads the case, publishes its inputs, waits for the run's report.
async fn process(
    worker: &Worker,
    goal: &ProcessCaseGoal,
    report: oneshot::Receiver<CaseReport>,
) -> Result<CaseReport, String> {
    let inputs = read_case(goal, &worker.node).await?;
    worker.log.info(&format!("case {} run {}: inputs read, publishing", goal.case_id, goal.run_id));
    let fail = |e: vt_ros::RosError| e.to_string();
    worker.infos.publish(inputs.info.clone()).await.map_err(fail)?;
    if let Some(surface) = &inputs.imported_surface {
        worker.surfaces.publish(surface.clone()).await.map_err(fail)?;
    }
    publish(&worker.open, &topics::OPEN_FRAME, &inputs.open).await?;
    publish(&worker.closed, &topics::CLOSED_FRAME, &inputs.closed).await?;
    publish(&worker.open_segmentations, &topics::OPEN_SEGMENTATION, &inputs.open_segmentation).await?;
    if let Some(seg) = &inputs.closed_segmentation {
        publish(&worker.closed_segmentations, &topics::CLOSED_SEGMENTATION, seg).await?;
    }
    let report = report.await.map_err(|_| "the worker stopped before the case's report came".to_string())?;
    worker.log.info(&format!("case {} run {}: report received", goal.case_id, goal.run_id));
    Ok(report)
}

async fn publish(publisher: &SharedLarge<Volume>, spec: &TopicSpec, volume: &Volume) -> Result<(), String> {
    publisher.lock().await.publish(volume, min_readers(spec)).await.map(|_| ()).map_err(|e| e.to_string())
}

/// The case of a goal, read into its input messages (on a blocking thread).
async fn read_case(goal: &ProcessCaseGoal, node: &str) -> Result<vt_graph::CaseInputMessages, String> {
    let (goal, node) = (goal.clone(), node.to_string());
    let read = move || -> Result<vt_graph::CaseInputMessages, String> {
        let params: PipelineParams = match goal.parameters_json.trim() {
            "" => PipelineParams::default(),
            text => serde_json::from_str(text).map_err(|e| format!("the goal's parameters are not valid: {e}"))?,
        };
        let (case, _warnings) =
            vt_case::Case::load(vt_case::manifest_path(Path::new(&goal.case_path))).map_err(|e| e.to_string())?;
        if !goal.case_id.is_empty() && case.manifest.case_id != goal.case_id {
            return Err(format!(
                "{} holds case {}, the goal asked for case {}",
                goal.case_path, case.manifest.case_id, goal.case_id
            ));
        }
        vt_graph::ingest(&case, &params, Path::new(&goal.out_dir), &goal.run_id, &node).map_err(|e| e.to_string())
    };
    tokio::task::spawn_blocking(read).await.map_err(|e| format!("reading the case crashed: {e}"))?
}

fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| "localhost".into())
}
