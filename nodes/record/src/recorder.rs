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
//! what the audit goes by. A fixed recording that never saw a CaseInfo is created at the end
//! with empty parameters and no case ids; a per-run one has no directory then and is dropped.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use vt_audit::RecordedTopic;
use vt_msgs::{CaseInfo, RosMessage};
use vt_record::{RecordingInfo, RecordingSummary, RecordingWriter, TopicId};

/// The placeholders a per-run destination may hold.
const OUT_DIR: &str = "{out_dir}";
const CASE_ID: &str = "{case_id}";
/// The highest `-N` a per-run directory may take before the node gives up.
const MAX_ALTERNATIVES: u32 = 999;

/// Where a recording goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Destination {
    /// This directory (new or empty: checked when the recorder is made).
    Fixed(PathBuf),
    /// A directory per run, from the template with `{out_dir}` and `{case_id}` replaced by the
    /// run's case/info. A directory that already holds files (the case run again after a
    /// worker was lost, or a record node restarted during it) gives way to `DIR-2`, `DIR-3`, …:
    /// nothing recorded earlier is touched.
    PerRun(String),
}

impl Destination {
    /// The `path` parameter: empty = record nothing; a placeholder makes it per run.
    pub fn parse(path: &str) -> Option<Destination> {
        match path {
            "" => None,
            p if p.contains(OUT_DIR) || p.contains(CASE_ID) => Some(Destination::PerRun(p.to_string())),
            p => Some(Destination::Fixed(PathBuf::from(p))),
        }
    }

    /// The directory for a run with this case/info (for a per-run destination, the first of
    /// DIR, DIR-2, … that is new or empty).
    fn resolve(&self, info: Option<&CaseInfo>) -> anyhow::Result<PathBuf> {
        let template = match self {
            Destination::Fixed(dir) => return Ok(dir.clone()),
            Destination::PerRun(template) => template,
        };
        let Some(info) = info else { anyhow::bail!("{template}: the run has no case/info to name its directory") };
        if template.contains(OUT_DIR) && info.out_dir.is_empty() {
            anyhow::bail!("{template}: case {} names no out_dir", info.header.case_id);
        }
        let base = template.replace(OUT_DIR, &info.out_dir).replace(CASE_ID, &file_name_safe(&info.header.case_id));
        (1..=MAX_ALTERNATIVES)
            .map(|n| if n == 1 { PathBuf::from(&base) } else { PathBuf::from(format!("{base}-{n}")) })
            .find(|dir| !holds_files(dir))
            .ok_or_else(|| anyhow::anyhow!("{base}: it and {base}-2 … {base}-{MAX_ALTERNATIVES} all hold files"))
    }
}

/// A case id as one path component: letters, digits, `.`, `_` and `-` stay, the rest becomes `_`.
fn file_name_safe(case_id: &str) -> String {
    let safe: String =
        case_id.chars().map(|c| if c.is_ascii_alphanumeric() || "._-".contains(c) { c } else { '_' }).collect();
    match safe.as_str() {
        "" | "." | ".." => format!("case{safe}"),
        _ => safe,
    }
}

fn holds_files(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|mut entries| entries.next().is_some())
}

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
    destination: Destination,
    start_time_ns: u64,
    images_included: bool,
    pending: Vec<Item>,
    writer: Option<RecordingWriter>,
    ids: HashMap<String, TopicId>,
}

impl Recorder {
    /// A recorder into `destination` (a fixed directory must be new or empty; checked now, so
    /// a bad path fails at start).
    pub fn new(destination: Destination, start_time_ns: u64, images_included: bool) -> anyhow::Result<Recorder> {
        if let Destination::Fixed(dir) = &destination {
            if holds_files(dir) {
                anyhow::bail!("{}: already holds files; a recording goes into a new or empty directory", dir.display());
            }
        }
        Ok(Recorder {
            destination,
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
            self.create(Some(&info))?;
        }
        self.append(item)
    }

    fn create(&mut self, case: Option<&CaseInfo>) -> anyhow::Result<()> {
        let dir = self.destination.resolve(case)?;
        let (parameters_json, case_ids) = match case {
            Some(c) => (c.parameters_json.as_str(), std::slice::from_ref(&c.header.case_id)),
            None => ("", &[][..]),
        };
        let mut info: RecordingInfo = vt_audit::run_info(parameters_json, case_ids, self.start_time_ns);
        info.images_included = self.images_included;
        self.writer = Some(RecordingWriter::create(&dir, &info)?);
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

    /// Writes the summary and closes the recording. A per-run recording whose case/info never
    /// came has no directory: `Ok(None)`, and its [`waiting`](Self::waiting) messages are dropped.
    pub fn finish(mut self) -> anyhow::Result<Option<RecordingSummary>> {
        if self.writer.is_none() {
            if matches!(self.destination, Destination::PerRun(_)) {
                return Ok(None);
            }
            self.create(None)?;
        }
        let Some(writer) = self.writer.take() else { anyhow::bail!("internal: no recording open") };
        Ok(Some(writer.finish()?))
    }

    /// Messages waiting for the case/info that creates the recording.
    pub fn waiting(&self) -> usize {
        self.pending.len()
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
        let mut r = Recorder::new(Destination::Fixed(path.clone()), 77, false).unwrap();
        let volume = vt_msgs::encode(&Volume { role: "open_frame".into(), ..Default::default() }).unwrap();
        r.write(item("case/open_frame", volume.clone(), 10)).unwrap();
        assert!(!path.join("metadata.yaml").exists());
        let mut info = CaseInfo { parameters_json: "{\"a\":1}".into(), ..Default::default() };
        info.header.case_id = "c7".into();
        r.write(item("case/info", vt_msgs::encode(&info).unwrap(), 20)).unwrap();
        let report = vt_msgs::encode(&CaseReport::default()).unwrap();
        r.write(item("case_report", report, 30)).unwrap();
        let summary = r.finish().unwrap().unwrap();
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
        let refused = Recorder::new(Destination::Fixed(dir.path().into()), 0, true).err().map(|e| e.to_string());
        assert!(refused.unwrap_or_default().contains("already holds files"));
        let empty = dir.path().join("empty");
        let summary = Recorder::new(Destination::Fixed(empty.clone()), 5, true).unwrap().finish().unwrap().unwrap();
        assert_eq!(summary.message_count, 0);
        assert_eq!(vt_record::Recording::open(&empty).unwrap().info().unwrap().case_ids, Vec::<String>::new());
    }

    fn info(case_id: &str, out_dir: &str) -> CaseInfo {
        let mut info = CaseInfo { out_dir: out_dir.into(), ..Default::default() };
        info.header.case_id = case_id.into();
        info
    }

    #[test]
    fn a_placeholder_makes_the_destination_per_run() {
        assert_eq!(Destination::parse(""), None);
        assert_eq!(Destination::parse("/r/x"), Some(Destination::Fixed("/r/x".into())));
        assert_eq!(Destination::parse("{out_dir}/rec"), Some(Destination::PerRun("{out_dir}/rec".into())));
        assert_eq!(Destination::parse("/r/{case_id}"), Some(Destination::PerRun("/r/{case_id}".into())));
    }

    #[test]
    fn a_per_run_directory_comes_from_the_case_info_and_never_reuses_a_used_one() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out_a");
        let dest = Destination::PerRun("{out_dir}/recording-{case_id}".into());
        let a = info("../a b", out.to_str().unwrap());
        let first = dest.resolve(Some(&a)).unwrap();
        assert_eq!(first, out.join("recording-.._a_b"));
        std::fs::create_dir_all(&first).unwrap();
        assert_eq!(dest.resolve(Some(&a)).unwrap(), first, "an empty directory is taken");
        std::fs::write(first.join("x"), b"x").unwrap();
        let second = dest.resolve(Some(&a)).unwrap();
        assert_eq!(second, out.join("recording-.._a_b-2"));
        std::fs::create_dir_all(&second).unwrap();
        std::fs::write(second.join("x"), b"x").unwrap();
        assert_eq!(dest.resolve(Some(&a)).unwrap(), out.join("recording-.._a_b-3"));
        assert_eq!(file_name_safe(".."), "case..");
        let no_out = dest.resolve(Some(&info("c", ""))).unwrap_err().to_string();
        assert!(no_out.contains("case c names no out_dir"), "{no_out}");
        assert!(dest.resolve(None).is_err());
    }

    #[test]
    fn a_per_run_recording_is_made_at_its_case_info_and_dropped_without_one() {
        let dir = tempfile::tempdir().unwrap();
        let dest = Destination::PerRun(format!("{}/{{case_id}}", dir.path().display()));
        let volume = vt_msgs::encode(&Volume::default()).unwrap();
        let mut lost = Recorder::new(dest.clone(), 1, true).unwrap();
        lost.write(item("case/open_frame", volume.clone(), 10)).unwrap();
        assert_eq!(lost.waiting(), 1);
        assert!(lost.finish().unwrap().is_none());
        let mut r = Recorder::new(dest, 1, true).unwrap();
        r.write(item("case/open_frame", volume, 10)).unwrap();
        r.write(item("case/info", vt_msgs::encode(&info("c9", "")).unwrap(), 20)).unwrap();
        assert!(dir.path().join("c9/c9_0.mcap").exists());
        assert_eq!(r.finish().unwrap().unwrap().message_count, 2);
        assert_eq!(vt_record::Recording::open(&dir.path().join("c9")).unwrap().info().unwrap().case_ids, ["c9"]);
    }
}
