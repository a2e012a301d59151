//! The one error type of vt-audit: what stops a recording from being written or read at
//! all. A mismatch found by the audit is not an error: it is a verdict in the [`crate::AuditReport`].

/// Why recording or auditing could not proceed.
#[derive(Debug, thiserror::Error)]
pub enum AuditError {
    #[error(transparent)]
    Record(#[from] vt_record::RecordError),
    #[error(transparent)]
    Msg(#[from] vt_msgs::MsgError),
    /// A message that is not what its recorded type promises.
    #[error("message on {topic}: {message}")]
    Decode { topic: String, message: String },
    /// A role of vt-graph's message log that has no recorded topic.
    #[error("message role `{0}` has no recorded topic (vt-audit's topics table)")]
    UnknownRole(String),
    /// A recording without a single case message.
    #[error("{0}: the recording holds no valvetrack case messages")]
    NoCaseMessages(String),
    /// The audit's temporary directory for the report step.
    #[error("temporary directory for the report step: {0}")]
    TempDir(std::io::Error),
    /// Something that cannot happen with well-formed values (a serialisation of our own types).
    #[error("internal: {0}")]
    Internal(String),
}
