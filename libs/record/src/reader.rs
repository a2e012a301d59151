//! [`Recording`]: opens a recording (its directory or its `.mcap` file) by reading the file
//! from start to end with mcap's linear reader, so a file without summary (a recorder that
//! was killed) reads as well as a finished one.
//!
//! `open` reads every record once: the `valvetrack` info, schemas and channels (topics),
//! and for every chunk its message count and earliest log time, which the message iterator
//! uses to merge chunks into log-time order. A file that ends inside a record is read up to
//! the last complete record (so up to its last complete chunk) and reported by
//! [`Recording::truncated`]; anything else that does not parse is a [`RecordError::Corrupt`]
//! naming the file and byte offset. Every size read from the file is bounded
//! ([`MAX_RECORD_BYTES`], [`MAX_CHUNK_UNCOMPRESSED_BYTES`]) and data is fed to the reader in
//! steps of at most 1 MiB, so a forged length can never allocate more than the file holds.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::records::{op, Channel, Footer, Record};
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::McapError;

use crate::error::{RecordError, Result};
use crate::info::{RecordingInfo, TopicInfo, INFO_METADATA_NAME};
use crate::messages::Messages;
use crate::records::{for_each_chunk_record, is_parsed, parse_checked, MAX_RECORD_BYTES};

/// Largest metadata.yaml the reader reads.
const MAX_BAG_METADATA_BYTES: u64 = 16 << 20;

/// Bytes handed to mcap's linear reader per read.
const READ_STEP: usize = 1 << 20;

/// Why a recording is not complete.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TruncationReason {
    /// The file ends with the writer's interim footer (no summary section): the recorder
    /// stopped (crash, kill, drop) after its last completed chunk. Also any MCAP file
    /// written without summary.
    Unfinished,
    /// The file ends between two records, before any footer.
    EndsBetweenRecords,
    /// The file ends inside a record (a torn write); that record is ignored.
    TornRecord,
}

/// Where the readable part of an incomplete recording ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Truncation {
    /// Byte offset in the `.mcap` file just after the last complete data record.
    pub offset: u64,
    /// Size of the `.mcap` file.
    pub file_bytes: u64,
    pub reason: TruncationReason,
}

/// A chunk, or a message outside chunks, with what the iterator needs to load it again.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Block {
    pub opcode: u8,
    /// Offset of the record (its opcode byte) and length of its body.
    pub offset: u64,
    pub body_len: u64,
    /// Earliest log time of its messages.
    pub start_ns: u64,
}

/// An opened recording.
#[derive(Debug)]
pub struct Recording {
    pub(crate) mcap_path: PathBuf,
    /// The file's bytes when the recording was opened from memory ([`Recording::from_bytes`]).
    pub(crate) bytes: Option<Arc<[u8]>>,
    dir: Option<PathBuf>,
    profile: String,
    info: Option<RecordingInfo>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    pub(crate) topics: Vec<TopicInfo>,
    pub(crate) topic_names: Vec<Arc<str>>,
    pub(crate) channel_topic: HashMap<u16, usize>,
    pub(crate) blocks: Vec<Block>,
    truncation: Option<Truncation>,
    message_count: u64,
}

impl Recording {
    /// Opens a recording directory (through its metadata.yaml, or its one `.mcap` file) or
    /// an `.mcap` file.
    pub fn open(path: &Path) -> Result<Recording> {
        let (mcap_path, dir) = resolve(path)?;
        let mut file = File::open(&mcap_path).map_err(|e| RecordError::io(&mcap_path, e))?;
        let file_bytes = file.metadata().map_err(|e| RecordError::io(&mcap_path, e))?.len();
        Scan::run(mcap_path, dir, &mut file, file_bytes, None)
    }

    /// Opens the bytes of an `.mcap` file held in memory (tests, fuzzing); `name` is what
    /// error messages name. Reading is the same as [`Recording::open`]'s.
    pub fn from_bytes(bytes: impl Into<Arc<[u8]>>, name: &Path) -> Result<Recording> {
        let bytes: Arc<[u8]> = bytes.into();
        let mut reader: &[u8] = &bytes;
        Scan::run(name.to_owned(), None, &mut reader, bytes.len() as u64, Some(bytes.clone()))
    }

    /// The `valvetrack` metadata record, if the file has one.
    pub fn info(&self) -> Option<&RecordingInfo> {
        self.info.as_ref()
    }

    /// Every Metadata record by name (the last one wins for a repeated name).
    pub fn metadata(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata.get(name)
    }

    /// The topics, in the order their channels appear in the file.
    pub fn topics(&self) -> &[TopicInfo] {
        &self.topics
    }

    /// The MCAP header profile (`ros2` for our recordings).
    pub fn profile(&self) -> &str {
        &self.profile
    }

    /// Messages in the readable part of the file.
    pub fn message_count(&self) -> u64 {
        self.message_count
    }

    /// `Some` when the recording did not finish: where its readable part ends, and why.
    pub fn truncated(&self) -> Option<&Truncation> {
        self.truncation.as_ref()
    }

    /// The `.mcap` file read.
    pub fn mcap_path(&self) -> &Path {
        &self.mcap_path
    }

    /// The recording directory, when one was opened.
    pub fn dir(&self) -> Option<&Path> {
        self.dir.as_deref()
    }

    /// All messages in log-time order (ties in file order). Each chunk is read again from
    /// the file when the merge reaches its start time, so memory stays at the chunks whose
    /// time ranges overlap.
    pub fn messages(&self) -> Messages<'_> {
        Messages::new(self)
    }
}

/// Finds the `.mcap` file of a directory or file path.
fn resolve(path: &Path) -> Result<(PathBuf, Option<PathBuf>)> {
    if path.is_file() {
        return Ok((path.to_owned(), None));
    }
    if !path.is_dir() {
        return Err(RecordError::NotARecording { path: path.to_owned(), detail: "no such file or directory".into() });
    }
    let metadata_path = path.join("metadata.yaml");
    if metadata_path.is_file() {
        let name = file_from_bag_metadata(&metadata_path)?;
        let relative = Path::new(&name);
        if relative.is_absolute() || relative.components().any(|c| matches!(c, std::path::Component::ParentDir)) {
            return Err(RecordError::NotARecording {
                path: metadata_path,
                detail: format!("relative_file_paths entry {name:?} leaves the recording directory"),
            });
        }
        let mcap_path = path.join(&name);
        if !mcap_path.is_file() {
            return Err(RecordError::NotARecording {
                path: path.to_owned(),
                detail: format!("metadata.yaml names {name}, which is not in the directory"),
            });
        }
        return Ok((mcap_path, Some(path.to_owned())));
    }
    let entries = std::fs::read_dir(path).map_err(|e| RecordError::io(path, e))?;
    let mut found: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    found.sort();
    match found.len() {
        1 => Ok((found.remove(0), Some(path.to_owned()))),
        n => Err(RecordError::NotARecording {
            path: path.to_owned(),
            detail: format!("no metadata.yaml and {n} .mcap files (need exactly one)"),
        }),
    }
}

/// The one file listed in a metadata.yaml.
fn file_from_bag_metadata(path: &Path) -> Result<String> {
    let not = |detail: String| RecordError::NotARecording { path: path.to_owned(), detail };
    let size = std::fs::metadata(path).map_err(|e| RecordError::io(path, e))?.len();
    if size > MAX_BAG_METADATA_BYTES {
        return Err(not(format!("{size} bytes, over the {MAX_BAG_METADATA_BYTES}-byte limit")));
    }
    let text = std::fs::read_to_string(path).map_err(|e| RecordError::io(path, e))?;
    let doc: serde_yaml::Value = serde_yaml::from_str(&text).map_err(|e| not(format!("not YAML: {e}")))?;
    let files = doc["rosbag2_bagfile_information"]["relative_file_paths"]
        .as_sequence()
        .ok_or_else(|| not("no rosbag2_bagfile_information.relative_file_paths list".into()))?;
    match files.as_slice() {
        [one] => one.as_str().map(str::to_owned).ok_or_else(|| not("relative_file_paths holds a non-string".into())),
        many => Err(not(format!("{} files listed; only single-file recordings are supported", many.len()))),
    }
}

/// State of the one pass over the file.
struct Scan {
    path: PathBuf,
    schemas: HashMap<u16, (String, String, String)>,
    channel_topic: HashMap<u16, usize>,
    topic_index: HashMap<(String, String), usize>,
    topics: Vec<TopicInfo>,
    blocks: Vec<Block>,
    info: Option<RecordingInfo>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    profile: Option<String>,
    data_end_at: Option<u64>,
    footer: Option<Footer>,
    message_count: u64,
}

impl Scan {
    fn run(
        path: PathBuf,
        dir: Option<PathBuf>,
        file: &mut dyn Read,
        file_bytes: u64,
        bytes: Option<Arc<[u8]>>,
    ) -> Result<Recording> {
        let mut scan = Scan {
            path: path.clone(),
            schemas: HashMap::new(),
            channel_topic: HashMap::new(),
            topic_index: HashMap::new(),
            topics: Vec::new(),
            blocks: Vec::new(),
            info: None,
            metadata: BTreeMap::new(),
            profile: None,
            data_end_at: None,
            footer: None,
            message_count: 0,
        };
        let options = LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_record_length_limit(MAX_RECORD_BYTES);
        let mut reader = LinearReader::new_with_options(options);
        let mut fed: u64 = 0;
        // The magic is 8 bytes; each record is opcode + u64 length + body.
        let mut record_start: u64 = mcap::MAGIC.len() as u64;
        let mut truncation = None;
        while let Some(event) = reader.next_event() {
            match event {
                Ok(LinearReadEvent::ReadRequest(need)) => {
                    let step = need.clamp(1, READ_STEP);
                    let got = file.read(reader.insert(step)).map_err(|e| RecordError::io(&path, e))?;
                    reader.notify_read(got);
                    fed += got as u64;
                }
                Ok(LinearReadEvent::Record { data, opcode }) => {
                    let body_len = data.len() as u64;
                    scan.record(opcode, data, record_start)?;
                    record_start += 9 + body_len;
                }
                Err(McapError::UnexpectedEof) if scan.profile.is_some() => {
                    let reason = if fed == record_start {
                        TruncationReason::EndsBetweenRecords
                    } else {
                        TruncationReason::TornRecord
                    };
                    truncation = Some(Truncation { offset: record_start, file_bytes, reason });
                    break;
                }
                Err(McapError::UnexpectedEof) => {
                    return Err(RecordError::corrupt(&path, fed, "the file ends before its MCAP header"));
                }
                Err(McapError::BadMagic) if scan.profile.is_none() => {
                    return Err(RecordError::corrupt(&path, 0, "not an MCAP file (bad magic)"));
                }
                Err(e) => return Err(RecordError::corrupt(&path, record_start, e.to_string())),
            }
        }
        if truncation.is_none() && scan.footer.is_some_and(|f| f.summary_start == 0) {
            let offset = scan.data_end_at.unwrap_or(record_start);
            truncation = Some(Truncation { offset, file_bytes, reason: TruncationReason::Unfinished });
        }
        let topic_names = scan.topics.iter().map(|t| Arc::from(t.name.as_str())).collect();
        Ok(Recording {
            mcap_path: path,
            bytes,
            dir,
            profile: scan.profile.unwrap_or_default(),
            info: scan.info,
            metadata: scan.metadata,
            topics: scan.topics,
            topic_names,
            channel_topic: scan.channel_topic,
            blocks: scan.blocks,
            truncation,
            message_count: scan.message_count,
        })
    }

    /// Takes in one top-level record that starts at `offset`.
    fn record(&mut self, opcode: u8, body: &[u8], offset: u64) -> Result<()> {
        let path = self.path.clone();
        let corrupt = |detail: String| RecordError::corrupt(&path, offset, detail);
        if self.profile.is_none() && opcode != op::HEADER {
            return Err(corrupt(format!("the first record is 0x{opcode:02x}, not a header")));
        }
        if opcode == op::FOOTER {
            if let Record::Footer(footer) = parse_checked(opcode, body).map_err(corrupt)? {
                self.footer = Some(footer);
            }
            return Ok(());
        }
        // The summary section repeats what the data section holds.
        if self.data_end_at.is_some() || !is_parsed(opcode) {
            return Ok(());
        }
        let record = parse_checked(opcode, body).map_err(corrupt)?;
        match record {
            Record::Header(header) => self.profile = Some(header.profile),
            Record::DataEnd(_) => self.data_end_at = Some(offset),
            Record::Metadata(m) => {
                if m.name == INFO_METADATA_NAME {
                    let info = RecordingInfo::from_metadata(&m.metadata)
                        .map_err(|e| corrupt(format!("metadata record {INFO_METADATA_NAME}: {e}")))?;
                    self.info = Some(info);
                }
                self.metadata.insert(m.name, m.metadata);
            }
            Record::Chunk { .. } => {
                let start = self.chunk(body).map_err(corrupt)?;
                if let Some(start_ns) = start {
                    self.blocks.push(Block { opcode, offset, body_len: body.len() as u64, start_ns });
                }
            }
            other => {
                if let Some(log_time) = self.inner(other).map_err(corrupt)? {
                    self.blocks.push(Block { opcode, offset, body_len: body.len() as u64, start_ns: log_time });
                }
            }
        }
        Ok(())
    }

    /// Reads a chunk's records; returns the earliest log time of its messages, if any.
    fn chunk(&mut self, chunk_body: &[u8]) -> std::result::Result<Option<u64>, String> {
        let mut earliest: Option<u64> = None;
        for_each_chunk_record(chunk_body, |opcode, body| {
            if !is_parsed(opcode) {
                return Ok(());
            }
            let record = parse_checked(opcode, body)?;
            if let Some(t) = self.inner(record)? {
                earliest = Some(earliest.map_or(t, |e| e.min(t)));
            }
            Ok(())
        })?;
        Ok(earliest)
    }

    /// Takes in a schema, channel or message (in a chunk or not); returns a message's log time.
    fn inner(&mut self, record: Record<'_>) -> std::result::Result<Option<u64>, String> {
        match record {
            Record::Schema { header, data } => {
                if header.id == 0 {
                    return Err("schema id 0 is reserved".into());
                }
                let text = String::from_utf8_lossy(&data).into_owned();
                self.schemas.insert(header.id, (header.name, header.encoding, text));
                Ok(None)
            }
            Record::Channel(channel) => {
                self.channel(channel)?;
                Ok(None)
            }
            Record::Message { header, .. } => {
                let topic = *self
                    .channel_topic
                    .get(&header.channel_id)
                    .ok_or_else(|| format!("message on channel {} that was never defined", header.channel_id))?;
                self.topics[topic].message_count += 1;
                self.message_count += 1;
                Ok(Some(header.log_time))
            }
            _ => Ok(None),
        }
    }

    fn channel(&mut self, channel: Channel) -> std::result::Result<(), String> {
        let (type_name, schema_encoding, schema_text) = if channel.schema_id == 0 {
            (String::new(), String::new(), String::new())
        } else {
            self.schemas.get(&channel.schema_id).cloned().ok_or_else(|| {
                format!("channel {} uses schema {} that was never defined", channel.topic, channel.schema_id)
            })?
        };
        let key = (channel.topic.clone(), type_name.clone());
        let index = match self.topic_index.get(&key) {
            Some(&i) => i,
            None => {
                self.topics.push(TopicInfo {
                    name: channel.topic.clone(),
                    type_name,
                    schema_text,
                    schema_encoding,
                    message_encoding: channel.message_encoding.clone(),
                    qos_yaml: channel.metadata.get("offered_qos_profiles").cloned().unwrap_or_default(),
                    message_count: 0,
                });
                self.topic_index.insert(key, self.topics.len() - 1);
                self.topics.len() - 1
            }
        };
        self.channel_topic.insert(channel.id, index);
        Ok(())
    }
}
