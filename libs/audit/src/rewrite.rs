//! A modified copy of a recording (same topics, schemas, QoS, times and metadata; each
//! message's bytes passed through a function): how tests make a damaged or forged
//! recording, and how a user strips or repairs one.

use std::path::Path;

use vt_record::{Recording, RecordingSummary, RecordingWriter};

use crate::AuditError;

/// Writes into the new directory `dst` a copy of the recording at `src` in which every
/// message's CDR went through `edit(topic, type_name, bytes)` (which may change it in place).
pub fn rewrite_recording(
    src: &Path,
    dst: &Path,
    mut edit: impl FnMut(&str, &str, &mut Vec<u8>) -> Result<(), AuditError>,
) -> Result<RecordingSummary, AuditError> {
    let recording = Recording::open(src)?;
    let info = recording.info().cloned().unwrap_or_default();
    let mut writer = RecordingWriter::create(dst, &info)?;
    let mut ids = Vec::with_capacity(recording.topics().len());
    for t in recording.topics() {
        ids.push(writer.add_topic(&t.name, &t.type_name, &t.schema_text, &t.qos_yaml)?);
    }
    for message in recording.messages() {
        let mut message = message?;
        let topic = &recording.topics()[message.topic_index];
        edit(&message.topic, &topic.type_name, &mut message.data)?;
        writer.write(ids[message.topic_index], message.log_time_ns, message.publish_time_ns, &message.data)?;
    }
    Ok(writer.finish()?)
}
