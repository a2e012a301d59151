//! [`RecordingWriter`]: a rosbag2 directory (`metadata.yaml` + `<dir>_0.mcap`) of already
//! serialised ROS 2 messages, written so that a killed recorder leaves a usable recording.
//!
//! Crash safety: messages collect in an in-memory zstd chunk; when the chunk reaches
//! `chunk_size` (uncompressed) it is written in one piece together with an interim footer
//! (see `sink.rs`), so the `.mcap` on disk is always a complete MCAP file without summary,
//! and `metadata.yaml` is then rewritten atomically with the counts of what is on disk. A
//! SIGKILL, a panic, or dropping the writer without [`RecordingWriter::finish`] (the same
//! state on purpose: Drop writes nothing) leaves every completed chunk readable, by this
//! crate and by third-party readers; only the messages of the open chunk are lost.
//! `finish` writes the last chunk, the `rosbag2` metadata record, the summary (schemas,
//! channels, statistics, chunk and metadata indexes) and the footer, syncs the file and
//! writes the final metadata.yaml.
//!
//! What rosbag2 itself needs beyond what mcap/mcap-ros2-support and rosbags check (read
//! from rosbag2's sources, rosbag2_storage/yaml.hpp and rosbag2_storage_mcap; not run,
//! there is no ROS install here): every metadata.yaml field of version 9 present (see
//! `bag_metadata.rs`) and the file listed in `relative_file_paths`; per channel the
//! metadata keys `offered_qos_profiles` (a string; we store the caller's text) and
//! `topic_type_hash` (we write it empty: we compute no RIHS01 hashes, which rosbag2 only
//! carries along); schema encoding `ros2msg` with the type name as schema name; a
//! `rosbag2` Metadata record whose `ROS_DISTRO` key rosbag2_storage_mcap reads (it logs an
//! error without it). We also put `serialized_metadata` (the inner mapping of
//! metadata.yaml) in that record, as rosbags does. rosbag2 reads with the summary and, for
//! an unfinished file, falls back to scanning the data section
//! (`ReadSummaryMethod::AllowFallbackScan`); `ros2 bag reindex` rebuilds a metadata.yaml.

use std::collections::{BTreeMap, HashMap};
use std::fs::{self, File};
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use serde_yaml::Value;

use crate::bag_metadata::{bag_metadata_yaml, parse_qos_yaml, serialized_metadata, BagTopic, TimeSpan, ROS_DISTRO};
use crate::error::{RecordError, Result};
use crate::info::{RecordingInfo, INFO_METADATA_NAME};
use crate::sink::{CommitSink, ModeSwitch, SinkMode};

/// Name of the MCAP Metadata record that rosbag2 reads its metadata from.
pub const ROSBAG2_METADATA_NAME: &str = "rosbag2";

/// Default uncompressed chunk size: 4 MiB.
pub const DEFAULT_CHUNK_SIZE: u64 = 4 << 20;

/// The two CDR encapsulation headers a ROS 2 message can start with: CDR little endian
/// (what every ROS 2 middleware sends) and CDR big endian, both with options 0.
const CDR_HEADERS: [[u8; 4]; 2] = [[0, 1, 0, 0], [0, 0, 0, 0]];

/// Settings of a [`RecordingWriter`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriterOptions {
    /// A chunk is completed (written, made readable) once its messages reach this many
    /// uncompressed bytes; a larger message makes a chunk of its own.
    pub chunk_size: u64,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions { chunk_size: DEFAULT_CHUNK_SIZE }
    }
}

/// A topic handle returned by [`RecordingWriter::add_topic`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TopicId(u16);

/// What [`RecordingWriter::finish`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordingSummary {
    pub dir: PathBuf,
    pub mcap_path: PathBuf,
    pub message_count: u64,
    pub chunk_count: u64,
    /// Size of the `.mcap` file.
    pub file_bytes: u64,
    /// Smallest and largest log time (0 and 0 without messages).
    pub start_ns: u64,
    pub end_ns: u64,
    /// (topic, message count) in the order the topics were added.
    pub topics: Vec<(String, u64)>,
}

struct TopicState {
    name: String,
    type_name: String,
    schema_text: String,
    channel_id: u16,
    qos: Value,
    committed: u64,
    pending: u64,
    sequence: u32,
}

/// Writes one recording; see the module documentation for the crash-safety contract.
pub struct RecordingWriter {
    dir: PathBuf,
    mcap_path: PathBuf,
    file_name: String,
    mcap: Option<mcap::Writer<CommitSink>>,
    mode: ModeSwitch,
    options: WriterOptions,
    custom_data: BTreeMap<String, String>,
    topics: Vec<TopicState>,
    by_name: HashMap<String, usize>,
    /// Estimated uncompressed bytes of the open chunk (record sizes, exact for messages).
    chunk_bytes: u64,
    chunks_completed: u64,
    committed: TimeSpan,
    pending: TimeSpan,
    failed: bool,
}

impl RecordingWriter {
    /// Starts a recording in directory `path` (created; it must be new or empty) with the
    /// default options.
    pub fn create(path: &Path, info: &RecordingInfo) -> Result<Self> {
        Self::create_with_options(path, info, WriterOptions::default())
    }

    /// Starts a recording with explicit options.
    pub fn create_with_options(path: &Path, info: &RecordingInfo, options: WriterOptions) -> Result<Self> {
        let dir = prepare_directory(path)?;
        let dir_name = dir.file_name().and_then(|n| n.to_str()).map(str::to_owned).ok_or_else(|| {
            RecordError::NotARecording { path: dir.clone(), detail: "the directory name is not UTF-8".into() }
        })?;
        let file_name = format!("{dir_name}_0.mcap");
        let mcap_path = dir.join(&file_name);
        let file = File::options()
            .write(true)
            .create_new(true)
            .open(&mcap_path)
            .map_err(|e| RecordError::io(&mcap_path, e))?;
        let mode = ModeSwitch::default();
        let write_options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("ros2")
            .library(format!("vt-record {}", env!("CARGO_PKG_VERSION")))
            .chunk_size(None)
            .disable_seeking(true)
            // Single-threaded zstd: the same bytes on every machine.
            .compression_threads(0);
        let mcap_writer = write_options
            .create(CommitSink::new(file, mode.clone()))
            .map_err(|e| RecordError::Mcap { path: mcap_path.clone(), source: e })?;
        let custom_data = info.to_metadata();
        let mut writer = RecordingWriter {
            dir,
            mcap_path,
            file_name,
            mcap: Some(mcap_writer),
            mode,
            options: WriterOptions { chunk_size: options.chunk_size.max(1) },
            custom_data,
            topics: Vec::new(),
            by_name: HashMap::new(),
            chunk_bytes: 0,
            chunks_completed: 0,
            committed: TimeSpan::default(),
            pending: TimeSpan::default(),
            failed: false,
        };
        let record = Metadata { name: INFO_METADATA_NAME.to_owned(), metadata: writer.custom_data.clone() };
        writer.with_mcap(|w| w.write_metadata(&record))?;
        writer.commit()?;
        Ok(writer)
    }

    /// Adds a topic (or returns the id it already has). `name` is a fully qualified ROS 2
    /// topic name (`/valvetrack/volume`), `type_name` the ROS 2 type
    /// (`pkg/msg/Name`), `schema_text` its `ros2msg` text with dependencies appended as
    /// rosbag2 does, `qos_yaml` the offered QoS profiles (empty, or a YAML list as
    /// [`crate::qos_yaml`] makes). A second call with another type, or another schema text
    /// for the same type, is an error.
    pub fn add_topic(&mut self, name: &str, type_name: &str, schema_text: &str, qos_yaml: &str) -> Result<TopicId> {
        let bad = |detail: String| RecordError::BadTopic { topic: name.to_owned(), detail };
        if let Some(&index) = self.by_name.get(name) {
            let existing = &self.topics[index];
            if existing.type_name != type_name {
                return Err(RecordError::TopicTypeConflict {
                    topic: name.to_owned(),
                    existing: existing.type_name.clone(),
                    requested: type_name.to_owned(),
                });
            }
            if existing.schema_text != schema_text {
                return Err(bad(format!("added again with a different schema text for {type_name}")));
            }
            return Ok(TopicId(index as u16));
        }
        validate_topic_name(name).map_err(bad)?;
        validate_type_name(type_name).map_err(bad)?;
        if let Some(other) = self.topics.iter().find(|t| t.type_name == type_name && t.schema_text != schema_text) {
            return Err(bad(format!("{type_name} already has another schema text (topic {})", other.name)));
        }
        let qos = parse_qos_yaml(qos_yaml).map_err(bad)?;
        let index = u16::try_from(self.topics.len()).map_err(|_| bad("more than 65535 topics".into()))?;
        let qos_text = qos_yaml.trim().to_owned();
        // rosbag2_storage_mcap writes (and reads) both keys; we compute no type hash.
        let channel_metadata: BTreeMap<String, String> =
            [("offered_qos_profiles".to_owned(), qos_text), ("topic_type_hash".to_owned(), String::new())].into();
        let schema_id = self.with_mcap(|w| w.add_schema(type_name, "ros2msg", schema_text.as_bytes()))?;
        let channel_id = self.with_mcap(|w| w.add_channel(schema_id, name, "cdr", &channel_metadata))?;
        self.chunk_bytes += schema_record_len(type_name, schema_text) + channel_record_len(name, &channel_metadata);
        self.topics.push(TopicState {
            name: name.to_owned(),
            type_name: type_name.to_owned(),
            schema_text: schema_text.to_owned(),
            channel_id,
            qos,
            committed: 0,
            pending: 0,
            sequence: 0,
        });
        self.by_name.insert(name.to_owned(), index as usize);
        Ok(TopicId(index))
    }

    /// Records one message: `cdr` exactly as on the DDS wire (4-byte encapsulation header,
    /// then the CDR body). Completes the chunk when it is full.
    pub fn write(&mut self, topic: TopicId, log_time_ns: u64, publish_time_ns: u64, cdr: &[u8]) -> Result<()> {
        let state = self.topics.get_mut(topic.0 as usize).ok_or(RecordError::UnknownTopic(topic.0))?;
        check_encapsulation(cdr).map_err(|detail| RecordError::BadMessage { topic: state.name.clone(), detail })?;
        let header = MessageHeader {
            channel_id: state.channel_id,
            sequence: state.sequence,
            log_time: log_time_ns,
            publish_time: publish_time_ns,
        };
        state.sequence = state.sequence.wrapping_add(1);
        self.with_mcap(|w| w.write_to_known_channel(&header, cdr))?;
        let state = &mut self.topics[topic.0 as usize];
        state.pending += 1;
        self.pending.add(log_time_ns);
        self.chunk_bytes += message_record_len(cdr.len());
        if self.chunk_bytes >= self.options.chunk_size {
            self.complete_chunk()?;
        }
        Ok(())
    }

    /// Completes the open chunk now (written and readable after a crash), whatever its size.
    /// A recorder whose messages are few and far between calls this at its milestones (a
    /// step's results written, say), since a chunk otherwise waits for `chunk_size` bytes.
    pub fn complete_chunk(&mut self) -> Result<()> {
        if self.chunk_bytes == 0 {
            return Ok(());
        }
        self.commit()?;
        self.chunks_completed += 1;
        Ok(())
    }

    /// Chunks written to the file so far.
    pub fn chunks_completed(&self) -> u64 {
        self.chunks_completed
    }

    /// Messages in the completed chunks, i.e. what a crash now would keep.
    pub fn messages_committed(&self) -> u64 {
        self.committed.message_count
    }

    /// Messages passed to [`Self::write`] so far.
    pub fn messages_written(&self) -> u64 {
        self.committed.message_count + self.pending.message_count
    }

    /// The recording directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The `.mcap` file inside it.
    pub fn mcap_path(&self) -> &Path {
        &self.mcap_path
    }

    /// Writes the last chunk, the summary and the footer, syncs, and writes the final
    /// metadata.yaml.
    pub fn finish(mut self) -> Result<RecordingSummary> {
        self.complete_chunk()?;
        let text = serialized_metadata(&self.file_name, &self.bag_topics(), &self.committed, &self.custom_data);
        let metadata = [("serialized_metadata".to_owned(), text), ("ROS_DISTRO".to_owned(), ROS_DISTRO.to_owned())];
        let record = Metadata { name: ROSBAG2_METADATA_NAME.to_owned(), metadata: metadata.into() };
        self.with_mcap(|w| w.write_metadata(&record))?;
        self.mode.set(SinkMode::Final);
        self.with_mcap(|w| w.finish().map(|_| ()))?;
        let mcap = self.mcap.take().ok_or_else(|| RecordError::WriterFailed { path: self.mcap_path.clone() })?;
        let sink = mcap.into_inner();
        sink.sync().map_err(|e| RecordError::io(&self.mcap_path, e))?;
        self.write_bag_metadata()?;
        Ok(RecordingSummary {
            dir: self.dir.clone(),
            mcap_path: self.mcap_path.clone(),
            message_count: self.committed.message_count,
            chunk_count: self.chunks_completed,
            file_bytes: sink.committed(),
            start_ns: self.committed.start_ns,
            end_ns: self.committed.end_ns,
            topics: self.topics.iter().map(|t| (t.name.clone(), t.committed)).collect(),
        })
    }

    /// Runs `f` on the mcap writer; any failure marks the writer failed for good (the file
    /// then keeps its last committed state).
    fn with_mcap<T>(&mut self, f: impl FnOnce(&mut mcap::Writer<CommitSink>) -> mcap::McapResult<T>) -> Result<T> {
        let path = self.mcap_path.clone();
        if self.failed {
            return Err(RecordError::WriterFailed { path });
        }
        let writer = self.mcap.as_mut().ok_or_else(|| RecordError::WriterFailed { path: path.clone() })?;
        f(writer).map_err(|source| {
            self.failed = true;
            RecordError::Mcap { path, source }
        })
    }

    /// Flushes the mcap writer (ends the open chunk, writes it with an interim footer),
    /// moves the pending counts to committed and rewrites metadata.yaml.
    fn commit(&mut self) -> Result<()> {
        self.with_mcap(|w| w.flush())?;
        self.committed.merge(&self.pending);
        self.pending = TimeSpan::default();
        for topic in &mut self.topics {
            topic.committed += topic.pending;
            topic.pending = 0;
        }
        self.chunk_bytes = 0;
        self.write_bag_metadata()
    }

    fn bag_topics(&self) -> Vec<BagTopic> {
        self.topics
            .iter()
            .map(|t| BagTopic {
                name: t.name.clone(),
                type_name: t.type_name.clone(),
                qos: t.qos.clone(),
                message_count: t.committed,
            })
            .collect()
    }

    fn write_bag_metadata(&self) -> Result<()> {
        let text = bag_metadata_yaml(&self.file_name, &self.bag_topics(), &self.committed, &self.custom_data);
        let path = self.dir.join("metadata.yaml");
        vt_atomic_file::write_bytes(&path, text.as_bytes()).map_err(|e| RecordError::io(&path, e))
    }
}

impl std::fmt::Debug for RecordingWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RecordingWriter")
            .field("mcap_path", &self.mcap_path)
            .field("topics", &self.topics.iter().map(|t| t.name.as_str()).collect::<Vec<_>>())
            .field("chunks_completed", &self.chunks_completed)
            .field("messages_committed", &self.committed.message_count)
            .field("messages_pending", &self.pending.message_count)
            .field("failed", &self.failed)
            .finish()
    }
}

impl Drop for RecordingWriter {
    /// Abandons the open chunk: the file stays as the last completed chunk left it, exactly
    /// as after a crash (the mcap writer's own Drop would write a summary).
    fn drop(&mut self) {
        if let Some(mcap) = self.mcap.take() {
            self.mode.set(SinkMode::Discard);
            drop(mcap.into_inner());
        }
    }
}

/// Creates the directory, or accepts an existing empty one; returns its absolute path.
fn prepare_directory(path: &Path) -> Result<PathBuf> {
    if path.exists() {
        if !path.is_dir() {
            return Err(RecordError::NotARecording {
                path: path.to_owned(),
                detail: "exists and is not a directory".into(),
            });
        }
        let mut entries = fs::read_dir(path).map_err(|e| RecordError::io(path, e))?;
        if entries.next().is_some() {
            return Err(RecordError::NotEmpty { path: path.to_owned() });
        }
    } else {
        fs::create_dir_all(path).map_err(|e| RecordError::io(path, e))?;
    }
    fs::canonicalize(path).map_err(|e| RecordError::io(path, e))
}

fn validate_topic_name(name: &str) -> Result<(), String> {
    if !name.starts_with('/') || name.len() < 2 || name.chars().any(char::is_whitespace) {
        return Err("a topic name is a fully qualified ROS 2 name like /valvetrack/volume".into());
    }
    Ok(())
}

fn validate_type_name(type_name: &str) -> Result<(), String> {
    let parts: Vec<&str> = type_name.split('/').collect();
    if parts.len() != 3 || parts.iter().any(|p| p.is_empty() || p.chars().any(char::is_whitespace)) {
        return Err(format!("type {type_name:?} is not of the form package/msg/Name"));
    }
    Ok(())
}

fn check_encapsulation(cdr: &[u8]) -> Result<(), String> {
    match cdr.get(..4) {
        Some(head) if CDR_HEADERS.iter().any(|h| h == head) => Ok(()),
        Some(head) => Err(format!("the first 4 bytes {head:02x?} are not a CDR encapsulation header (00 01 00 00)")),
        None => Err(format!("{} bytes, shorter than the 4-byte CDR encapsulation header", cdr.len())),
    }
}

/// Opcode and length prefix of every MCAP record.
const RECORD_PREFIX: u64 = 9;

fn message_record_len(data_len: usize) -> u64 {
    RECORD_PREFIX + 2 + 4 + 8 + 8 + data_len as u64
}

fn schema_record_len(name: &str, text: &str) -> u64 {
    RECORD_PREFIX + 2 + 4 + name.len() as u64 + 4 + "ros2msg".len() as u64 + 4 + text.len() as u64
}

fn channel_record_len(topic: &str, metadata: &BTreeMap<String, String>) -> u64 {
    let map: u64 = metadata.iter().map(|(k, v)| 8 + k.len() as u64 + v.len() as u64).sum();
    RECORD_PREFIX + 2 + 2 + 4 + topic.len() as u64 + 4 + "cdr".len() as u64 + 4 + map
}
