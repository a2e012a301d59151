//! The writing half of the record node, without DDS: messages (CDR as on the wire) in, a
//! rosbag2 recording out (vt-record through vt-audit's topic map: the same topic names, types,
//! schemas and QoS texts as the in-process recording).
//!
//! The recording's metadata ([`RecordingInfo`]: parameters, case ids) is written when the
//! recording is created, and a graph's recorder only learns them from the first `case/info`.
//! So the recording is created at the first `CaseInfo` (its canonical parameters, its case
//! id), and what arrives before it (a volume's chunks may complete first) waits in memory.
//! A recorder of several cases (a worker's) names only the first case and its parameters in
//! the metadata: every message still carries its own case id and parameters hash, which is
//! what the audit goes by. A recording that never saw a CaseInfo is created at the end with
//! empty parameters and no case ids.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use vt_audit::RecordedTopic;
use vt_msgs::{CaseInfo, RosMessage};
use vt_record::{RecordingInfo, RecordingSummary, RecordingWriter, TopicId};

/// One received message.
#[derive(Debug, Clone)]
pub struct Item {
    pub topic: &'static RecordedTopic,
    /// The full topic name (in the node's namespace).
    pub name: String,
    /// When the record node had it (Unix epoch ns; rosbag2's log time).
    pub log_time_ns: u64,
    /// The message's header stamp.
    pub publish_time_ns: u64,
    pub cdr: Vec<u8>,
}

/// The recording being written.
pub struct Recorder {
    dir: PathBuf,
    start_time_ns: u64,
    images_included: bool,
    pending: Vec<Item>,
    writer: Option<RecordingWriter>,
    ids: HashMap<String, TopicId>,
}

impl Recorder {
    /// A recorder into `dir` (new or empty; checked now, so a bad path fails at start).
    pub fn new(dir: &Path, start_time_ns: u64, images_included: bool) -> anyhow::Result<Recorder> {
        if std::fs::read_dir(dir).is_ok_and(|mut entries| entries.next().is_some()) {
            anyhow::bail!("{}: already holds files; a recording goes into a new or empty directory", dir.display());
        }
        Ok(Recorder {
            dir: dir.to_path_buf(),
            start_time_ns,
            images_included,
            pending: Vec::new(),
            writer: None,
            ids: HashMap::new(),
        })
    }

    /// Records one message (held back until the first CaseInfo creates the recording).
    pub fn write(&mut self, item: Item) -> anyhow::Result<()> {
        if self.writer.is_none() {
            if item.topic.type_name != CaseInfo::TYPE_NAME {
                self.pending.push(item);
                return Ok(());
            }
            let info: CaseInfo = vt_msgs::decode(&item.cdr)?;
            self.create(&info.parameters_json, std::slice::from_ref(&info.header.case_id))?;
        }
        self.append(item)
    }

    fn create(&mut self, parameters_json: &str, case_ids: &[String]) -> anyhow::Result<()> {
        let mut info: RecordingInfo = vt_audit::run_info(parameters_json, case_ids, self.start_time_ns);
        info.images_included = self.images_included;
        self.writer = Some(RecordingWriter::create(&self.dir, &info)?);
        for item in std::mem::take(&mut self.pending) {
            self.append(item)?;
        }
        Ok(())
    }

    fn append(&mut self, item: Item) -> anyhow::Result<()> {
        let Some(writer) = self.writer.as_mut() else { anyhow::bail!("internal: no recording open") };
        let id = match self.ids.get(&item.name) {
            Some(id) => *id,
            None => {
                let schema = vt_msgs::schema::ros2msg_schema(item.topic.type_name)?;
                let id =
                    writer.add_topic(&item.name, item.topic.type_name, &schema, &item.topic.delivery.qos_yaml())?;
                self.ids.insert(item.name.clone(), id);
                id
            }
        };
        writer.write(id, item.log_time_ns, item.publish_time_ns, &item.cdr)?;
        Ok(())
    }

    /// Puts what is written so far on disk (the chunk completed; a SIGKILL keeps it).
    pub fn commit(&mut self) -> anyhow::Result<()> {
        if let Some(writer) = self.writer.as_mut() {
            writer.complete_chunk()?;
        }
        Ok(())
    }

    /// Writes the summary and closes the recording.
    pub fn finish(mut self) -> anyhow::Result<RecordingSummary> {
        if self.writer.is_none() {
            self.create("", &[])?;
        }
        let Some(writer) = self.writer.take() else { anyhow::bail!("internal: no recording open") };
        Ok(writer.finish()?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vt_audit::topic_for_role;
    use vt_msgs::{CaseReport, Volume};

    fn item(role: &str, cdr: Vec<u8>, at: u64) -> Item {
        let topic = topic_for_role(role).unwrap();
        Item { topic, name: topic.name_in("/vt"), log_time_ns: at, publish_time_ns: at - 1, cdr }
    }

    #[test]
    fn messages_before_the_case_info_wait_for_it_and_the_metadata_is_its_case() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("rec");
        let mut r = Recorder::new(&path, 77, false).unwrap();
        let volume = vt_msgs::encode(&Volume { role: "open_frame".into(), ..Default::default() }).unwrap();
        r.write(item("case/open_frame", volume.clone(), 10)).unwrap();
        assert!(!path.join("metadata.yaml").exists());
        let mut info = CaseInfo { parameters_json: "{\"a\":1}".into(), ..Default::default() };
        info.header.case_id = "c7".into();
        r.write(item("case/info", vt_msgs::encode(&info).unwrap(), 20)).unwrap();
        let report = vt_msgs::encode(&CaseReport::default()).unwrap();
        r.write(item("case_report", report, 30)).unwrap();
        let summary = r.finish().unwrap();
        assert_eq!(summary.message_count, 3);
        let rec = vt_record::Recording::open(&path).unwrap();
        let meta = rec.info().unwrap();
        assert_eq!((meta.case_ids.clone(), meta.parameters_json.as_str()), (vec!["c7".to_string()], "{\"a\":1}"));
        assert_eq!((meta.start_time_ns, meta.images_included), (77, false));
        let got: Vec<(String, u64, u64, Vec<u8>)> = rec
            .messages()
            .map(|m| m.unwrap())
            .map(|m| (m.topic.to_string(), m.log_time_ns, m.publish_time_ns, m.data.to_vec()))
            .collect();
        assert_eq!(got[0], ("/vt/case/open_frame".to_string(), 10, 9, volume));
        assert_eq!(
            got.iter().map(|g| g.0.as_str()).collect::<Vec<_>>(),
            ["/vt/case/open_frame", "/vt/case/info", "/vt/case/report"]
        );
        let topic = rec.topics().iter().find(|t| t.name == "/vt/case/open_frame").unwrap();
        assert!(topic.qos_yaml.contains("keep_all"), "{}", topic.qos_yaml);
    }

    #[test]
    fn a_used_directory_is_refused_and_an_empty_run_still_gives_a_recording() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("x"), b"x").unwrap();
        let refused = Recorder::new(dir.path(), 0, true).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(refused.contains("already holds files"), "{refused}");
        let empty = dir.path().join("empty");
        let summary = Recorder::new(&empty, 5, true).unwrap().finish().unwrap();
        assert_eq!(summary.message_count, 0);
        assert_eq!(vt_record::Recording::open(&empty).unwrap().info().unwrap().case_ids, Vec::<String>::new());
    }
}
