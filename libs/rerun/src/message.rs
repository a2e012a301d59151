//! A valvetrack message of any type the inspection shows, decoded from its CDR by its type
//! name: the case messages through vt-audit's decoding ([`CaseMsg`]), plus the watcher
//! topics (FE frames, progress) that are not case results.

use vt_audit::CaseMsg;
use vt_msgs::{FeFrame, Progress, RosMessage};

use crate::RerunError;

/// One message of a run.
// A run has a dozen of these, each megabytes on the heap: the inline size is noise.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum RunMessage {
    Case(CaseMsg),
    FeFrame(FeFrame),
    Progress(Progress),
}

impl RunMessage {
    /// Decodes `bytes` received or recorded on `topic` as `type_name`; `None` for types the
    /// inspection does not show (heartbeats, requests, chunks).
    pub fn decode(topic: &str, type_name: &str, bytes: &[u8]) -> Result<Option<RunMessage>, RerunError> {
        let decode_err = |e: vt_msgs::MsgError| RerunError::Decode { topic: topic.to_string(), message: e.to_string() };
        Ok(match type_name {
            FeFrame::TYPE_NAME => Some(RunMessage::FeFrame(vt_msgs::decode(bytes).map_err(decode_err)?)),
            Progress::TYPE_NAME => Some(RunMessage::Progress(vt_msgs::decode(bytes).map_err(decode_err)?)),
            _ => CaseMsg::decode(topic, type_name, bytes)?.map(RunMessage::Case),
        })
    }

    /// The (case, run) the message belongs to.
    pub fn case_and_run(&self) -> (&str, &str) {
        let h = match self {
            RunMessage::Case(m) => m.header(),
            RunMessage::FeFrame(m) => &m.header,
            RunMessage::Progress(m) => &m.header,
        };
        (&h.case_id, &h.run_id)
    }
}
