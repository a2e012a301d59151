//! Whole runs into a stream: a recording (`valvetrack view`) or an in-process run's message
//! log (`valvetrack run --in-process --rerun`), message by message in their order.

use std::path::Path;

use vt_record::Recording;

use crate::{open, LogSummary, RerunError, RerunSink, RunLogger};

/// Logs every message of the recording at `path` (its directory or `.mcap`) in log-time order
/// into a new stream to `sink`, named after the recording's cases.
pub fn view_recording(path: &Path, sink: &RerunSink) -> Result<LogSummary, RerunError> {
    let recording = Recording::open(path)?;
    let name = recording.info().map(|i| i.case_ids.join(", ")).unwrap_or_default();
    let mut logger = RunLogger::new(open(sink, &name)?)?;
    for message in recording.messages() {
        let message = message?;
        let type_name = &recording.topics()[message.topic_index].type_name;
        logger.log_cdr(&message.topic, type_name, &message.data)?;
    }
    logger.finish()
}

/// Logs vt-graph's in-process message log ((role, CDR) in the order made) into a new stream
/// to `sink` named `name`.
pub fn log_message_log(log: &[(String, Vec<u8>)], sink: &RerunSink, name: &str) -> Result<LogSummary, RerunError> {
    let mut logger = RunLogger::new(open(sink, name)?)?;
    for (role, bytes) in log {
        let topic = vt_audit::topic_for_role(role).ok_or_else(|| vt_audit::AuditError::UnknownRole(role.clone()))?;
        logger.log_cdr(topic.relative_name, topic.type_name, bytes)?;
    }
    logger.finish()
}
