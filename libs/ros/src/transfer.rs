//! Large messages (volumes, fields, tracking results) over DDS as chunks with flow control.
//!
//! DDS_NOTES §1: one 10–40 MB sample overflows the UDP receive buffer and RustDDS's fragment repair collapses;
//! unbounded bursts of chunks stall too. So a message's CDR is cut into `chunk_bytes` pieces (valvetrack_msgs/Chunk
//! with transfer id, index, count, total size, SHA-256) on `<topic>/chunks`, written by a plain RustDDS writer
//! with RESOURCE_LIMITS max_samples = `chunk_window` and KEEP_ALL, whose `write` waits for DDS acknowledgements
//! (bounded bytes in flight). The reader (KEEP_ALL) reassembles, checks size and hash and answers on
//! `<topic>/acks` (ok or the error) once the message is decoded and queued: ACKed-by-DDS is not consumed, the
//! application ack is.

use std::collections::HashSet;
use std::marker::PhantomData;
use std::time::{Duration, Instant, SystemTime};

use ros2_client::{MessageTypeName, Name, Publisher, Subscription};
use rustdds::no_key::DataWriter;
use rustdds::policy::{Durability, History, ResourceLimits};
use rustdds::serialization::CDRSerializerAdapter;
use rustdds::{DataWriterStatus, QosPolicies, QosPolicyBuilder, StatusEvented, TopicKind};
use tokio::sync::mpsc;
use tokio::task::JoinHandle;
use vt_msgs::{Chunk, ChunkAck, RosMessage};

use crate::error::RosError;
use crate::logging::Logger;
use crate::reassembly::{piece_ranges, Failure, Outcome, Reassembler, TransferKey};
use crate::runtime::{NodeRuntime, TransportParams};
use crate::topics::{QosClass, TopicSpec};

/// Chunks a reader may hold unread before DDS drops the oldest (far above any window).
const READER_CACHE_CHUNKS: i32 = 4096;

/// How long a publisher waits, after its required readers acknowledged, for the other readers that
/// were matched when it sent (watchers).
pub const WATCHER_GRACE: Duration = Duration::from_secs(10);

/// What one transfer was.
#[derive(Clone, Debug, PartialEq)]
pub struct TransferInfo {
    /// The message topic's full ROS name (without `/chunks`).
    pub topic: String,
    pub writer: String,
    pub transfer_id: u64,
    pub bytes: u64,
    pub chunks: u32,
    pub sha256: String,
    /// Publisher: from the first write to the last ack; subscriber: first to last chunk.
    pub elapsed: Duration,
    /// Publisher only: the readers that confirmed it.
    pub readers: Vec<String>,
}

type ChunkWriter = DataWriter<Chunk, CDRSerializerAdapter<Chunk>>;

/// Publishes a large topic.
pub struct LargePublisher<T: RosMessage> {
    topic: String,
    consumers: String,
    writer_name: String,
    writer: ChunkWriter,
    matched: HashSet<rustdds::GUID>,
    acks: Subscription<ChunkAck>,
    transport: TransportParams,
    next_transfer: u64,
    _message: PhantomData<fn(&T)>,
}

/// Receives a large topic: a background task reassembles and acknowledges, [`LargeSubscription::next`] hands
/// out the decoded messages in the order they completed.
pub struct LargeSubscription<T: RosMessage> {
    topic: String,
    messages: mpsc::UnboundedReceiver<(T, TransferInfo)>,
    task: JoinHandle<()>,
}

impl<T: RosMessage> Drop for LargeSubscription<T> {
    fn drop(&mut self) {
        self.task.abort();
    }
}

fn chunk_type() -> MessageTypeName {
    MessageTypeName::new(vt_msgs::PACKAGE, "Chunk")
}

fn dds_topic_name(full_name: &str, suffix: &str) -> String {
    format!("rt{full_name}/{suffix}")
}

fn chunk_qos(reliable_wait: Duration, max_samples: i32) -> QosPolicies {
    QosPolicyBuilder::new()
        .reliable(rustdds::Duration::from_std(reliable_wait))
        .durability(Durability::Volatile)
        .history(History::KeepAll)
        .resource_limits(ResourceLimits { max_samples, max_instances: 1, max_samples_per_instance: max_samples })
        .build()
}

impl NodeRuntime {
    fn large_topic_name<T: RosMessage>(&self, spec: &TopicSpec, use_instead: &'static str) -> Result<String, RosError> {
        let name = self.topic_name(spec);
        if !spec.is_large() {
            return Err(RosError::WrongTransport { topic: name, kind: "not chunked", use_instead });
        }
        if T::TYPE_NAME != spec.type_name {
            return Err(RosError::WrongType { topic: name, expected: spec.type_name, given: T::TYPE_NAME });
        }
        Ok(name)
    }

    /// The `<topic>/acks` topic (a ros2-client topic, reliable, transient-local so an ack written before
    /// the publisher's ack reader matched still reaches it).
    fn ack_topic(&mut self, name: &str) -> Result<rustdds::Topic, RosError> {
        let ack_name = format!("{name}/acks");
        let endpoint = |message: String| RosError::Endpoint { what: "the ack topic", topic: ack_name.clone(), message };
        let ros_name = Name::parse(&ack_name).map_err(|e| endpoint(format!("{e:?}")))?;
        self.ros_node()
            .create_topic(&ros_name, MessageTypeName::new(vt_msgs::PACKAGE, "ChunkAck"), &QosClass::Large.profile())
            .map_err(|e| endpoint(format!("{e:?}")))
    }

    /// A publisher of a large topic.
    pub fn large_publisher<T: RosMessage>(&mut self, spec: &TopicSpec) -> Result<LargePublisher<T>, RosError> {
        let name = self.large_topic_name::<T>(spec, "publisher")?;
        let transport = self.transport();
        let endpoint = |message: String| RosError::Endpoint { what: "the chunk writer", topic: name.clone(), message };
        let participant = self.context().domain_participant();
        let qos = chunk_qos(transport.transfer_timeout, transport.chunk_window as i32);
        let topic = participant
            .create_topic(dds_topic_name(&name, "chunks"), chunk_type().dds_msg_type(), &qos, TopicKind::NoKey)
            .map_err(|e| endpoint(format!("{e:?}")))?;
        let publisher = participant.create_publisher(&qos).map_err(|e| endpoint(format!("{e:?}")))?;
        let writer = publisher
            .create_datawriter_no_key_cdr::<Chunk>(&topic, Some(qos))
            .map_err(|e| endpoint(format!("{e:?}")))?;
        let ack_topic = self.ack_topic(&name)?;
        let acks = self.ros_node().create_subscription::<ChunkAck>(&ack_topic, None).map_err(|e| {
            RosError::Endpoint { what: "the ack reader", topic: format!("{name}/acks"), message: format!("{e:?}") }
        })?;
        // Unique per writer, also across restarts of the node.
        let next_transfer = SystemTime::now().duration_since(SystemTime::UNIX_EPOCH).map_or(1, |d| d.as_nanos() as u64);
        Ok(LargePublisher {
            topic: name,
            consumers: spec.consumers_phrase(),
            writer_name: self.full_name(),
            writer,
            matched: HashSet::new(),
            acks,
            transport,
            next_transfer,
            _message: PhantomData,
        })
    }

    /// A subscription of a large topic.
    pub fn large_subscription<T: RosMessage + Send + 'static>(
        &mut self,
        spec: &TopicSpec,
    ) -> Result<LargeSubscription<T>, RosError> {
        let name = self.large_topic_name::<T>(spec, "subscription")?;
        let transport = self.transport();
        let endpoint = |message: String| RosError::Endpoint { what: "the chunk reader", topic: name.clone(), message };
        let participant = self.context().domain_participant();
        let qos = chunk_qos(transport.transfer_timeout, READER_CACHE_CHUNKS);
        let topic = participant
            .create_topic(dds_topic_name(&name, "chunks"), chunk_type().dds_msg_type(), &qos, TopicKind::NoKey)
            .map_err(|e| endpoint(format!("{e:?}")))?;
        let chunks =
            self.ros_node().create_subscription::<Chunk>(&topic, None).map_err(|e| endpoint(format!("{e:?}")))?;
        let ack_topic = self.ack_topic(&name)?;
        let acks = self.ros_node().create_publisher::<ChunkAck>(&ack_topic, None).map_err(|e| RosError::Endpoint {
            what: "the ack writer",
            topic: format!("{name}/acks"),
            message: format!("{e:?}"),
        })?;
        let (sender, messages) = mpsc::unbounded_channel();
        let receiver = Receiver::<T> {
            topic: name.clone(),
            reader_name: self.full_name(),
            logger: self.logger().clone(),
            acks,
            reassembler: Reassembler::new(T::TYPE_NAME),
            sender,
            timeout: transport.transfer_timeout,
        };
        let task = tokio::spawn(receiver.run(chunks));
        Ok(LargeSubscription { topic: name, messages, task })
    }
}

impl<T: RosMessage> LargePublisher<T> {
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// Chunk readers matched now (from the writer's matched/unmatched status events).
    pub fn matched_readers(&mut self) -> usize {
        while let Some(status) = self.writer.try_recv_status() {
            if let DataWriterStatus::PublicationMatched { current, reader, .. } = status {
                if current.count_change() > 0 {
                    self.matched.insert(reader);
                } else if current.count_change() < 0 {
                    self.matched.remove(&reader);
                }
            }
        }
        self.matched.len()
    }

    /// Sends `message` once at least `min_readers` chunk readers are matched (waiting up to
    /// transfer_timeout_s), then waits until `min_readers` readers acknowledged it — and, for at most
    /// [`WATCHER_GRACE`] more, until every reader matched when it was sent did (watchers such as the
    /// recorder and the inspect node: a graph that stops right after its last message must not stop
    /// before they have it; a watcher that is gone costs the grace, never an error). A reader's
    /// integrity failure is an error naming the reader.
    pub async fn publish(&mut self, message: &T, min_readers: usize) -> Result<TransferInfo, RosError> {
        let cdr = vt_msgs::encode(message)
            .map_err(|e| RosError::Encode { topic: self.topic.clone(), message: e.to_string() })?;
        let sha256 = vt_msgs::sha256_hex(&cdr);
        self.publish_encoded(&cdr, &sha256, min_readers).await
    }

    /// Sends already encoded CDR (for example re-published from a recording) announced with `sha256`; a
    /// reader rejects it when the bytes do not hash to it.
    pub async fn publish_encoded(
        &mut self,
        cdr: &[u8],
        sha256: &str,
        min_readers: usize,
    ) -> Result<TransferInfo, RosError> {
        self.wait_for_readers(min_readers).await?;
        let matched = self.matched_readers();
        let transfer_id = self.next_transfer;
        self.next_transfer = self.next_transfer.wrapping_add(1);
        let started = Instant::now();
        let deadline = started + self.transport.transfer_timeout;
        let ranges = piece_ranges(cdr.len(), self.transport.chunk_bytes);
        let count = ranges.len() as u32;
        for (index, range) in ranges.into_iter().enumerate() {
            let chunk = Chunk {
                type_name: T::TYPE_NAME.to_string(),
                writer: self.writer_name.clone(),
                transfer_id,
                index: index as u32,
                count,
                total_bytes: cdr.len() as u64,
                sha256: sha256.to_string(),
                data: cdr[range].to_vec(),
            };
            let left = deadline.saturating_duration_since(Instant::now());
            let write = tokio::time::timeout(left, self.writer.async_write(chunk, None)).await;
            match write {
                Ok(Ok(())) => {}
                Ok(Err(e)) => return Err(self.publish_error(format!("chunk {index} of {count}: {e}"))),
                Err(_) => return Err(self.publish_error(format!("chunk {index} of {count} not accepted in time"))),
            }
        }
        let readers = self.wait_for_acks(transfer_id, min_readers, matched, deadline).await?;
        Ok(TransferInfo {
            topic: self.topic.clone(),
            writer: self.writer_name.clone(),
            transfer_id,
            bytes: cdr.len() as u64,
            chunks: count,
            sha256: sha256.to_string(),
            elapsed: started.elapsed(),
            readers,
        })
    }

    fn publish_error(&self, message: String) -> RosError {
        RosError::Publish { topic: self.topic.clone(), message }
    }

    async fn wait_for_readers(&mut self, min_readers: usize) -> Result<(), RosError> {
        let started = Instant::now();
        while self.matched_readers() < min_readers {
            if started.elapsed() >= self.transport.transfer_timeout {
                return Err(RosError::NoReader {
                    topic: self.topic.clone(),
                    waited: self.transport.transfer_timeout,
                    consumers: self.consumers.clone(),
                });
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        Ok(())
    }

    /// The acks of `transfer_id`: `wanted` of them by `deadline` (else an error), then those of the
    /// other readers `matched` at sending for at most [`WATCHER_GRACE`] (while they stay matched).
    async fn wait_for_acks(
        &mut self,
        transfer_id: u64,
        wanted: usize,
        matched: usize,
        deadline: Instant,
    ) -> Result<Vec<String>, RosError> {
        let mut readers = HashSet::new();
        let mut grace_ends: Option<Instant> = None;
        loop {
            if readers.len() >= wanted {
                let ends = *grace_ends.get_or_insert_with(|| Instant::now() + WATCHER_GRACE);
                if readers.len() >= matched.min(self.matched_readers()) || Instant::now() >= ends {
                    break;
                }
            }
            let until = grace_ends.map_or(deadline, |ends| ends.min(Instant::now() + Duration::from_millis(100)));
            let left = until.saturating_duration_since(Instant::now());
            let ack = match tokio::time::timeout(left, self.acks.async_take()).await {
                Err(_) if grace_ends.is_some() => continue,
                Err(_) => {
                    return Err(RosError::AckTimeout {
                        topic: self.topic.clone(),
                        transfer_id,
                        acked: readers.len(),
                        wanted,
                        waited: self.transport.transfer_timeout,
                    })
                }
                Ok(Err(e)) => return Err(self.publish_error(format!("reading acks: {e}"))),
                Ok(Ok((ack, _))) => ack,
            };
            if ack.writer != self.writer_name || ack.transfer_id != transfer_id {
                continue;
            }
            if !ack.ok {
                return Err(RosError::Rejected {
                    topic: self.topic.clone(),
                    reader: ack.reader,
                    transfer_id,
                    error: ack.error,
                });
            }
            readers.insert(ack.reader);
        }
        let mut readers: Vec<String> = readers.into_iter().collect();
        readers.sort();
        Ok(readers)
    }
}

impl<T: RosMessage> LargeSubscription<T> {
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// The next complete, verified message, waiting at most `limit`.
    pub async fn next(&mut self, limit: Duration) -> Result<(T, TransferInfo), RosError> {
        match tokio::time::timeout(limit, self.messages.recv()).await {
            Ok(Some(item)) => Ok(item),
            Ok(None) => {
                Err(RosError::Receive { topic: self.topic.clone(), message: "the chunk reader stopped".into() })
            }
            Err(_) => Err(RosError::ReceiveTimeout { topic: self.topic.clone(), waited: limit }),
        }
    }
}

/// The background half of a [`LargeSubscription`].
struct Receiver<T: RosMessage> {
    topic: String,
    reader_name: String,
    logger: Logger,
    acks: Publisher<ChunkAck>,
    reassembler: Reassembler,
    sender: mpsc::UnboundedSender<(T, TransferInfo)>,
    timeout: Duration,
}

impl<T: RosMessage> Receiver<T> {
    async fn run(mut self, chunks: Subscription<Chunk>) {
        let mut sweep =
            tokio::time::interval((self.timeout / 4).clamp(Duration::from_millis(50), Duration::from_secs(1)));
        loop {
            tokio::select! {
                taken = chunks.async_take() => match taken {
                    Ok((chunk, _)) => self.on_chunk(chunk).await,
                    Err(e) => {
                        self.logger.error(&format!("{}: cannot read a chunk: {e}", self.topic));
                        tokio::time::sleep(Duration::from_millis(50)).await;
                    }
                },
                _ = sweep.tick() => {
                    for failure in self.reassembler.expire(Instant::now(), self.timeout) {
                        self.reject(failure).await;
                    }
                }
            }
        }
    }

    async fn on_chunk(&mut self, chunk: Chunk) {
        match self.reassembler.accept(chunk, Instant::now()) {
            Outcome::Pending | Outcome::Duplicate => {}
            Outcome::Failed(failure) => self.reject(failure).await,
            Outcome::Complete(done) => match vt_msgs::decode::<T>(&done.bytes) {
                Err(e) => self.reject(Failure { key: done.key, error: e.to_string() }).await,
                Ok(message) => {
                    let info = TransferInfo {
                        topic: self.topic.clone(),
                        writer: done.key.writer.clone(),
                        transfer_id: done.key.transfer_id,
                        bytes: done.bytes.len() as u64,
                        chunks: done.chunks,
                        sha256: done.sha256,
                        elapsed: done.elapsed,
                        readers: Vec::new(),
                    };
                    drop(done.bytes);
                    // A closed channel means the subscription is being dropped; the ack still tells the truth
                    // (the message arrived intact).
                    let _ = self.sender.send((message, info));
                    self.ack(&done.key, true, String::new()).await;
                }
            },
        }
    }

    async fn reject(&mut self, failure: Failure) {
        self.logger.error(&format!(
            "{}: transfer {} from {} rejected: {}",
            self.topic, failure.key.transfer_id, failure.key.writer, failure.error
        ));
        self.ack(&failure.key, false, failure.error).await;
    }

    async fn ack(&self, key: &TransferKey, ok: bool, error: String) {
        let ack = ChunkAck {
            reader: self.reader_name.clone(),
            writer: key.writer.clone(),
            transfer_id: key.transfer_id,
            ok,
            error,
        };
        if let Err(e) = self.acks.async_publish(ack).await {
            self.logger.error(&format!("{}: cannot send the ack of transfer {}: {e}", self.topic, key.transfer_id));
        }
    }
}
