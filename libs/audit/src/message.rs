//! A recorded case message of any of the pipeline's types, decoded from its CDR by its
//! recorded type name, with what the audit needs of every type: its header, content hash,
//! step outcome and a field tree for the difference report.

use std::collections::BTreeMap;

use vt_msgs::{CaseHeader, CaseInfo, CaseMessage, CaseReport, DirectRegistration, FeClosure, MedialModel, RosMessage};
use vt_msgs::{StepOutcome, StrainResult, TrackingResult, TriangleMesh, Volume};

use crate::flatten::{flatten, Leaf};
use crate::AuditError;

/// One decoded case message.
// A run has a dozen of these, each holding megabytes on the heap: the inline size is noise.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum CaseMsg {
    Info(CaseInfo),
    Volume(Volume),
    Mesh(TriangleMesh),
    Direct(DirectRegistration),
    Medial(MedialModel),
    Fe(FeClosure),
    Tracking(TrackingResult),
    Strain(StrainResult),
    Report(CaseReport),
}

/// Runs `$body` with `$m` bound to the typed message inside.
macro_rules! with_message {
    ($value:expr, $m:ident => $body:expr) => {
        match $value {
            CaseMsg::Info($m) => $body,
            CaseMsg::Volume($m) => $body,
            CaseMsg::Mesh($m) => $body,
            CaseMsg::Direct($m) => $body,
            CaseMsg::Medial($m) => $body,
            CaseMsg::Fe($m) => $body,
            CaseMsg::Tracking($m) => $body,
            CaseMsg::Strain($m) => $body,
            CaseMsg::Report($m) => $body,
        }
    };
}

fn decode_as<T: RosMessage>(topic: &str, bytes: &[u8]) -> Result<T, AuditError> {
    vt_msgs::decode(bytes).map_err(|e| AuditError::Decode { topic: topic.to_string(), message: e.to_string() })
}

impl CaseMsg {
    /// Decodes `bytes` recorded on `topic` as `type_name`; `None` for types that are not case
    /// messages of the pipeline (progress, heartbeats, …).
    pub fn decode(topic: &str, type_name: &str, bytes: &[u8]) -> Result<Option<CaseMsg>, AuditError> {
        let m = match type_name {
            CaseInfo::TYPE_NAME => CaseMsg::Info(decode_as(topic, bytes)?),
            Volume::TYPE_NAME => CaseMsg::Volume(decode_as(topic, bytes)?),
            TriangleMesh::TYPE_NAME => CaseMsg::Mesh(decode_as(topic, bytes)?),
            DirectRegistration::TYPE_NAME => CaseMsg::Direct(decode_as(topic, bytes)?),
            MedialModel::TYPE_NAME => CaseMsg::Medial(decode_as(topic, bytes)?),
            FeClosure::TYPE_NAME => CaseMsg::Fe(decode_as(topic, bytes)?),
            TrackingResult::TYPE_NAME => CaseMsg::Tracking(decode_as(topic, bytes)?),
            StrainResult::TYPE_NAME => CaseMsg::Strain(decode_as(topic, bytes)?),
            CaseReport::TYPE_NAME => CaseMsg::Report(decode_as(topic, bytes)?),
            _ => return Ok(None),
        };
        Ok(Some(m))
    }

    pub fn header(&self) -> &CaseHeader {
        with_message!(self, m => m.case_header())
    }

    pub fn type_name(&self) -> &'static str {
        fn name<T: RosMessage>(_: &T) -> &'static str {
            T::TYPE_NAME
        }
        with_message!(self, m => name(m))
    }

    /// The content hash of the message as it is (SHA-256 of its CDR with the header emptied).
    pub fn content_hash(&self) -> Result<String, AuditError> {
        Ok(with_message!(self, m => vt_msgs::content_hash(m))?)
    }

    /// The step outcome of a step's result message.
    pub fn outcome_mut(&mut self) -> Option<&mut StepOutcome> {
        match self {
            CaseMsg::Direct(m) => Some(&mut m.outcome),
            CaseMsg::Medial(m) => Some(&mut m.outcome),
            CaseMsg::Fe(m) => Some(&mut m.outcome),
            CaseMsg::Tracking(m) => Some(&mut m.outcome),
            CaseMsg::Strain(m) => Some(&mut m.outcome),
            _ => None,
        }
    }

    pub fn outcome(&self) -> Option<&StepOutcome> {
        match self {
            CaseMsg::Direct(m) => Some(&m.outcome),
            CaseMsg::Medial(m) => Some(&m.outcome),
            CaseMsg::Fe(m) => Some(&m.outcome),
            CaseMsg::Tracking(m) => Some(&m.outcome),
            CaseMsg::Strain(m) => Some(&m.outcome),
            _ => None,
        }
    }

    /// The message's fields by path, for the difference report.
    pub(crate) fn flatten(&self) -> Result<BTreeMap<String, Leaf>, AuditError> {
        with_message!(self, m => flatten(m))
            .map_err(|e| AuditError::Internal(format!("{} as fields: {e}", self.type_name())))
    }
}
