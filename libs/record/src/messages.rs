//! The message iterator of a [`Recording`]: a k-way merge of its chunks into log-time order.
//!
//! Blocks (chunks, or messages outside chunks) are taken in order of their earliest log
//! time; a block is loaded as soon as its earliest time is not later than the earliest
//! message waiting, so no later-loaded block can hold an earlier message. Ties are broken
//! by file position, so the order is fully determined by the file.

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::sync::Arc;

use mcap::records::{op, Record};

use crate::error::{RecordError, Result};
use crate::reader::{Block, Recording};
use crate::records::{for_each_chunk_record, parse_checked};

/// One recorded message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordedMessage {
    pub topic: Arc<str>,
    /// Index into [`Recording::topics`].
    pub topic_index: usize,
    pub sequence: u32,
    pub log_time_ns: u64,
    pub publish_time_ns: u64,
    /// The message bytes as recorded (CDR encapsulation header + body).
    pub data: Vec<u8>,
}

/// Heap entry: ordered by (log time, block position in the file, position in the block).
struct Waiting {
    key: (u64, usize, usize),
    message: RecordedMessage,
}

impl PartialEq for Waiting {
    fn eq(&self, other: &Self) -> bool {
        self.key == other.key
    }
}
impl Eq for Waiting {}
impl PartialOrd for Waiting {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Waiting {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.key.cmp(&other.key)
    }
}

/// Iterator over the messages of a [`Recording`] in log-time order.
pub struct Messages<'a> {
    recording: &'a Recording,
    file: Option<File>,
    /// Block indices (file order) sorted by earliest log time.
    order: Vec<usize>,
    next: usize,
    heap: BinaryHeap<Reverse<Waiting>>,
    failed: bool,
}

impl<'a> Messages<'a> {
    pub(crate) fn new(recording: &'a Recording) -> Self {
        let mut order: Vec<usize> = (0..recording.blocks.len()).collect();
        order.sort_by_key(|&i| (recording.blocks[i].start_ns, i));
        Messages { recording, file: None, order, next: 0, heap: BinaryHeap::new(), failed: false }
    }

    fn load(&mut self, block_index: usize) -> Result<()> {
        let recording = self.recording;
        let path = &recording.mcap_path;
        let block: Block = recording.blocks[block_index];
        let corrupt = |detail: String| RecordError::corrupt(path, block.offset, detail);
        // body_len was bounded by the reader's record limit when the file was opened.
        let end = block.offset + 9 + block.body_len;
        let record: std::borrow::Cow<[u8]> = match &recording.bytes {
            Some(bytes) => {
                let range = (usize::try_from(block.offset).ok(), usize::try_from(end).ok());
                match range {
                    (Some(start), Some(end)) if end <= bytes.len() => bytes[start..end].into(),
                    _ => return Err(corrupt("the record lies beyond the end of the bytes".into())),
                }
            }
            None => {
                if self.file.is_none() {
                    self.file = Some(File::open(path).map_err(|e| RecordError::io(path, e))?);
                }
                let Some(file) = self.file.as_mut() else { return Ok(()) };
                let mut record = vec![0u8; 9 + block.body_len as usize];
                file.seek(SeekFrom::Start(block.offset)).map_err(|e| RecordError::io(path, e))?;
                file.read_exact(&mut record).map_err(|e| RecordError::io(path, e))?;
                record.into()
            }
        };
        if record[0] != block.opcode || record[1..9] != block.body_len.to_le_bytes() {
            return Err(corrupt("the record changed since the recording was opened".into()));
        }
        let body = &record[9..];
        let mut position = 0usize;
        let mut push = |rec: Record<'_>, heap: &mut BinaryHeap<Reverse<Waiting>>| -> std::result::Result<(), String> {
            if let Record::Message { header, data } = rec {
                let topic_index = *recording
                    .channel_topic
                    .get(&header.channel_id)
                    .ok_or_else(|| format!("message on unknown channel {}", header.channel_id))?;
                let message = RecordedMessage {
                    topic: recording.topic_names[topic_index].clone(),
                    topic_index,
                    sequence: header.sequence,
                    log_time_ns: header.log_time,
                    publish_time_ns: header.publish_time,
                    data: data.into_owned(),
                };
                heap.push(Reverse(Waiting { key: (header.log_time, block_index, position), message }));
                position += 1;
            }
            Ok(())
        };
        let heap = &mut self.heap;
        if block.opcode == op::CHUNK {
            for_each_chunk_record(body, |opcode, inner| {
                if opcode == op::MESSAGE {
                    push(parse_checked(opcode, inner)?, heap)?;
                }
                Ok(())
            })
            .map_err(corrupt)?;
        } else {
            push(parse_checked(block.opcode, body).map_err(corrupt)?, heap).map_err(corrupt)?;
        }
        Ok(())
    }
}

impl Iterator for Messages<'_> {
    type Item = Result<RecordedMessage>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed {
            return None;
        }
        loop {
            let due = self.order.get(self.next).copied().filter(|&b| {
                let start = self.recording.blocks[b].start_ns;
                self.heap.peek().is_none_or(|w| start <= w.0.key.0)
            });
            match due {
                Some(block) => {
                    self.next += 1;
                    if let Err(e) = self.load(block) {
                        self.failed = true;
                        return Some(Err(e));
                    }
                }
                None => return self.heap.pop().map(|w| Ok(w.0.message)),
            }
        }
    }
}
