//! The inspect node: every message of the runs on its worker's topics, logged live into Rerun
//! (vt-rerun's `RunLogger`, the same entities as `valvetrack view` of the run's recording).
//! In: the case topics, fe/frames and progress. Out: an .rrd file (parameter `rrd`), a viewer
//! over gRPC (`connect`) or a spawned viewer (`spawn`). On SIGINT/SIGTERM it takes what is still
//! arriving (at most [`DRAIN`]), then flushes and closes the stream, so the .rrd has its footer.
//!
//! A watcher: publishers do not wait for it (vt-nodes `min_readers`), so it must be running
//! before the case's inputs are published (it is when started with the graph).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use tokio::sync::mpsc::unbounded_channel;
use vt_audit::CaseMsg;
use vt_launch::NodeKind;
use vt_nodes::{forward, forward_large, next_input, node_main};
use vt_rerun::{RerunSink, RunLogger, RunMessage};
use vt_ros::{topics, Logger, NodeRuntime};

/// How long the node keeps taking messages after the shutdown signal.
const DRAIN: Duration = Duration::from_secs(3);

fn main() -> ExitCode {
    node_main(NodeKind::Inspect, run)
}

fn sink(rt: &NodeRuntime) -> anyhow::Result<RerunSink> {
    let args = rt.args();
    match (args.get_str("rrd"), args.get_str("connect"), args.get_bool("spawn")) {
        (rrd, _, _) if !rrd.is_empty() => Ok(RerunSink::File(PathBuf::from(rrd))),
        (_, url, _) if !url.is_empty() => Ok(RerunSink::Connect(url.to_string())),
        (_, _, true) => Ok(RerunSink::Spawn),
        _ => anyhow::bail!("nowhere to log to: set the parameter rrd, connect or spawn"),
    }
}

/// The logger's own thread (Rerun's sinks run outside the node's async runtime): logs each
/// message as it comes, finishes the stream when the channel closes.
fn logger_thread(
    sink: RerunSink,
    name: String,
    messages: std::sync::mpsc::Receiver<RunMessage>,
    log: Logger,
) -> std::thread::JoinHandle<Result<vt_rerun::LogSummary, vt_rerun::RerunError>> {
    std::thread::spawn(move || {
        let mut logger = RunLogger::new(vt_rerun::open(&sink, &name)?)?;
        for message in messages {
            if let Err(e) = logger.log(&message) {
                log.warn(&format!("not shown: {e}"));
            }
        }
        logger.finish()
    })
}

async fn run(mut rt: NodeRuntime) -> anyhow::Result<()> {
    let sink = sink(&rt)?;
    let (tx, mut inbox) = unbounded_channel::<RunMessage>();
    let (stop, log) = (rt.shutdown().clone(), rt.logger().clone());
    forward(
        rt.subscription(&topics::CASE_INFO)?,
        tx.clone(),
        |m| RunMessage::Case(CaseMsg::Info(m)),
        stop.clone(),
        log.clone(),
    );
    for spec in [&topics::OPEN_FRAME, &topics::CLOSED_FRAME, &topics::OPEN_SEGMENTATION, &topics::CLOSED_SEGMENTATION] {
        forward_large(
            rt.large_subscription(spec)?,
            tx.clone(),
            |m| RunMessage::Case(CaseMsg::Volume(m)),
            stop.clone(),
            log.clone(),
        );
    }
    let surfaces = rt.subscription(&topics::IMPORTED_SURFACE)?;
    forward(surfaces, tx.clone(), |m| RunMessage::Case(CaseMsg::Mesh(m)), stop.clone(), log.clone());
    let direct = rt.large_subscription(&topics::DIRECT_REGISTRATION)?;
    forward_large(direct, tx.clone(), |m| RunMessage::Case(CaseMsg::Direct(m)), stop.clone(), log.clone());
    forward(
        rt.subscription(&topics::MEDIAL_MODEL)?,
        tx.clone(),
        |m| RunMessage::Case(CaseMsg::Medial(m)),
        stop.clone(),
        log.clone(),
    );
    forward(rt.subscription(&topics::FE_FRAMES)?, tx.clone(), RunMessage::FeFrame, stop.clone(), log.clone());
    forward_large(
        rt.large_subscription(&topics::FE_CLOSURE)?,
        tx.clone(),
        |m| RunMessage::Case(CaseMsg::Fe(m)),
        stop.clone(),
        log.clone(),
    );
    let tracking = rt.large_subscription(&topics::TRACKING_RESULT)?;
    forward_large(tracking, tx.clone(), |m| RunMessage::Case(CaseMsg::Tracking(m)), stop.clone(), log.clone());
    let strain = rt.large_subscription(&topics::STRAIN_RESULT)?;
    forward_large(strain, tx.clone(), |m| RunMessage::Case(CaseMsg::Strain(m)), stop.clone(), log.clone());
    forward(
        rt.subscription(&topics::CASE_REPORT)?,
        tx.clone(),
        |m| RunMessage::Case(CaseMsg::Report(m)),
        stop.clone(),
        log.clone(),
    );
    forward(rt.subscription(&topics::PROGRESS)?, tx, RunMessage::Progress, stop.clone(), log.clone());

    let (to_logger, messages) = std::sync::mpsc::channel();
    let name = format!("valvetrack inspect {}", rt.namespace());
    let thread = logger_thread(sink.clone(), name, messages, log.clone());
    log.info(&format!("logging to {sink}"));
    while let Some(message) = next_input(&mut inbox, &stop).await {
        if to_logger.send(message).is_err() {
            break; // the logger thread ended: its error is reported below
        }
    }
    // Shutdown: what the subscriptions still deliver (they stop within their poll period).
    while let Ok(Some(message)) = tokio::time::timeout(DRAIN, inbox.recv()).await {
        if to_logger.send(message).is_err() {
            break;
        }
    }
    drop(to_logger);
    let joined = tokio::task::spawn_blocking(move || thread.join()).await?;
    let summary = joined.map_err(|_| anyhow::anyhow!("the Rerun logger thread panicked"))??;
    log.info(&format!(
        "Rerun stream to {sink} finished: {} messages, {} FE frames{}",
        summary.messages,
        summary.fe_frames,
        if summary.other_runs > 0 { format!(", {} of other runs left out", summary.other_runs) } else { String::new() }
    ));
    Ok(())
}
