//! What a recording says about itself: the `valvetrack` MCAP metadata record (software,
//! commit, parameters, host, start time, case ids) and the per-topic description.

use std::collections::BTreeMap;

/// Name of the MCAP Metadata record that holds [`RecordingInfo`].
pub const INFO_METADATA_NAME: &str = "valvetrack";

/// Prefix of the keys that carry [`RecordingInfo::extra`] in the metadata record, so an
/// extra key can never shadow one of the fixed keys.
pub const EXTRA_KEY_PREFIX: &str = "extra.";

const KEY_SOFTWARE_VERSION: &str = "software_version";
const KEY_COMMIT: &str = "commit";
const KEY_PARAMETERS: &str = "parameters_json";
const KEY_HOST: &str = "host";
const KEY_START_TIME: &str = "start_time_ns";
const KEY_CASE_IDS: &str = "case_ids";
const KEY_IMAGES: &str = "images_included";

/// Provenance of a recording, stored as the MCAP Metadata record named `valvetrack`
/// (every value a string: MCAP metadata is a string map) and as metadata.yaml `custom_data`.
///
/// Encoding of the non-string fields: `start_time_ns` in decimal, `case_ids` as a JSON
/// array of strings (ids may contain commas), `images_included` as `true`/`false`, each
/// `extra` entry under the key `extra.<key>`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RecordingInfo {
    pub software_version: String,
    pub commit: String,
    /// The run's parameters as canonical JSON text.
    pub parameters_json: String,
    pub host: String,
    /// Wall-clock start of the run, nanoseconds since the Unix epoch.
    pub start_time_ns: u64,
    pub case_ids: Vec<String>,
    /// Whether the image topics (volumes) were recorded, or only the derived results.
    pub images_included: bool,
    pub extra: BTreeMap<String, String>,
}

impl RecordingInfo {
    /// The string map of the metadata record (and of metadata.yaml `custom_data`).
    pub fn to_metadata(&self) -> BTreeMap<String, String> {
        let mut map = BTreeMap::new();
        map.insert(KEY_SOFTWARE_VERSION.to_owned(), self.software_version.clone());
        map.insert(KEY_COMMIT.to_owned(), self.commit.clone());
        map.insert(KEY_PARAMETERS.to_owned(), self.parameters_json.clone());
        map.insert(KEY_HOST.to_owned(), self.host.clone());
        map.insert(KEY_START_TIME.to_owned(), self.start_time_ns.to_string());
        // A Vec<String> always serialises; the fallback keeps this infallible.
        let ids = serde_json::to_string(&self.case_ids).unwrap_or_else(|_| "[]".to_owned());
        map.insert(KEY_CASE_IDS.to_owned(), ids);
        map.insert(KEY_IMAGES.to_owned(), self.images_included.to_string());
        for (key, value) in &self.extra {
            map.insert(format!("{EXTRA_KEY_PREFIX}{key}"), value.clone());
        }
        map
    }

    /// Parses the metadata record back; the error names the missing or malformed key.
    pub fn from_metadata(map: &BTreeMap<String, String>) -> Result<Self, String> {
        let get = |key: &str| map.get(key).cloned().ok_or_else(|| format!("key {key} is missing"));
        let start = get(KEY_START_TIME)?;
        let start_time_ns =
            start.parse::<u64>().map_err(|_| format!("{KEY_START_TIME} = {start:?} is not an unsigned integer"))?;
        let ids = get(KEY_CASE_IDS)?;
        let case_ids: Vec<String> =
            serde_json::from_str(&ids).map_err(|e| format!("{KEY_CASE_IDS} is not a JSON array of strings: {e}"))?;
        let images = get(KEY_IMAGES)?;
        let images_included = match images.as_str() {
            "true" => true,
            "false" => false,
            other => return Err(format!("{KEY_IMAGES} = {other:?} is neither true nor false")),
        };
        let extra = map
            .iter()
            .filter_map(|(k, v)| k.strip_prefix(EXTRA_KEY_PREFIX).map(|k| (k.to_owned(), v.clone())))
            .collect();
        Ok(RecordingInfo {
            software_version: get(KEY_SOFTWARE_VERSION)?,
            commit: get(KEY_COMMIT)?,
            parameters_json: get(KEY_PARAMETERS)?,
            host: get(KEY_HOST)?,
            start_time_ns,
            case_ids,
            images_included,
            extra,
        })
    }
}

/// One topic of a recording as the reader found it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    pub name: String,
    /// ROS 2 type name, e.g. `valvetrack_msgs/msg/Volume` (the MCAP schema name).
    pub type_name: String,
    /// The schema text (`ros2msg`: the .msg text with its dependencies appended).
    pub schema_text: String,
    /// The schema encoding, `ros2msg` for our recordings.
    pub schema_encoding: String,
    /// The message encoding, `cdr` for our recordings.
    pub message_encoding: String,
    /// The channel's `offered_qos_profiles` text (empty when absent).
    pub qos_yaml: String,
    /// Messages of this topic in the readable part of the file.
    pub message_count: u64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> RecordingInfo {
        RecordingInfo {
            software_version: "0.1.0".into(),
            commit: "abc123".into(),
            parameters_json: r#"{"a":1}"#.into(),
            host: "lab-1".into(),
            start_time_ns: 1_765_000_000_123_456_789,
            case_ids: vec!["tav,01".into(), "bav-2".into()],
            images_included: true,
            extra: [("commit".to_owned(), "shadow".to_owned())].into_iter().collect(),
        }
    }

    #[test]
    fn metadata_round_trip_keeps_every_field_and_extra_cannot_shadow_fixed_keys() {
        let info = sample();
        let map = info.to_metadata();
        assert_eq!(map["commit"], "abc123");
        assert_eq!(map["extra.commit"], "shadow");
        assert_eq!(map["case_ids"], r#"["tav,01","bav-2"]"#);
        assert_eq!(map["start_time_ns"], "1765000000123456789");
        assert_eq!(RecordingInfo::from_metadata(&map).unwrap(), info);
    }

    #[test]
    fn malformed_metadata_names_the_key() {
        let mut map = sample().to_metadata();
        map.insert("images_included".into(), "yes".into());
        assert!(RecordingInfo::from_metadata(&map).unwrap_err().contains("images_included"));
        map.insert("images_included".into(), "false".into());
        map.remove("host");
        assert!(RecordingInfo::from_metadata(&map).unwrap_err().contains("host"));
    }
}
