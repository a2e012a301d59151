//! The one mapping from the pipeline's message roles (vt-graph's `roles`) to recorded topics:
//! name relative to the worker namespace, message type and QoS. The in-process recorder and
//! the graph's `record` node both name topics through [`topic_for_role`] / [`RecordedTopic::name_in`],
//! so a recording of either has the same topic names; the names are the graph's own
//! (vt-ros `topics.rs`, checked by this crate's tests).

use vt_graph::roles;

use crate::Step;
use vt_msgs::{CaseInfo, CaseReport, DirectRegistration, FeClosure, MedialModel, RosMessage, StrainResult};
use vt_msgs::{Marker, TrackingResult, TriangleMesh, Volume};
use vt_record::{qos_yaml, QosDurability, QosHistory, QosProfile, QosReliability};

/// The namespace of the single-case graph (`launch_configs/single_case.yaml`), and so of an
/// in-process run's recording.
pub const DEFAULT_NAMESPACE: &str = "/vt";

/// How a topic is delivered on DDS (vt-ros `QosClass`, without DDS types).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delivery {
    /// Reliable, transient-local, keep-last 1.
    CaseData,
    /// Reliable, volatile, keep-last 32.
    Progress,
    /// Reliable, volatile, keep-last 1.
    Workers,
    /// Reliable, transient-local, keep-last 64.
    Queue,
    /// Chunked; recorded with the QoS of the `<topic>/chunks` stream that carries it on the
    /// wire (reliable, volatile, keep-all): the reassembled message has no DDS topic of its own.
    Large,
}

impl Delivery {
    /// The QoS profile a recording offers for the topic.
    pub fn qos(self) -> QosProfile {
        let (history, depth, durability) = match self {
            Delivery::CaseData => (QosHistory::KeepLast, 1, QosDurability::TransientLocal),
            Delivery::Progress => (QosHistory::KeepLast, 32, QosDurability::Volatile),
            Delivery::Workers => (QosHistory::KeepLast, 1, QosDurability::Volatile),
            Delivery::Queue => (QosHistory::KeepLast, 64, QosDurability::TransientLocal),
            Delivery::Large => (QosHistory::KeepAll, 0, QosDurability::Volatile),
        };
        QosProfile { history, depth, reliability: QosReliability::Reliable, durability }
    }

    /// metadata.yaml's `offered_qos_profiles` text of the topic.
    pub fn qos_yaml(self) -> String {
        qos_yaml(&[self.qos()])
    }
}

/// A recorded topic of a case.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordedTopic {
    /// vt-graph's role of the message (`vt_graph::roles::*`).
    pub role: &'static str,
    /// Name relative to the worker namespace (`direct/registration`).
    pub relative_name: &'static str,
    /// `valvetrack_msgs/msg/X`.
    pub type_name: &'static str,
    pub delivery: Delivery,
    /// Whether the message is an image or label volume (left out when images are not recorded).
    pub is_image: bool,
}

impl RecordedTopic {
    /// The topic's name in `namespace` (`/vt` → `/vt/direct/registration`; `/` → `/direct/registration`).
    pub fn name_in(&self, namespace: &str) -> String {
        let ns = namespace.trim_end_matches('/');
        format!("{ns}/{}", self.relative_name)
    }

    /// Whether `topic` (absolute) is this topic in some namespace.
    pub fn matches(&self, topic: &str) -> bool {
        topic.strip_suffix(self.relative_name).is_some_and(|prefix| prefix.ends_with('/'))
    }
}

const fn entry(
    role: &'static str,
    relative_name: &'static str,
    type_name: &'static str,
    delivery: Delivery,
    is_image: bool,
) -> RecordedTopic {
    RecordedTopic { role, relative_name, type_name, delivery, is_image }
}

/// Every message role of a case, in pipeline order.
pub const RECORDED_TOPICS: &[RecordedTopic] = &[
    entry(roles::INFO, "case/info", CaseInfo::TYPE_NAME, Delivery::CaseData, false),
    entry(roles::OPEN_FRAME, "case/open_frame", Volume::TYPE_NAME, Delivery::Large, true),
    entry(roles::CLOSED_FRAME, "case/closed_frame", Volume::TYPE_NAME, Delivery::Large, true),
    entry(roles::OPEN_SEGMENTATION, "case/open_segmentation", Volume::TYPE_NAME, Delivery::Large, true),
    entry(roles::CLOSED_SEGMENTATION, "case/closed_segmentation", Volume::TYPE_NAME, Delivery::Large, true),
    entry(roles::IMPORTED_SURFACE, "case/imported_surface", TriangleMesh::TYPE_NAME, Delivery::CaseData, false),
    entry(roles::DIRECT_REGISTRATION, "direct/registration", DirectRegistration::TYPE_NAME, Delivery::Large, false),
    entry(roles::MEDIAL_MODEL, "medial/model", MedialModel::TYPE_NAME, Delivery::CaseData, false),
    entry(roles::FE_CLOSURE, "fe/closure", FeClosure::TYPE_NAME, Delivery::Large, false),
    entry(roles::TRACKING_RESULT, "tracking/result", TrackingResult::TYPE_NAME, Delivery::Large, false),
    entry(roles::STRAIN_RESULT, "strain/result", StrainResult::TYPE_NAME, Delivery::Large, false),
    entry(roles::STRAIN_MARKER, "strain/marker", Marker::TYPE_NAME, Delivery::CaseData, false),
    entry(roles::CASE_REPORT, "case/report", CaseReport::TYPE_NAME, Delivery::CaseData, false),
];

/// The recorded topic of a vt-graph role.
pub fn topic_for_role(role: &str) -> Option<&'static RecordedTopic> {
    RECORDED_TOPICS.iter().find(|t| t.role == role)
}

/// The word in a topic selection that stands for the case's inputs: what ingest publishes
/// (`Step::Ingest.outputs()`), what a fresh graph needs to run the case again.
pub const INPUTS_GROUP: &str = "inputs";

/// The recorded topics a selection names (the record and replay nodes' `topics` parameter):
/// names relative to the namespace as in [`RECORDED_TOPICS`], absolute in `namespace`, or
/// [`INPUTS_GROUP`]; empty = every topic. In [`RECORDED_TOPICS`] order, each once.
pub fn select_topics(names: &[String], namespace: &str) -> Result<Vec<&'static RecordedTopic>, String> {
    if names.is_empty() {
        return Ok(RECORDED_TOPICS.iter().collect());
    }
    let mut chosen = Vec::new();
    for name in names {
        if name == INPUTS_GROUP {
            chosen.extend(RECORDED_TOPICS.iter().filter(|t| Step::Ingest.outputs().contains(&t.role)));
            continue;
        }
        let topic = RECORDED_TOPICS
            .iter()
            .find(|t| t.relative_name == name.trim_start_matches('/') || t.name_in(namespace) == *name)
            .ok_or_else(|| {
                let known: Vec<&str> = RECORDED_TOPICS.iter().map(|t| t.relative_name).collect();
                format!(
                    "topics: `{name}` is not a recorded valvetrack topic (known: {}, or `{INPUTS_GROUP}`)",
                    known.join(", ")
                )
            })?;
        chosen.push(topic);
    }
    Ok(RECORDED_TOPICS.iter().filter(|t| chosen.contains(t)).collect())
}

/// The recorded topic an absolute topic name is (in any namespace).
pub fn topic_for_name(topic: &str) -> Option<&'static RecordedTopic> {
    RECORDED_TOPICS.iter().find(|t| t.matches(topic))
}

/// The one namespace the valvetrack topics among `names` (absolute) are in (`/vt/case/info` →
/// `/vt`; `/case/info` → `/`); `None` when none is a valvetrack topic, an error when they are in
/// several.
pub fn recorded_namespace<'a>(names: impl IntoIterator<Item = &'a str>) -> Result<Option<String>, String> {
    let mut found: Option<String> = None;
    for name in names {
        let Some(topic) = topic_for_name(name) else { continue };
        let ns = name.strip_suffix(topic.relative_name).unwrap_or("/").trim_end_matches('/');
        let ns = if ns.is_empty() { "/".to_string() } else { ns.to_string() };
        match &found {
            Some(other) if *other != ns => return Err(format!("topics of two namespaces ({other} and {ns})")),
            _ => found = Some(ns),
        }
    }
    Ok(found)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_resolve_in_a_namespace_and_back() {
        let t = topic_for_role(roles::DIRECT_REGISTRATION).unwrap();
        assert_eq!(t.name_in(DEFAULT_NAMESPACE), "/vt/direct/registration");
        assert_eq!(t.name_in("/"), "/direct/registration");
        assert_eq!(t.name_in("/vt/w1/"), "/vt/w1/direct/registration");
        assert_eq!(topic_for_name("/vt/w1/direct/registration"), Some(t));
        assert_eq!(topic_for_name("/vt/xdirect/registration"), None);
        assert_eq!(topic_for_name("/valvetrack/reports"), None);
        assert_eq!(topic_for_role("no such role"), None);
    }

    #[test]
    fn a_selection_by_name_or_group_in_pipeline_order() {
        assert_eq!(select_topics(&[], "/vt").unwrap().len(), RECORDED_TOPICS.len());
        let names = ["strain/result".to_string(), "/vt/case/open_frame".to_string(), "strain/result".to_string()];
        let picked: Vec<&str> = select_topics(&names, "/vt").unwrap().iter().map(|t| t.relative_name).collect();
        assert_eq!(picked, ["case/open_frame", "strain/result"]);
        let inputs: Vec<&str> =
            select_topics(&[INPUTS_GROUP.to_string()], "/vt").unwrap().iter().map(|t| t.relative_name).collect();
        assert_eq!(
            inputs,
            [
                "case/info",
                "case/open_frame",
                "case/closed_frame",
                "case/open_segmentation",
                "case/closed_segmentation",
                "case/imported_surface"
            ]
        );
        let e = select_topics(&["progress".to_string()], "/vt").unwrap_err();
        assert!(e.contains("`progress` is not a recorded valvetrack topic"), "{e}");
        assert!(select_topics(&["/other/case/info".to_string()], "/vt").is_err());
    }

    #[test]
    fn the_namespace_comes_from_the_topic_names() {
        assert_eq!(
            recorded_namespace(["/vt/w1/case/info", "/chatter", "/vt/w1/case/report"]).unwrap().as_deref(),
            Some("/vt/w1")
        );
        assert_eq!(recorded_namespace(["/case/info"]).unwrap().as_deref(), Some("/"));
        assert_eq!(recorded_namespace(["/chatter"]).unwrap(), None);
        let e = recorded_namespace(["/a/case/info", "/b/case/report"]).unwrap_err();
        assert!(e.contains("/a and /b"), "{e}");
    }

    #[test]
    fn qos_text_has_the_profile() {
        let large = Delivery::Large.qos_yaml();
        assert!(large.contains("history: keep_all") && large.contains("durability: volatile"), "{large}");
        let data = Delivery::CaseData.qos_yaml();
        assert!(data.contains("depth: 1") && data.contains("durability: transient_local"), "{data}");
    }
}
