//! The graph in one process: the node steps chained, every message passed through its CDR
//! (`vt_msgs::encode` → `decode`, what DDS does between the node processes), so this path
//! and the multi-process graph compute from the same bytes.

use std::path::Path;

use vt_case::Case;
use vt_msgs::RosMessage;
use vt_observe::Observer;
use vt_pipeline::PipelineParams;

use crate::context::StepContext;
use crate::marker::{strain_marker, MarkerStyle};
use crate::steps::{direct, fe, ingest, medial, strain, tracking, CaseInputMessages};
use crate::{convert, report, GraphError};

/// The topic role of each message (the recorder, issue 8, names its topics from these).
pub mod roles {
    pub const INFO: &str = "case/info";
    pub const OPEN_FRAME: &str = "case/open_frame";
    pub const CLOSED_FRAME: &str = "case/closed_frame";
    pub const OPEN_SEGMENTATION: &str = "case/open_segmentation";
    pub const CLOSED_SEGMENTATION: &str = "case/closed_segmentation";
    pub const IMPORTED_SURFACE: &str = "case/imported_surface";
    pub const DIRECT_REGISTRATION: &str = "direct_registration";
    pub const MEDIAL_MODEL: &str = "medial_model";
    pub const FE_CLOSURE: &str = "fe_closure";
    pub const TRACKING_RESULT: &str = "tracking_result";
    pub const STRAIN_RESULT: &str = "strain_result";
    /// The strain map as a `visualization_msgs/Marker` (not a case message).
    pub const STRAIN_MARKER: &str = "strain_marker";
    pub const CASE_REPORT: &str = "case_report";
}

/// The node names in the provenance of the in-process graph (DESIGN §4's processes).
pub mod nodes {
    pub const INGEST: &str = "ingest";
    pub const MEDIAL: &str = "medial";
    pub const FESIM: &str = "fesim";
    pub const REGISTER: &str = "register";
    pub const STRAIN: &str = "strain";
}

/// (topic role, CDR) of every message, in the order they were made.
pub type MessageLog = Vec<(String, Vec<u8>)>;

/// Encodes `message`, logs its CDR under `role` and returns what the receiver decodes.
fn relay<T: RosMessage>(log: &mut MessageLog, role: &str, message: &T) -> Result<T, GraphError> {
    let bytes = vt_msgs::encode(message)?;
    let received = vt_msgs::decode(&bytes)?;
    log.push((role.to_string(), bytes));
    Ok(received)
}

fn relay_inputs(log: &mut MessageLog, m: &CaseInputMessages) -> Result<CaseInputMessages, GraphError> {
    Ok(CaseInputMessages {
        info: relay(log, roles::INFO, &m.info)?,
        open: relay(log, roles::OPEN_FRAME, &m.open)?,
        closed: relay(log, roles::CLOSED_FRAME, &m.closed)?,
        open_segmentation: relay(log, roles::OPEN_SEGMENTATION, &m.open_segmentation)?,
        closed_segmentation: m
            .closed_segmentation
            .as_ref()
            .map(|s| relay(log, roles::CLOSED_SEGMENTATION, s))
            .transpose()?,
        imported_surface: m.imported_surface.as_ref().map(|s| relay(log, roles::IMPORTED_SURFACE, s)).transpose()?,
    })
}

/// Runs a case through the node steps in this process; writes the same files as
/// `run_case` + `write_outputs` into `out_dir`. Returns the report (decoded from its
/// message) and the CDR of every message in the order made.
pub fn run_in_process(
    case: &Case,
    params: &PipelineParams,
    out_dir: &Path,
    run_id: &str,
    observer: &dyn Observer,
) -> Result<(vt_report::CaseReport, MessageLog), GraphError> {
    let mut log = MessageLog::new();
    let inputs = relay_inputs(&mut log, &ingest(case, params, out_dir, run_id, nodes::INGEST)?)?;
    let case_id = case.manifest.case_id.as_str();
    let ctx = |node| StepContext { case_id, run_id, node, params, observer };
    let info = &inputs.info;
    let (open, closed, seg) = (&inputs.open, &inputs.closed, &inputs.open_segmentation);
    let direct = relay(&mut log, roles::DIRECT_REGISTRATION, &direct(&ctx(nodes::REGISTER), info, open, closed, seg)?)?;
    let imported = inputs.imported_surface.as_ref();
    let medial = relay(&mut log, roles::MEDIAL_MODEL, &medial(&ctx(nodes::MEDIAL), info, seg, imported)?)?;
    let fe = relay(&mut log, roles::FE_CLOSURE, &fe(&ctx(nodes::FESIM), info, &medial, &direct)?)?;
    let tracked = tracking(&ctx(nodes::REGISTER), info, open, closed, seg, &medial, &fe)?;
    let tracking = relay(&mut log, roles::TRACKING_RESULT, &tracked)?;
    let strain = relay(&mut log, roles::STRAIN_RESULT, &strain(&ctx(nodes::STRAIN), info, &medial, &fe, &tracking)?)?;
    if let Some(marker) = strain_marker(&tracking, &strain, MarkerStyle::default())? {
        relay(&mut log, roles::STRAIN_MARKER, &marker)?;
    }
    let made = report(&ctx(nodes::STRAIN), &inputs, &direct, &medial, &fe, &tracking, &strain, out_dir)?;
    let message = relay(&mut log, roles::CASE_REPORT, &made)?;
    Ok((convert::report_from_msg(&message)?, log))
}
