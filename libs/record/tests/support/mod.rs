//! Shared helpers of the vt-record integration tests.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::Path;

use vt_record::{RecordingInfo, RecordingSummary, RecordingWriter, TopicId, WriterOptions};

pub const TYPE_A: &str = "test_msgs/msg/Blob";
pub const SCHEMA_A: &str = "uint8[] data\n";
pub const TYPE_B: &str = "test_msgs/msg/Other";
pub const SCHEMA_B: &str = "uint32 value\n";

pub fn info() -> RecordingInfo {
    RecordingInfo {
        software_version: "9.8.7".into(),
        commit: "deadbeef".into(),
        parameters_json: r#"{"x":[1,2]}"#.into(),
        host: "host-7".into(),
        start_time_ns: 1_765_432_100_000_000_001,
        case_ids: vec!["c1".into(), "c2".into()],
        images_included: true,
        extra: BTreeMap::from([("note".to_owned(), "hello: world".to_owned())]),
    }
}

/// Message `i`: CDR little-endian header, then `i` as u32 and `i % 97` bytes of pattern.
pub fn payload(i: u64) -> Vec<u8> {
    let mut v = vec![0, 1, 0, 0];
    v.extend_from_slice(&(i as u32).to_le_bytes());
    v.extend((0..(i % 97)).map(|k| (i * 13 + k) as u8));
    v
}

/// A writer with topics /a (TYPE_A) and /b (TYPE_B).
pub fn writer(dir: &Path, chunk_size: u64) -> (RecordingWriter, TopicId, TopicId) {
    let mut w = RecordingWriter::create_with_options(dir, &info(), WriterOptions { chunk_size }).unwrap();
    let a = w.add_topic("/a", TYPE_A, SCHEMA_A, "").unwrap();
    let b = w.add_topic("/b", TYPE_B, SCHEMA_B, "").unwrap();
    (w, a, b)
}

/// Writes `n` messages with monotonic log times `1000 + 10 i`, /a for even i; returns the
/// summary and the committed message count after each completed chunk.
pub fn write_monotonic(dir: &Path, n: u64, chunk_size: u64) -> (RecordingSummary, Vec<u64>) {
    let (mut w, a, b) = writer(dir, chunk_size);
    let mut committed_after_chunk = Vec::new();
    for i in 0..n {
        let topic = if i % 2 == 0 { a } else { b };
        w.write(topic, 1000 + 10 * i, 999 + 10 * i, &payload(i)).unwrap();
        if w.chunks_completed() as usize > committed_after_chunk.len() {
            committed_after_chunk.push(w.messages_committed());
        }
    }
    let summary = w.finish().unwrap();
    if summary.chunk_count as usize > committed_after_chunk.len() {
        committed_after_chunk.push(summary.message_count);
    }
    (summary, committed_after_chunk)
}
