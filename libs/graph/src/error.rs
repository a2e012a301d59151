//! The one error type of vt-graph. A malformed message names the message type, the field
//! (a path such as `segmentation.data` for nested messages) and what was wrong.

/// Why a graph step could not run (a failed pipeline step is not an error: it travels in
/// the message's `outcome`).
#[derive(Debug, thiserror::Error)]
pub enum GraphError {
    /// A message that cannot be what its type promises (it came from the network).
    #[error("malformed {message_type}: field `{field}`: {problem}")]
    Malformed { message_type: &'static str, field: String, problem: String },
    /// Messages that are each well formed but do not belong together.
    #[error("inconsistent inputs: {0}")]
    Inconsistent(String),
    /// A value the message format cannot hold (e.g. a grid over 2³² voxels per axis).
    #[error("cannot represent {what} as a message: {problem}")]
    Unrepresentable { what: &'static str, problem: String },
    /// The case's `medial_surface` file cannot be read (ingest reads it; `run_case` would
    /// record the same problem as a `medial` error).
    #[error("{}: the case's medial_surface cannot be read: {message}", path.display())]
    ImportedSurface { path: std::path::PathBuf, message: String },
    /// What `run_case` treats as fatal (unreadable case, failed direct registration, outputs).
    #[error(transparent)]
    Pipeline(Box<vt_pipeline::PipelineError>),
    #[error(transparent)]
    Msg(#[from] vt_msgs::MsgError),
}

impl From<vt_pipeline::PipelineError> for GraphError {
    fn from(e: vt_pipeline::PipelineError) -> Self {
        GraphError::Pipeline(Box::new(e))
    }
}

impl GraphError {
    /// A malformed-field error of message type `T`.
    pub(crate) fn malformed<T: vt_msgs::RosMessage>(field: impl Into<String>, problem: impl Into<String>) -> Self {
        GraphError::Malformed { message_type: T::TYPE_NAME, field: field.into(), problem: problem.into() }
    }

    /// The same error seen from the enclosing message `T` whose field `field` held the inner one.
    pub(crate) fn within<T: vt_msgs::RosMessage>(self, field: &str) -> Self {
        match self {
            GraphError::Malformed { field: inner, problem, .. } => {
                GraphError::Malformed { message_type: T::TYPE_NAME, field: format!("{field}.{inner}"), problem }
            }
            other => other,
        }
    }
}
