//! The replay node: a recording's messages re-published on DDS with their original timing, so a
//! fresh graph (or any ROS 2 tool) consumes them as if live. `valvetrack replay` starts it.
//!
//! Each selected message (`topics`; `inputs` = what ingest publishes) goes out at its recorded
//! offset from the first one, divided by `rate`, on the topic of the same name in the node's
//! namespace, with the graph's QoS and transport: small topics through typed ros2-client
//! publishers (decoded, then encoded by the same CDR encoder that made the recorded bytes), large
//! ones in chunks with the recorded bytes as they are (`publish_encoded`: the readers check them
//! against their SHA-256). Every publisher is made first and waits for its readers (`readers`;
//! default: the topic's consumers in the graph), so the schedule starts when the graph listens; a
//! large message also waits for their acknowledgements, so a slower graph delays the schedule
//! instead of losing messages (later messages then go out as soon as they are due). `out_dir` rewrites every
//! case/info's out_dir (re-sealed), so the fresh graph's files go elsewhere than the recorded
//! run's. After the last message the node keeps its publishers for `linger_s` (transient-local
//! topics reach late readers), then exits 0; `loop` starts again instead, until SIGINT/SIGTERM.

mod plan;

use std::future::Future;
use std::path::PathBuf;
use std::pin::Pin;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use vt_audit::RecordedTopic;
use vt_launch::NodeKind;
use vt_msgs::RosMessage;
use vt_nodes::{min_readers, node_main};
use vt_record::Recording;
use vt_ros::transfer::LargePublisher;
use vt_ros::{topics, NodeRuntime, RosError, Shutdown, TopicPublisher, TopicSpec};

use plan::Planned;

fn main() -> ExitCode {
    node_main(NodeKind::Replay, run)
}

type Sent<'a> = Pin<Box<dyn Future<Output = anyhow::Result<()>> + Send + 'a>>;

/// A publisher of one topic that takes recorded CDR.
trait Replayer: Send {
    /// Readers matched now.
    fn matched(&mut self, rt: &NodeRuntime) -> usize;
    /// Publishes `cdr`; a large message also waits for `readers` acknowledgements.
    fn send<'a>(&'a mut self, cdr: &'a [u8], readers: usize) -> Sent<'a>;
}

struct Small<T: RosMessage>(TopicPublisher<T>);

impl<T: RosMessage + Send + Sync + 'static> Replayer for Small<T> {
    fn matched(&mut self, rt: &NodeRuntime) -> usize {
        self.0.inner().get_subscription_count(rt.ros_node_ref())
    }

    fn send<'a>(&'a mut self, cdr: &'a [u8], _readers: usize) -> Sent<'a> {
        Box::pin(async move {
            let message: T = vt_msgs::decode(cdr).map_err(|e| anyhow::anyhow!("{}: {e}", self.0.topic()))?;
            Ok(self.0.publish(message).await?)
        })
    }
}

struct Large<T: RosMessage>(LargePublisher<T>);

impl<T: RosMessage + Send + Sync + 'static> Replayer for Large<T> {
    fn matched(&mut self, _rt: &NodeRuntime) -> usize {
        self.0.matched_readers()
    }

    fn send<'a>(&'a mut self, cdr: &'a [u8], readers: usize) -> Sent<'a> {
        Box::pin(async move {
            let sha256 = vt_msgs::sha256_hex(cdr);
            self.0.publish_encoded(cdr, &sha256, readers).await?;
            Ok(())
        })
    }
}

fn replayer<T: RosMessage + Send + Sync + 'static>(
    rt: &mut NodeRuntime,
    spec: &'static TopicSpec,
) -> Result<Box<dyn Replayer>, RosError> {
    Ok(if spec.is_large() {
        Box::new(Large(rt.large_publisher::<T>(spec)?))
    } else {
        Box::new(Small(rt.publisher::<T>(spec)?))
    })
}

/// One publisher per replayed topic, and the readers it waits for.
struct Publisher {
    topic: &'static RecordedTopic,
    spec: &'static TopicSpec,
    replayer: Box<dyn Replayer>,
    readers: usize,
}

/// The publishers of every topic in `planned`, made before the first message goes out.
/// `readers`: how many each waits for; `None` = the topic's consumers in the graph.
fn publishers(rt: &mut NodeRuntime, planned: &[Planned], readers: Option<usize>) -> anyhow::Result<Vec<Publisher>> {
    let mut made: Vec<Publisher> = Vec::new();
    for m in planned {
        if made.iter().any(|p| p.topic == m.topic) {
            continue;
        }
        let spec = topics::find_topic(m.topic.relative_name)
            .ok_or_else(|| anyhow::anyhow!("{}: not a topic of the graph (vt-ros topics.rs)", m.topic.relative_name))?;
        let replayer = vt_nodes::for_recorded_type!(m.topic.type_name, replayer(rt, spec)).ok_or_else(|| {
            anyhow::anyhow!("{}: type {} is not known to the replay node", m.topic.relative_name, m.topic.type_name)
        })??;
        made.push(Publisher { topic: m.topic, spec, replayer, readers: readers.unwrap_or_else(|| min_readers(spec)) });
    }
    Ok(made)
}

/// Waits until every publisher has its readers (at most `limit`), so the replay starts when the
/// graph listens and keeps the recorded timing from its first message on.
async fn wait_for_readers(rt: &NodeRuntime, publishers: &mut [Publisher], limit: Duration) -> anyhow::Result<bool> {
    let (stop, started) = (rt.shutdown().clone(), Instant::now());
    loop {
        let missing: Vec<String> = publishers
            .iter_mut()
            .filter_map(|p| {
                let have = p.replayer.matched(rt);
                (have < p.readers).then(|| {
                    format!("{} ({have} of {}: {})", p.topic.relative_name, p.readers, p.spec.consumers_phrase())
                })
            })
            .collect();
        if missing.is_empty() {
            return Ok(true);
        }
        if started.elapsed() >= limit {
            anyhow::bail!(
                "no readers within {:.0} s for {}: is the graph running on this domain and namespace?",
                limit.as_secs_f64(),
                missing.join(", ")
            );
        }
        if !sleep_until(Instant::now() + Duration::from_millis(50), &stop).await {
            return Ok(false);
        }
    }
}

/// Sleeps until `at`; `false` when the node is told to stop first.
async fn sleep_until(at: Instant, stop: &Shutdown) -> bool {
    tokio::select! {
        _ = stop.wait() => false,
        _ = tokio::time::sleep_until(at.into()) => true,
    }
}

/// One pass over the plan; `false` when stopped before its end.
async fn replay_once(
    rt: &NodeRuntime,
    publishers: &mut [Publisher],
    planned: &[Planned],
    rate: f64,
) -> anyhow::Result<bool> {
    let (stop, log) = (rt.shutdown().clone(), rt.logger().clone());
    let started = Instant::now();
    for (index, m) in planned.iter().enumerate() {
        if !sleep_until(started + plan::due(m.offset, rate), &stop).await {
            return Ok(false);
        }
        let publisher = publishers
            .iter_mut()
            .find(|p| p.topic == m.topic)
            .ok_or_else(|| anyhow::anyhow!("{}: no publisher", m.recorded_name))?;
        let sending = publisher.replayer.send(&m.cdr, publisher.readers);
        tokio::select! {
            _ = stop.wait() => return Ok(false),
            sent = sending => sent.map_err(|e| anyhow::anyhow!("replaying {} (message {} of {}): {e:#}", m.recorded_name, index + 1, planned.len()))?,
        }
        let late = started.elapsed().saturating_sub(plan::due(m.offset, rate));
        log.info(&format!(
            "{}/{} {} ({} bytes) at +{:.3} s{}",
            index + 1,
            planned.len(),
            m.topic.relative_name,
            m.cdr.len(),
            started.elapsed().as_secs_f64(),
            if late > Duration::from_millis(100) {
                format!(", {:.2} s behind the recording", late.as_secs_f64())
            } else {
                String::new()
            }
        ));
    }
    Ok(true)
}

async fn run(mut rt: NodeRuntime) -> anyhow::Result<()> {
    let args = rt.args().clone();
    let path = PathBuf::from(args.get_str("recording"));
    if path.as_os_str().is_empty() {
        anyhow::bail!("no `recording`: set the parameter to a recording directory or .mcap file");
    }
    let rate = args.get_f64("rate");
    if !(rate.is_finite() && rate > 0.0) {
        anyhow::bail!("rate: {rate} is not a positive speed (1 = as recorded)");
    }
    let linger = Duration::from_secs_f64(args.get_f64("linger_s").max(0.0));
    let out_dir = Some(args.get_str("out_dir")).filter(|d| !d.is_empty());
    let chosen = vt_audit::select_topics(args.get_list("topics"), rt.namespace()).map_err(anyhow::Error::msg)?;
    let log = rt.logger().clone();

    let recording = tokio::task::block_in_place(|| Recording::open(&path))?;
    if let Some(t) = recording.truncated() {
        log.warn(&format!(
            "{}: incomplete (readable up to byte {} of {}); replaying what is complete",
            path.display(),
            t.offset,
            t.file_bytes
        ));
    }
    let (planned, skipped) = tokio::task::block_in_place(|| plan::plan(&recording, &chosen, out_dir))?;
    drop(recording);
    for (name, count) in &skipped.unknown {
        log.warn(&format!("{name}: not a valvetrack topic, {count} messages not replayed"));
    }
    let span = planned.last().map_or(Duration::ZERO, |m| plan::due(m.offset, rate));
    log.info(&format!(
        "replaying {} messages ({} outside the selection left out) of {} into {} over {:.1} s{}",
        planned.len(),
        skipped.unselected,
        path.display(),
        rt.namespace(),
        span.as_secs_f64(),
        out_dir.map(|d| format!("; case/info out_dir → {d}")).unwrap_or_default()
    ));
    if planned.is_empty() {
        anyhow::bail!("{}: no message of the selected topics to replay", path.display());
    }
    let readers = usize::try_from(args.get_int("readers")).ok();
    let mut publishers = publishers(&mut rt, &planned, readers)?;
    if !wait_for_readers(&rt, &mut publishers, rt.transport().transfer_timeout).await? {
        return Ok(());
    }
    let stop = rt.shutdown().clone();
    let mut passes = 0u64;
    loop {
        if !replay_once(&rt, &mut publishers, &planned, rate).await? {
            log.info(&format!("stopped after {passes} complete passes"));
            return Ok(());
        }
        passes += 1;
        if !args.get_bool("loop") {
            break;
        }
        log.info(&format!("pass {passes} done; starting again"));
    }
    sleep_until(Instant::now() + linger, &stop).await;
    log.info("replay done");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_inputs_group_is_what_ingest_publishes() {
        let ingest: Vec<&str> = vt_audit::RECORDED_TOPICS
            .iter()
            .filter(|t| topics::find_topic(t.relative_name).unwrap().producers.contains(&NodeKind::Ingest))
            .map(|t| t.relative_name)
            .collect();
        let inputs: Vec<&str> = vt_audit::select_topics(&[vt_audit::INPUTS_GROUP.to_string()], "/vt")
            .unwrap()
            .iter()
            .map(|t| t.relative_name)
            .collect();
        assert_eq!(inputs, ingest);
    }
}
