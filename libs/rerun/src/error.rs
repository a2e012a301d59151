//! The one error type of vt-rerun.

/// Why a run could not be turned into a Rerun stream.
#[derive(Debug, thiserror::Error)]
pub enum RerunError {
    /// The stream could not be opened (file not writable, bad URL, no `rerun` to spawn).
    #[error("opening the Rerun stream ({sink}): {message}")]
    Open { sink: String, message: String },
    /// Logging into the stream failed.
    #[error("logging {entity} to Rerun: {message}")]
    Log { entity: String, message: String },
    /// The stream did not reach its sink in time (a viewer that stopped reading).
    #[error("flushing the Rerun stream: {0}")]
    Flush(String),
    /// A message that is not what its type promises.
    #[error("message on {topic}: {message}")]
    Decode { topic: String, message: String },
    /// A message whose content cannot be shown (a mesh and strain of different sizes, …).
    #[error("{what}: {message}")]
    Content { what: String, message: String },
    #[error(transparent)]
    Record(#[from] vt_record::RecordError),
    #[error(transparent)]
    Audit(#[from] vt_audit::AuditError),
}

impl RerunError {
    pub(crate) fn log(entity: &str, e: impl std::fmt::Display) -> Self {
        RerunError::Log { entity: entity.to_string(), message: e.to_string() }
    }

    pub(crate) fn content(what: &str, message: impl Into<String>) -> Self {
        RerunError::Content { what: what.to_string(), message: message.into() }
    }
}
