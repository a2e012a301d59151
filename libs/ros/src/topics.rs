//! Every topic of the node graph in one table: name, message type, QoS, whether it is chunked, and who
//! produces and consumes it. Nodes never spell a topic name themselves; they take a [`TopicSpec`] from here.
//!
//! Case topics are relative names resolved in the worker's namespace (`case/info` in `/vt/w1` is
//! `/vt/w1/case/info`, DDS topic `rt/vt/w1/case/info`); global topics are absolute (`/valvetrack/...`).

use std::time::Duration;

use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::QosProfile;
use vt_launch::NodeKind;
use vt_msgs::RosMessage;

/// How a topic's samples are delivered (the QoS profiles of the graph).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QosClass {
    /// Reliable, transient-local, keep-last 1: a node that starts late still gets the case's last value.
    CaseData,
    /// Reliable, volatile, keep-last 32: progress for whoever is watching now.
    Progress,
    /// Reliable, volatile, keep-last 1: the newest heartbeat is the only one that matters.
    Workers,
    /// Reliable, transient-local, keep-last 64: requests and reports survive a listener that starts a little late.
    Queue,
    /// Chunked: `<topic>/chunks` reliable, volatile, KEEP_ALL, flow-controlled (see `transfer`), and
    /// `<topic>/acks` reliable, transient-local, keep-last 64.
    Large,
}

impl QosClass {
    /// The ros2-client profile of a small topic (for a large one: the profile of its ack topic).
    pub fn profile(self) -> QosProfile {
        let (durability, depth) = match self {
            QosClass::CaseData => (Durability::TransientLocal, 1),
            QosClass::Progress => (Durability::Volatile, 32),
            QosClass::Workers => (Durability::Volatile, 1),
            QosClass::Queue | QosClass::Large => (Durability::TransientLocal, 64),
        };
        QosProfile::publisher_default()
            .reliability(Reliability::Reliable { when_full: WhenFull::Wait(Duration::from_secs(1)) })
            .durability(durability)
            .history(History::KeepLast { depth })
    }

    /// One line for the README table.
    pub fn describe(self) -> &'static str {
        match self {
            QosClass::CaseData => "reliable, transient-local, keep-last 1",
            QosClass::Progress => "reliable, volatile, keep-last 32",
            QosClass::Workers => "reliable, volatile, keep-last 1",
            QosClass::Queue => "reliable, transient-local, keep-last 64",
            QosClass::Large => "chunked: `/chunks` reliable, volatile, keep-all, window `chunk_window`; `/acks` reliable, transient-local, keep-last 64",
        }
    }
}

/// One topic of the graph.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TopicSpec {
    /// Relative (`case/info`: in the node's namespace) or absolute (`/valvetrack/workers`).
    pub name: &'static str,
    /// `valvetrack_msgs/msg/X` of its message type.
    pub type_name: &'static str,
    pub qos: QosClass,
    /// Node kinds that publish it.
    pub producers: &'static [NodeKind],
    /// Node kinds that need it (a large publisher's "is the … node running?" names them).
    pub consumers: &'static [NodeKind],
    pub doc: &'static str,
}

impl TopicSpec {
    /// Sent in chunks through `transfer::LargePublisher`.
    pub fn is_large(&self) -> bool {
        self.qos == QosClass::Large
    }

    /// The ROS name in namespace `namespace` (`/` or `/a/b`): `/vt/w1/case/info`, or the absolute name as is.
    pub fn resolve(&self, namespace: &str) -> String {
        resolve_name(namespace, self.name)
    }

    /// The package and type of the message (`valvetrack_msgs`, `Volume`).
    pub fn package_and_type(&self) -> (&'static str, &'static str) {
        let (package, rest) = self.type_name.split_once('/').unwrap_or(("", self.type_name));
        (package, rest.rsplit('/').next().unwrap_or(rest))
    }

    /// The consumer kinds as "the register node" / "the medial or register node" for error messages.
    pub fn consumers_phrase(&self) -> String {
        let names: Vec<&str> = self.consumers.iter().map(|k| k.name()).collect();
        match names.as_slice() {
            [] => "a subscriber".to_string(),
            [one] => format!("the {one} node"),
            [rest @ .., last] => format!("the {} or {last} node", rest.join(", ")),
        }
    }
}

/// `name` resolved in `namespace` the ROS 2 way (absolute names stay, relative ones are prefixed).
pub fn resolve_name(namespace: &str, name: &str) -> String {
    if name.starts_with('/') {
        name.to_string()
    } else if namespace == "/" || namespace.is_empty() {
        format!("/{name}")
    } else {
        format!("{}/{name}", namespace.trim_end_matches('/'))
    }
}

use vt_msgs::{
    CaseInfo, CaseReport, CaseRequest, DirectRegistration, FeClosure, FeFrame, Marker, MedialModel, Progress,
    StrainResult, TrackingResult, TriangleMesh, Volume, WorkerStatus,
};
use NodeKind::{Coordinator, Fesim, Ingest, Inspect, Medial, Record, Register, Strain};

const fn topic(
    name: &'static str,
    type_name: &'static str,
    qos: QosClass,
    producers: &'static [NodeKind],
    consumers: &'static [NodeKind],
    doc: &'static str,
) -> TopicSpec {
    TopicSpec { name, type_name, qos, producers, consumers, doc }
}

pub const CASE_INFO: TopicSpec = topic(
    "case/info",
    CaseInfo::TYPE_NAME,
    QosClass::CaseData,
    &[Ingest],
    &[Medial, Fesim, Register, Strain, Inspect],
    "the case's metadata and parameters",
);
pub const OPEN_FRAME: TopicSpec = topic(
    "case/open_frame",
    Volume::TYPE_NAME,
    QosClass::Large,
    &[Ingest],
    &[Register, Strain, Inspect],
    "the open-valve image",
);
pub const CLOSED_FRAME: TopicSpec = topic(
    "case/closed_frame",
    Volume::TYPE_NAME,
    QosClass::Large,
    &[Ingest],
    &[Register, Strain, Inspect],
    "the closed-valve image",
);
pub const OPEN_SEGMENTATION: TopicSpec = topic(
    "case/open_segmentation",
    Volume::TYPE_NAME,
    QosClass::Large,
    &[Ingest],
    &[Medial, Register, Strain, Inspect],
    "the open leaflets' label map",
);
pub const CLOSED_SEGMENTATION: TopicSpec = topic(
    "case/closed_segmentation",
    Volume::TYPE_NAME,
    QosClass::Large,
    &[Ingest],
    &[Strain, Inspect],
    "the manual closed segmentation (evaluation only)",
);
pub const IMPORTED_SURFACE: TopicSpec = topic(
    "case/imported_surface",
    TriangleMesh::TYPE_NAME,
    QosClass::CaseData,
    &[Ingest],
    &[Medial, Strain, Inspect],
    "a leaflet surface given with the case instead of the medial one",
);
pub const DIRECT_REGISTRATION: TopicSpec = topic(
    "direct/registration",
    DirectRegistration::TYPE_NAME,
    QosClass::Large,
    &[Register],
    &[Fesim, Strain, Inspect],
    "step 1: open → closed registration and the direct segmentation",
);
pub const MEDIAL_MODEL: TopicSpec = topic(
    "medial/model",
    MedialModel::TYPE_NAME,
    QosClass::CaseData,
    &[Medial],
    &[Fesim, Register, Strain, Inspect],
    "the FE model",
);
pub const FE_FRAMES: TopicSpec = topic(
    "fe/frames",
    FeFrame::TYPE_NAME,
    QosClass::CaseData,
    &[Fesim],
    &[Record, Inspect],
    "each kept FE frame, for watchers",
);
pub const FE_CLOSURE: TopicSpec = topic(
    "fe/closure",
    FeClosure::TYPE_NAME,
    QosClass::Large,
    &[Fesim],
    &[Register, Strain, Inspect],
    "the FE closure",
);
pub const TRACKING_RESULT: TopicSpec = topic(
    "tracking/result",
    TrackingResult::TYPE_NAME,
    QosClass::Large,
    &[Register],
    &[Strain, Inspect],
    "FE prior, φ3, proposed segmentation, tracked mesh",
);
pub const STRAIN_RESULT: TopicSpec = topic(
    "strain/result",
    StrainResult::TYPE_NAME,
    QosClass::Large,
    &[Strain],
    &[Record, Inspect],
    "strain per triangle and leaflet",
);
pub const STRAIN_MARKER: TopicSpec = topic(
    "strain/marker",
    Marker::TYPE_NAME,
    QosClass::CaseData,
    &[Strain],
    &[Record],
    "the strain map as a visualization_msgs/Marker (Foxglove)",
);
pub const CASE_REPORT: TopicSpec =
    topic("case/report", CaseReport::TYPE_NAME, QosClass::CaseData, &[Strain], &[Ingest, Inspect], "the case's report");
pub const RECORDED_REPORT: TopicSpec = topic(
    "record/case_report",
    CaseReport::TYPE_NAME,
    QosClass::CaseData,
    &[Record],
    &[Ingest],
    "case/report once it is in the recording (ingest listens here when a record node is in the graph)",
);
pub const PROGRESS: TopicSpec = topic(
    "progress",
    Progress::TYPE_NAME,
    QosClass::Progress,
    &[Ingest, Medial, Fesim, Register, Strain],
    &[Ingest, Inspect],
    "step progress",
);
pub const WORKERS: TopicSpec = topic(
    "/valvetrack/workers",
    WorkerStatus::TYPE_NAME,
    QosClass::Workers,
    &[Ingest],
    &[Coordinator],
    "worker heartbeats",
);
pub const CASE_REQUESTS: TopicSpec = topic(
    "/valvetrack/case_requests",
    CaseRequest::TYPE_NAME,
    QosClass::Queue,
    &[],
    &[Coordinator],
    "cases asked for by any node or tool",
);
pub const REPORTS: TopicSpec = topic(
    "/valvetrack/reports",
    CaseReport::TYPE_NAME,
    QosClass::Queue,
    &[Coordinator],
    &[Record],
    "every finished case's report",
);

/// Every topic of the graph, case topics first.
pub const ALL_TOPICS: &[TopicSpec] = &[
    CASE_INFO,
    OPEN_FRAME,
    CLOSED_FRAME,
    OPEN_SEGMENTATION,
    CLOSED_SEGMENTATION,
    IMPORTED_SURFACE,
    DIRECT_REGISTRATION,
    MEDIAL_MODEL,
    FE_FRAMES,
    FE_CLOSURE,
    TRACKING_RESULT,
    STRAIN_RESULT,
    STRAIN_MARKER,
    CASE_REPORT,
    RECORDED_REPORT,
    PROGRESS,
    WORKERS,
    CASE_REQUESTS,
    REPORTS,
];

/// The topic with this (relative or absolute) table name.
pub fn find_topic(name: &str) -> Option<&'static TopicSpec> {
    ALL_TOPICS.iter().find(|t| t.name == name)
}

fn kinds(list: &[NodeKind]) -> String {
    if list.is_empty() {
        "any".to_string()
    } else {
        list.iter().map(|k| k.name()).collect::<Vec<_>>().join(", ")
    }
}

/// The table as Markdown (the README's topic list): one row per topic.
pub fn topics_markdown() -> String {
    let mut out = String::from("| topic | type | QoS | from | to | what |\n|---|---|---|---|---|---|\n");
    for t in ALL_TOPICS {
        let shown = if t.name.starts_with('/') { t.name.to_string() } else { format!("<ns>/{}", t.name) };
        out.push_str(&format!(
            "| `{shown}` | `{}` | {} | {} | {} | {} |\n",
            t.type_name,
            t.qos.describe(),
            kinds(t.producers),
            kinds(t.consumers),
            t.doc
        ));
    }
    out.push_str(
        "\n`<ns>` is the worker's namespace (e.g. `/vt/w1`). DDS topics are `rt/` + the name without its leading `/`, \
         types `valvetrack_msgs::msg::dds_::X_`; a chunked topic `T` is carried by `T/chunks` \
         (`valvetrack_msgs/msg/Chunk`) and acknowledged on `T/acks` (`valvetrack_msgs/msg/ChunkAck`).\n",
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_lists_every_topic_once_with_its_type() {
        let md = topics_markdown();
        assert_eq!(ALL_TOPICS.len(), 19);
        for t in ALL_TOPICS {
            let shown = if t.name.starts_with('/') { t.name.to_string() } else { format!("<ns>/{}", t.name) };
            let row = format!("| `{shown}` | `{}` |", t.type_name);
            assert_eq!(md.matches(&row).count(), 1, "{row}");
        }
        assert_eq!(md.lines().filter(|l| l.starts_with("| `")).count(), ALL_TOPICS.len());
    }

    #[test]
    fn names_are_unique_and_resolve_in_a_namespace() {
        for (i, a) in ALL_TOPICS.iter().enumerate() {
            assert!(ALL_TOPICS[i + 1..].iter().all(|b| b.name != a.name), "{}", a.name);
        }
        assert_eq!(CASE_INFO.resolve("/vt/w1"), "/vt/w1/case/info");
        assert_eq!(CASE_INFO.resolve("/"), "/case/info");
        assert_eq!(WORKERS.resolve("/vt/w1"), "/valvetrack/workers");
        assert_eq!(OPEN_FRAME.package_and_type(), ("valvetrack_msgs", "Volume"));
    }

    #[test]
    fn large_topics_are_the_chunked_ones() {
        let large: Vec<&str> = ALL_TOPICS.iter().filter(|t| t.is_large()).map(|t| t.name).collect();
        assert_eq!(
            large,
            [
                "case/open_frame",
                "case/closed_frame",
                "case/open_segmentation",
                "case/closed_segmentation",
                "direct/registration",
                "fe/closure",
                "tracking/result",
                "strain/result"
            ]
        );
        let with = |consumers: &'static [NodeKind]| TopicSpec { consumers, ..OPEN_FRAME };
        assert_eq!(with(&[Register]).consumers_phrase(), "the register node");
        assert_eq!(with(&[Medial, Register]).consumers_phrase(), "the medial or register node");
        assert_eq!(with(&[Fesim, Register, Strain]).consumers_phrase(), "the fesim, register or strain node");
        assert_eq!(with(&[]).consumers_phrase(), "a subscriber");
    }

    #[test]
    fn case_data_is_transient_local_depth_one() {
        let p = CASE_INFO.qos.profile();
        assert_eq!(p.durability, Durability::TransientLocal);
        assert_eq!(p.history, History::KeepLast { depth: 1 });
        assert_eq!(PROGRESS.qos.profile().history, History::KeepLast { depth: 32 });
        assert_eq!(WORKERS.qos.profile().durability, Durability::Volatile);
    }

    #[test]
    fn the_readme_lists_the_topics_as_this_table_has_them() {
        let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
        let table = topics_markdown();
        assert!(readme.contains(&table), "README.md must contain the topic table exactly:\n{table}");
    }
}
