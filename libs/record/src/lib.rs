//! rosbag2-compatible recordings of already serialised ROS 2 messages, without DDS.
//!
//! A recording is a directory with `metadata.yaml` (rosbag2 version 9) and one MCAP file
//! `<dirname>_0.mcap`: header profile `ros2`, one `ros2msg` schema per type (the .msg text
//! with its dependencies appended, as rosbag2 stores it), one `cdr` channel per topic, the
//! messages exactly as on the DDS wire (CDR encapsulation header + body) in zstd chunks
//! with message indexes, a `valvetrack` metadata record ([`RecordingInfo`]), a `rosbag2`
//! metadata record, and the summary. Third-party readers open it: the Python `mcap` +
//! `mcap-ros2-support` packages and `rosbags` (tests/interop/test_recording.py).
//!
//! [`RecordingWriter`] is crash safe: after every completed chunk the file on disk is a
//! valid MCAP file (with an interim footer) and metadata.yaml matches it, so a recorder
//! killed with SIGKILL leaves a recording every reader opens, holding every completed
//! chunk. [`Recording`] reads a recording (directory or `.mcap`) with linear reading, so
//! unfinished and torn files read up to their last complete chunk, and damage is a typed
//! error naming the file and byte offset.

mod bag_metadata;
mod error;
mod info;
mod messages;
mod reader;
mod records;
mod sink;
mod writer;

pub use bag_metadata::{
    qos_yaml, QosDurability, QosHistory, QosProfile, QosReliability, BAG_METADATA_VERSION, ROS_DISTRO,
};
pub use error::{RecordError, Result};
pub use info::{RecordingInfo, TopicInfo, EXTRA_KEY_PREFIX, INFO_METADATA_NAME};
pub use messages::{Messages, RecordedMessage};
pub use reader::{Recording, Truncation, TruncationReason};
pub use records::{MAX_CHUNK_UNCOMPRESSED_BYTES, MAX_RECORD_BYTES};
pub use writer::{
    RecordingSummary, RecordingWriter, TopicId, WriterOptions, DEFAULT_CHUNK_SIZE, ROSBAG2_METADATA_NAME,
};

/// The line rosbag2 puts between a message definition and each of its dependencies
/// (followed by `MSG: pkg/Name`).
pub const SCHEMA_SEPARATOR: &str = "================================================================================";
