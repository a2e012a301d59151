//! The one error type of vt-record: every variant names the file (and, for a damaged
//! file, the byte offset) or the topic it is about.

use std::path::PathBuf;

/// What went wrong writing or reading a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// An I/O call on `path` failed.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// `RecordingWriter::create` was pointed at a directory that already has files.
    #[error("{path}: the directory is not empty; a recording goes into a new or empty directory")]
    NotEmpty { path: PathBuf },
    /// The path is neither a recording directory nor an `.mcap` file.
    #[error("{path}: not a recording ({detail})")]
    NotARecording { path: PathBuf, detail: String },
    /// The file is damaged at `offset` (bad magic, a record that does not parse, a failed
    /// CRC, a size over the reader's limits).
    #[error("{path}: corrupt at byte {offset}: {detail}")]
    Corrupt { path: PathBuf, offset: u64, detail: String },
    /// The mcap writer failed on `path`.
    #[error("{path}: writing MCAP: {source}")]
    Mcap {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },
    /// A topic was added again with another message type.
    #[error("topic {topic}: already recorded as {existing}, cannot add it as {requested}")]
    TopicTypeConflict { topic: String, existing: String, requested: String },
    /// A topic name, type name or QoS text is not acceptable.
    #[error("topic {topic}: {detail}")]
    BadTopic { topic: String, detail: String },
    /// A `TopicId` that this writer did not hand out.
    #[error("topic id {0} was not returned by this writer's add_topic")]
    UnknownTopic(u16),
    /// The message bytes do not start with a CDR encapsulation header.
    #[error("message on {topic}: {detail}")]
    BadMessage { topic: String, detail: String },
    /// The writer failed earlier (I/O error); the recording is in its crash state.
    #[error("{path}: the writer failed earlier; the file keeps its last completed chunk")]
    WriterFailed { path: PathBuf },
}

impl RecordError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        RecordError::Io { path: path.into(), source }
    }

    pub(crate) fn corrupt(path: impl Into<PathBuf>, offset: u64, detail: impl Into<String>) -> Self {
        RecordError::Corrupt { path: path.into(), offset, detail: detail.into() }
    }
}

/// Result alias of this crate.
pub type Result<T, E = RecordError> = std::result::Result<T, E>;
