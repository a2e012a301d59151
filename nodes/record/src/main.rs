//! The record node: every case topic of its namespace (vt-audit's map, or the `topics`
//! selection; `no_images` leaves the volumes out) into a rosbag2 MCAP recording at `path`
//! (or, with `{out_dir}` / `{case_id}` in it, one recording per run: recordings.rs), under the
//! same topic names, types, schemas and QoS texts as the in-process recording.
//! Large topics come through `LargeSubscription` and are recorded under their base name.
//!
//! Bytes: a message is recorded as `vt_msgs::encode` of the decoded message. For a chunked
//! topic the sender announced the SHA-256 of its wire CDR, and the node checks the re-encoded
//! bytes against it (a mismatch is logged and makes the node exit with status 1); small
//! topics are sent by the same CDR encoder (ros2-client over RustDDS) as they are re-encoded.
//!
//! The run's gate: every `case/report` is written, its chunk committed to disk, and then
//! relayed on `record/case_report`. With a record node in the graph, ingest listens there
//! (single_case.yaml remaps it), so a run cannot end before its report is in the recording —
//! no waiting on time. With `path` empty the node only relays (nothing is recorded).
//!
//! Shutdown (SIGINT/SIGTERM): what is already received is written; while a run seen here
//! (by its `case/info`) has no `case/report` yet, the node keeps receiving for at most
//! `drain_timeout_s`; then the summary is written (`finish`). A SIGKILL keeps every
//! completed chunk (vt-record).

mod recorder;
mod recordings;
mod selection;

use std::collections::BTreeSet;
use std::process::ExitCode;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use tokio::sync::mpsc::{unbounded_channel, UnboundedReceiver, UnboundedSender};
use vt_audit::RecordedTopic;
use vt_launch::NodeKind;
use vt_msgs::{CaseInfo, CaseMessage, CaseReport, DirectRegistration, FeClosure, Marker, MedialModel, RosMessage};
use vt_msgs::{StrainResult, TrackingResult, TriangleMesh, Volume};
use vt_nodes::node_main;
use vt_ros::{topics, Logger, NodeRuntime, RosError, TopicPublisher, TopicSpec};

use recorder::{Destination, Item};
use recordings::{Owner, Recordings};
use vt_record::RecordingSummary;

/// How long a receive waits before it looks whether the node is ending.
const POLL: Duration = Duration::from_secs(1);
/// Reader history of the small topics: one message per run each, a few runs at once.
const SMALL_DEPTH: usize = 64;

fn main() -> ExitCode {
    node_main(NodeKind::Record, run)
}

/// A message as received: the item to record, and what the node needs of it.
struct Received {
    item: Item,
    owner: Owner,
    /// A case/report, to relay once recorded.
    report: Option<CaseReport>,
    /// For a chunked topic: whether the re-encoded bytes hash to what the sender announced.
    wire_checked: Option<bool>,
}

fn now_ns() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64)
}

/// What the node needs of a message type beyond CDR: its case and run, and the report itself.
trait Recordable: RosMessage + Send + Sync + 'static {
    fn owner(&self) -> Owner;
    fn report(&self) -> Option<CaseReport> {
        None
    }
}

fn owner_of(message: &impl CaseMessage) -> Owner {
    let h = message.case_header();
    Owner { case_id: h.case_id.clone(), run_id: Some(h.run_id.clone()), made_ns: h.header.stamp.as_nanos() }
}

impl Recordable for CaseReport {
    fn owner(&self) -> Owner {
        owner_of(self)
    }
    fn report(&self) -> Option<CaseReport> {
        Some(self.clone())
    }
}

/// The strain marker names its case in `ns` (vt-graph marker.rs) and no run.
impl Recordable for Marker {
    fn owner(&self) -> Owner {
        Owner { case_id: self.ns.clone(), run_id: None, made_ns: self.header.stamp.as_nanos() }
    }
}

macro_rules! case_recordable {
    ($($t:ty),*) => { $(impl Recordable for $t {
        fn owner(&self) -> Owner {
            owner_of(self)
        }
    })* };
}
case_recordable!(
    CaseInfo,
    Volume,
    TriangleMesh,
    DirectRegistration,
    MedialModel,
    FeClosure,
    TrackingResult,
    StrainResult
);

fn received<T: Recordable>(
    topic: &'static RecordedTopic,
    name: &str,
    message: &T,
    sha256: Option<&str>,
) -> Option<Received> {
    let cdr = vt_msgs::encode(message).ok()?;
    let wire_checked = sha256.map(|h| vt_msgs::sha256_hex(&cdr) == h);
    let at = now_ns();
    let item = Item { topic, name: name.to_string(), log_time_ns: at, publish_time_ns: at, cdr };
    Some(Received { item, owner: message.owner(), report: message.report(), wire_checked })
}

/// Subscribes to one recorded topic and forwards what arrives until the inbox closes.
fn subscribe<T: Recordable>(
    rt: &mut NodeRuntime,
    spec: &'static TopicSpec,
    topic: &'static RecordedTopic,
    inbox: UnboundedSender<Received>,
    log: Logger,
) -> Result<(), RosError> {
    let name = rt.topic_name(spec);
    if spec.is_large() {
        let mut sub = rt.large_subscription::<T>(spec)?;
        tokio::spawn(async move {
            while !inbox.is_closed() {
                match sub.next(POLL).await {
                    Ok((m, info)) => match received(topic, &name, &m, Some(&info.sha256)) {
                        Some(r) => drop(inbox.send(r)),
                        None => log.error(&format!("{name}: a received message does not encode")),
                    },
                    Err(RosError::ReceiveTimeout { .. }) => {}
                    Err(e) => log.warn(&format!("{name}: {e}")),
                }
            }
        });
    } else {
        let sub = rt.subscription_with_depth::<T>(spec, Some(SMALL_DEPTH))?;
        tokio::spawn(async move {
            while !inbox.is_closed() {
                match sub.next(POLL).await {
                    Ok((m, _)) => match received(topic, &name, &m, None) {
                        Some(r) => drop(inbox.send(r)),
                        None => log.error(&format!("{name}: a received message does not encode")),
                    },
                    Err(RosError::ReceiveTimeout { .. }) => {}
                    Err(e) => {
                        log.warn(&format!("{name}: {e}"));
                        tokio::time::sleep(POLL).await;
                    }
                }
            }
        });
    }
    Ok(())
}

/// The node's state while it runs.
struct Node {
    recordings: Option<Recordings>,
    relay: TopicPublisher<CaseReport>,
    log: Logger,
    /// Runs seen by their case/info, and those whose case/report is recorded.
    started: BTreeSet<String>,
    reported: BTreeSet<String>,
    /// Topics in the selection (case/report is always received, for the gate).
    recording: Vec<&'static RecordedTopic>,
    wire_mismatches: u64,
    write_error: Option<String>,
}

impl Node {
    async fn take(&mut self, r: Received) {
        if r.wire_checked == Some(false) {
            self.wire_mismatches += 1;
            self.log.error(&format!("{}: the re-encoded message does not hash to the sender's bytes", r.item.name));
        }
        let selected = self.recording.contains(&r.item.topic);
        let is_info = r.item.topic.type_name == CaseInfo::TYPE_NAME;
        if let (Some(recordings), true, None) = (self.recordings.as_mut(), selected, &self.write_error) {
            let is_report = r.report.is_some();
            match tokio::task::block_in_place(|| recordings.write(r.item, &r.owner, is_report, Instant::now())) {
                Ok(None) => {}
                Ok(Some(not_recorded)) => self.log.warn(&not_recorded),
                Err(e) => self.fail(e),
            }
        }
        if let Some(run) = r.owner.run_id {
            if r.report.is_some() {
                self.reported.insert(run);
            } else if is_info {
                self.started.insert(run);
            }
        }
        if let Some(report) = r.report {
            if let Err(e) = self.relay.publish(report).await {
                self.log.error(&format!("cannot relay the case report: {e}"));
            }
        }
    }

    fn fail(&mut self, e: anyhow::Error) {
        self.log.error(&format!("recording: {e:#}"));
        self.write_error = Some(format!("{e:#}"));
    }

    /// Closes the per-run recordings that are due.
    fn close_due(&mut self) {
        let Some(recordings) = self.recordings.as_mut() else { return };
        match tokio::task::block_in_place(|| recordings.close_due(Instant::now())) {
            Ok(closed) => closed.iter().for_each(|s| log_summary(&self.log, s)),
            Err(e) => self.fail(e),
        }
    }

    fn open_runs(&self) -> usize {
        self.started.difference(&self.reported).count()
    }
}

async fn run(mut rt: NodeRuntime) -> anyhow::Result<()> {
    let args = rt.args().clone();
    let path = args.get_str("path").to_string();
    let drain = Duration::from_secs_f64(args.get_f64("drain_timeout_s").max(0.0));
    let namespace = rt.namespace().to_string();
    let recording = selection::select(args.get_list("topics"), &namespace, args.get_bool("no_images"))
        .map_err(anyhow::Error::msg)?;
    let log = rt.logger().clone();
    let close_after = Duration::from_secs_f64(args.get_f64("close_after_s").max(0.0));
    let recordings = match Destination::parse(&path) {
        None => {
            log.warn("no `path`: relaying case reports only, recording nothing");
            None
        }
        Some(d) => Some(Recordings::new(d, now_ns(), !args.get_bool("no_images"), close_after)?),
    };
    let (tx, mut inbox) = unbounded_channel();
    let mut subscribed = Vec::new();
    for topic in
        vt_audit::RECORDED_TOPICS.iter().filter(|t| recording.contains(t) || t.type_name == CaseReport::TYPE_NAME)
    {
        let Some(spec) = topics::find_topic(topic.relative_name) else {
            log.warn(&format!("{}: not a topic of the graph (vt-ros topics.rs): not recorded", topic.relative_name));
            continue;
        };
        let (tx, log2) = (tx.clone(), log.clone());
        match vt_nodes::for_recorded_type!(topic.type_name, subscribe(&mut rt, spec, topic, tx, log2)) {
            Some(result) => result?,
            None => {
                log.warn(&format!(
                    "{}: type {} is not known to the record node: not recorded",
                    topic.relative_name, topic.type_name
                ));
                continue;
            }
        }
        subscribed.push(topic.relative_name);
    }
    drop(tx);
    log.info(&format!("recording {} into {}", subscribed.join(", "), if path.is_empty() { "nothing" } else { &path }));
    let relay = rt.publisher::<CaseReport>(&topics::RECORDED_REPORT)?;
    let mut node = Node {
        recordings,
        relay,
        log: log.clone(),
        started: BTreeSet::new(),
        reported: BTreeSet::new(),
        recording,
        wire_mismatches: 0,
        write_error: None,
    };
    let stop = rt.shutdown().clone();
    let mut tick = tokio::time::interval(POLL);
    loop {
        tokio::select! {
            _ = stop.wait() => break,
            _ = tick.tick() => node.close_due(),
            r = inbox.recv() => match r {
                Some(r) => node.take(r).await,
                None => break,
            },
        }
    }
    drain_inbox(&mut node, &mut inbox, drain).await;
    inbox.close();
    finish(node)
}

/// After the stop signal: writes what is already received, and keeps receiving while a run
/// seen here has no report yet, for at most `limit`.
async fn drain_inbox(node: &mut Node, inbox: &mut UnboundedReceiver<Received>, limit: Duration) {
    let deadline = Instant::now() + limit;
    loop {
        while let Ok(r) = inbox.try_recv() {
            node.take(r).await;
        }
        let left = deadline.saturating_duration_since(Instant::now());
        if node.open_runs() == 0 || left.is_zero() {
            break;
        }
        match tokio::time::timeout(left, inbox.recv()).await {
            Ok(Some(r)) => node.take(r).await,
            Ok(None) | Err(_) => break,
        }
    }
    if node.open_runs() > 0 {
        node.log.warn(&format!("stopping with {} runs without their case/report", node.open_runs()));
    }
}

fn log_summary(log: &Logger, summary: &RecordingSummary) {
    log.info(&format!(
        "recorded {} messages ({} bytes) into {}",
        summary.message_count,
        summary.file_bytes,
        summary.dir.display()
    ));
}

fn finish(node: Node) -> anyhow::Result<()> {
    if let Some(recordings) = node.recordings {
        let finished = recordings.finish()?;
        finished.summaries.iter().for_each(|s| log_summary(&node.log, s));
        for (run, messages) in finished.dropped {
            node.log.warn(&format!("run {run}: {messages} messages without its case/info: no directory, not recorded"));
        }
    }
    if let Some(e) = node.write_error {
        anyhow::bail!("the recording is incomplete: {e}");
    }
    if node.wire_mismatches > 0 {
        anyhow::bail!("{} messages re-encoded to other bytes than the sender's", node.wire_mismatches);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn known<T: Recordable>() {}

    #[test]
    fn every_recorded_type_is_handled_and_every_recorded_topic_is_a_graph_topic() {
        for t in vt_audit::RECORDED_TOPICS {
            assert!(
                vt_nodes::for_recorded_type!(t.type_name, known()).is_some(),
                "{}: add {} to vt_nodes::for_recorded_type!",
                t.relative_name,
                t.type_name
            );
            let spec = topics::find_topic(t.relative_name).unwrap();
            assert_eq!(spec.type_name, t.type_name);
        }
    }

    #[test]
    fn the_relay_topic_carries_reports() {
        assert_eq!(topics::RECORDED_REPORT.type_name, CaseReport::TYPE_NAME);
        assert!(!topics::RECORDED_REPORT.is_large());
    }
}
