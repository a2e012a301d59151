//! Recording a run: its messages (CDR as on the wire) under the graph's topic names, with
//! `ros2msg` schemas from vt-msgs, each topic's QoS, and the run's [`RecordingInfo`].

use std::collections::HashMap;
use std::path::Path;

use vt_record::{RecordingInfo, RecordingSummary, RecordingWriter, TopicId};

use crate::marker::decode_marker;
use crate::message::CaseMsg;
use crate::topics::{topic_for_name, topic_for_role};
use crate::AuditError;

/// The commit the software was built from (`git rev-parse HEAD` at build time, or "unknown").
pub const COMMIT: &str = env!("VT_GIT_COMMIT");

/// The name of this machine (the kernel's hostname; "unknown" where it cannot be read).
pub fn host_name() -> String {
    ["/proc/sys/kernel/hostname", "/etc/hostname"]
        .iter()
        .filter_map(|path| std::fs::read_to_string(path).ok())
        .map(|s| s.trim().to_string())
        .find(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".to_string())
}

/// The [`RecordingInfo`] of a run started at `start_time_ns` (Unix epoch) on this machine
/// with these canonical parameters and cases; volumes are recorded.
pub fn run_info(parameters_json: &str, case_ids: &[String], start_time_ns: u64) -> RecordingInfo {
    RecordingInfo {
        software_version: vt_graph::VERSION.to_string(),
        commit: COMMIT.to_string(),
        parameters_json: parameters_json.to_string(),
        host: host_name(),
        start_time_ns,
        case_ids: case_ids.to_vec(),
        images_included: true,
        extra: Default::default(),
    }
}

/// Writes a recording into the new (or empty) directory `dir`: every message, in the order
/// given, under its topic name (an absolute ROS name), with its type's `ros2msg` schema and
/// the QoS of the topic ([`topic_for_name`]; none for a topic outside the case topics).
/// Publish time is the log time.
pub fn record_messages<T, N, B>(
    dir: &Path,
    info: &RecordingInfo,
    messages: impl IntoIterator<Item = (T, N, u64, B)>,
) -> Result<RecordingSummary, AuditError>
where
    T: AsRef<str>,
    N: AsRef<str>,
    B: AsRef<[u8]>,
{
    let mut writer = RecordingWriter::create(dir, info)?;
    let mut ids: HashMap<String, TopicId> = HashMap::new();
    for (topic, type_name, log_time_ns, cdr) in messages {
        let (topic, type_name) = (topic.as_ref(), type_name.as_ref());
        let id = match ids.get(topic) {
            Some(id) => *id,
            None => {
                let schema = vt_msgs::schema::ros2msg_schema(type_name)?;
                let qos = topic_for_name(topic).map(|t| t.delivery.qos_yaml()).unwrap_or_default();
                let id = writer.add_topic(topic, type_name, &schema, &qos)?;
                ids.insert(topic.to_string(), id);
                id
            }
        };
        writer.write(id, log_time_ns, log_time_ns, cdr.as_ref())?;
    }
    Ok(writer.finish()?)
}

/// One message of a run ready for [`record_messages`].
pub type RecordItem<'a> = (String, &'static str, u64, &'a [u8]);

/// Whether `topic` (absolute) carries an image or label volume of a case
/// ([`RecordedTopic::is_image`](crate::RecordedTopic)): what a recording without images leaves out.
pub fn is_image_topic(topic: &str) -> bool {
    topic_for_name(topic).is_some_and(|t| t.is_image)
}

/// The items without the image and label volumes, for a recording made with `--no-images`
/// (whose [`RecordingInfo::images_included`] is then false): meshes, transforms and results only.
pub fn without_images(items: Vec<RecordItem<'_>>) -> Vec<RecordItem<'_>> {
    items.into_iter().filter(|(topic, ..)| !is_image_topic(topic)).collect()
}

/// vt-graph's in-process message log as recording items in `namespace` (`/vt` for a
/// single case): topic from [`topic_for_role`], log time from the message's header stamp,
/// made strictly increasing (one nanosecond past the previous message where the clock did
/// not move on) so the recording's log-time order is the order the messages were made.
pub fn in_process_messages<'a>(
    log: &'a [(String, Vec<u8>)],
    namespace: &str,
) -> Result<Vec<RecordItem<'a>>, AuditError> {
    let mut items = Vec::with_capacity(log.len());
    let mut last = 0u64;
    for (role, bytes) in log {
        let topic = topic_for_role(role).ok_or_else(|| AuditError::UnknownRole(role.clone()))?;
        let name = topic.name_in(namespace);
        let stamp = match CaseMsg::decode(&name, topic.type_name, bytes)? {
            Some(message) => message.header().header.stamp.as_nanos(),
            None if topic.role == vt_graph::roles::STRAIN_MARKER => {
                decode_marker(&name, bytes)?.header.stamp.as_nanos()
            }
            None => return Err(AuditError::Internal(format!("{} is not a case message type", topic.type_name))),
        };
        let log_time = if items.is_empty() { stamp } else { stamp.max(last + 1) };
        last = log_time;
        items.push((name, topic.type_name, log_time, bytes.as_slice()));
    }
    Ok(items)
}
