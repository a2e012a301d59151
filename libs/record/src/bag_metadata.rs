//! rosbag2's `metadata.yaml` (version 9, the Jazzy layout) and the QoS profile text.
//!
//! rosbag2's own decoder (`rosbag2_storage/yaml.hpp`) calls `as<T>()` on every field of the
//! version it reads, so for version 9 all of these must be present even where readers like
//! rosbags would not care: `compression_format`/`compression_mode` (≥ 3), `files` (≥ 5),
//! `custom_data` as a string map (≥ 6), `type_description_hash` per topic (≥ 7; we write
//! an empty string, we compute no RIHS01 type hashes), `ros_distro` (≥ 8). In version 9
//! `offered_qos_profiles` is a YAML list of profiles with enum values as lower-case names.

use std::collections::BTreeMap;

use serde::Serialize;
use serde_yaml::Value;

/// The metadata.yaml version we write.
pub const BAG_METADATA_VERSION: u32 = 9;

/// The `ros_distro` we claim: the ROS 2 distribution whose message and QoS conventions the
/// recordings follow (our nodes speak Jazzy's wire format).
pub const ROS_DISTRO: &str = "jazzy";

/// The keys rosbags (and rosbag2) read from every QoS profile; a profile missing one of them
/// makes `rosbags` raise a KeyError, so `add_topic` rejects it up front.
const QOS_KEYS: [&str; 9] = [
    "history",
    "depth",
    "reliability",
    "durability",
    "deadline",
    "lifespan",
    "liveliness",
    "liveliness_lease_duration",
    "avoid_ros_namespace_conventions",
];

/// One topic as metadata.yaml lists it.
#[derive(Debug, Clone)]
pub(crate) struct BagTopic {
    pub name: String,
    pub type_name: String,
    pub qos: Value,
    pub message_count: u64,
}

/// Counts and time span of the messages a metadata.yaml describes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct TimeSpan {
    pub start_ns: u64,
    pub end_ns: u64,
    pub message_count: u64,
}

impl TimeSpan {
    pub fn add(&mut self, log_time_ns: u64) {
        if self.message_count == 0 {
            self.start_ns = log_time_ns;
            self.end_ns = log_time_ns;
        } else {
            self.start_ns = self.start_ns.min(log_time_ns);
            self.end_ns = self.end_ns.max(log_time_ns);
        }
        self.message_count += 1;
    }

    pub fn merge(&mut self, other: &TimeSpan) {
        if other.message_count == 0 {
            return;
        }
        if self.message_count == 0 {
            *self = *other;
            return;
        }
        self.start_ns = self.start_ns.min(other.start_ns);
        self.end_ns = self.end_ns.max(other.end_ns);
        self.message_count += other.message_count;
    }

    fn duration_ns(&self) -> u64 {
        self.end_ns - self.start_ns
    }
}

#[derive(Serialize)]
struct Document<'a> {
    rosbag2_bagfile_information: Information<'a>,
}

#[derive(Serialize)]
struct Information<'a> {
    version: u32,
    storage_identifier: &'a str,
    duration: Nanoseconds,
    starting_time: SinceEpoch,
    message_count: u64,
    topics_with_message_count: Vec<TopicWithCount<'a>>,
    compression_format: &'a str,
    compression_mode: &'a str,
    relative_file_paths: Vec<&'a str>,
    files: Vec<FileInformation<'a>>,
    custom_data: &'a BTreeMap<String, String>,
    ros_distro: &'a str,
}

#[derive(Serialize)]
struct Nanoseconds {
    nanoseconds: u64,
}

#[derive(Serialize)]
struct SinceEpoch {
    nanoseconds_since_epoch: u64,
}

#[derive(Serialize)]
struct TopicWithCount<'a> {
    topic_metadata: TopicMetadata<'a>,
    message_count: u64,
}

#[derive(Serialize)]
struct TopicMetadata<'a> {
    name: &'a str,
    #[serde(rename = "type")]
    type_name: &'a str,
    serialization_format: &'a str,
    offered_qos_profiles: &'a Value,
    type_description_hash: &'a str,
}

#[derive(Serialize)]
struct FileInformation<'a> {
    path: &'a str,
    starting_time: SinceEpoch,
    duration: Nanoseconds,
    message_count: u64,
}

/// The metadata.yaml text for one `.mcap` file holding `span` and `topics`.
pub(crate) fn bag_metadata_yaml(
    file_name: &str,
    topics: &[BagTopic],
    span: &TimeSpan,
    custom_data: &BTreeMap<String, String>,
) -> String {
    let doc = Document { rosbag2_bagfile_information: information(file_name, topics, span, custom_data) };
    // Plain structs of strings, integers and a YAML value always serialise.
    serde_yaml::to_string(&doc).unwrap_or_default()
}

/// The inner mapping of metadata.yaml (without the `rosbag2_bagfile_information` key), the
/// form rosbag2_storage_mcap stores in the `rosbag2` metadata record.
pub(crate) fn serialized_metadata(
    file_name: &str,
    topics: &[BagTopic],
    span: &TimeSpan,
    custom_data: &BTreeMap<String, String>,
) -> String {
    serde_yaml::to_string(&information(file_name, topics, span, custom_data)).unwrap_or_default()
}

fn information<'a>(
    file_name: &'a str,
    topics: &'a [BagTopic],
    span: &TimeSpan,
    custom_data: &'a BTreeMap<String, String>,
) -> Information<'a> {
    let file = FileInformation {
        path: file_name,
        starting_time: SinceEpoch { nanoseconds_since_epoch: span.start_ns },
        duration: Nanoseconds { nanoseconds: span.duration_ns() },
        message_count: span.message_count,
    };
    Information {
        version: BAG_METADATA_VERSION,
        storage_identifier: "mcap",
        duration: Nanoseconds { nanoseconds: span.duration_ns() },
        starting_time: SinceEpoch { nanoseconds_since_epoch: span.start_ns },
        message_count: span.message_count,
        topics_with_message_count: topics
            .iter()
            .map(|t| TopicWithCount {
                topic_metadata: TopicMetadata {
                    name: &t.name,
                    type_name: &t.type_name,
                    serialization_format: "cdr",
                    offered_qos_profiles: &t.qos,
                    type_description_hash: "",
                },
                message_count: t.message_count,
            })
            .collect(),
        compression_format: "",
        compression_mode: "",
        relative_file_paths: vec![file_name],
        files: vec![file],
        custom_data,
        ros_distro: ROS_DISTRO,
    }
}

/// Parses a topic's `offered_qos_profiles` text: empty, or a YAML list of complete profiles.
pub(crate) fn parse_qos_yaml(qos_yaml: &str) -> Result<Value, String> {
    if qos_yaml.trim().is_empty() {
        return Ok(Value::Sequence(Vec::new()));
    }
    let value: Value = serde_yaml::from_str(qos_yaml).map_err(|e| format!("QoS text is not YAML: {e}"))?;
    let Value::Sequence(profiles) = &value else {
        return Err("QoS text must be a YAML list of profiles".to_owned());
    };
    for (i, profile) in profiles.iter().enumerate() {
        let Value::Mapping(map) = profile else {
            return Err(format!("QoS profile {i} is not a mapping"));
        };
        if let Some(key) = QOS_KEYS.iter().find(|k| !map.contains_key(**k)) {
            return Err(format!("QoS profile {i} lacks the key {key}"));
        }
    }
    Ok(value)
}

/// QoS history policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QosHistory {
    KeepLast,
    KeepAll,
}

/// QoS reliability policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QosReliability {
    Reliable,
    BestEffort,
}

/// QoS durability policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QosDurability {
    Volatile,
    TransientLocal,
}

/// The policies a recording keeps of a publisher's QoS; deadline, lifespan and lease are
/// written as infinite and liveliness as automatic (the ROS 2 defaults).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QosProfile {
    pub history: QosHistory,
    pub depth: u32,
    pub reliability: QosReliability,
    pub durability: QosDurability,
}

/// `offered_qos_profiles` text (metadata.yaml version 9 form) for `profiles`.
pub fn qos_yaml(profiles: &[QosProfile]) -> String {
    use std::fmt::Write;
    // RMW_DURATION_INFINITE as rosbag2 Jazzy writes it.
    const INFINITE: &str = "{sec: 9223372036, nsec: 854775807}";
    let mut out = String::new();
    for p in profiles {
        let history = match p.history {
            QosHistory::KeepLast => "keep_last",
            QosHistory::KeepAll => "keep_all",
        };
        let reliability = match p.reliability {
            QosReliability::Reliable => "reliable",
            QosReliability::BestEffort => "best_effort",
        };
        let durability = match p.durability {
            QosDurability::Volatile => "volatile",
            QosDurability::TransientLocal => "transient_local",
        };
        // Writing to a String cannot fail.
        let _ = write!(
            out,
            "- history: {history}\n  depth: {}\n  reliability: {reliability}\n  durability: {durability}\n  \
             deadline: {INFINITE}\n  lifespan: {INFINITE}\n  liveliness: automatic\n  \
             liveliness_lease_duration: {INFINITE}\n  avoid_ros_namespace_conventions: false\n",
            p.depth
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn qos_helper_text_parses_and_keeps_its_values() {
        let text = qos_yaml(&[QosProfile {
            history: QosHistory::KeepLast,
            depth: 7,
            reliability: QosReliability::BestEffort,
            durability: QosDurability::TransientLocal,
        }]);
        let value = parse_qos_yaml(&text).unwrap();
        let first = &value[0];
        assert_eq!(first["depth"].as_u64(), Some(7));
        assert_eq!(first["reliability"].as_str(), Some("best_effort"));
        assert_eq!(first["durability"].as_str(), Some("transient_local"));
        assert_eq!(first["deadline"]["nsec"].as_u64(), Some(854_775_807));
    }

    #[test]
    fn incomplete_or_non_list_qos_is_rejected() {
        assert!(parse_qos_yaml("- history: keep_last\n").unwrap_err().contains("depth"));
        assert!(parse_qos_yaml("history: keep_last\n").is_err());
        assert_eq!(parse_qos_yaml("  ").unwrap(), Value::Sequence(vec![]));
    }

    #[test]
    fn metadata_yaml_has_the_version_9_fields_and_counts() {
        let topics = vec![BagTopic {
            name: "/a".into(),
            type_name: "std_msgs/msg/String".into(),
            qos: Value::Sequence(vec![]),
            message_count: 3,
        }];
        let span = TimeSpan { start_ns: 100, end_ns: 350, message_count: 3 };
        let custom: BTreeMap<String, String> = [("images_included".to_owned(), "true".to_owned())].into();
        let text = bag_metadata_yaml("bag_0.mcap", &topics, &span, &custom);
        let doc: Value = serde_yaml::from_str(&text).unwrap();
        let info = &doc["rosbag2_bagfile_information"];
        assert_eq!(info["version"].as_u64(), Some(9));
        assert_eq!(info["duration"]["nanoseconds"].as_u64(), Some(250));
        assert_eq!(info["starting_time"]["nanoseconds_since_epoch"].as_u64(), Some(100));
        assert_eq!(info["files"][0]["message_count"].as_u64(), Some(3));
        assert_eq!(
            info["topics_with_message_count"][0]["topic_metadata"]["type"].as_str(),
            Some("std_msgs/msg/String")
        );
        assert_eq!(info["custom_data"]["images_included"].as_str(), Some("true"));
        assert_eq!(info["ros_distro"].as_str(), Some(ROS_DISTRO));
    }
}
