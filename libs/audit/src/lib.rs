//! Recording a valvetrack run and auditing a recording (issue 8: recording and audit).
//!
//! - [`record_messages`] writes a run's messages (CDR as on the wire) into a rosbag2-compatible
//!   recording (vt-record) under the graph's topic names, with `ros2msg` schemas and each
//!   topic's QoS; [`in_process_messages`] turns vt-graph's in-process message log into those
//!   items, [`run_info`] makes the recording's metadata (version, commit, parameters, host,
//!   start time, case ids).
//! - [`topic_for_role`] is the one mapping from vt-graph's message roles to topic names, types
//!   and QoS ([`RECORDED_TOPICS`]), shared by the in-process recorder and the graph's record
//!   node; the names are the graph's own (vt-ros `topics.rs`, checked in the tests).
//! - [`audit`] re-computes every step of every recorded run from its recorded inputs and
//!   parameters with the vt-graph step functions and compares the content hashes, checks every
//!   message's bytes against its own hash, the parameters and the provenance chain, and gives
//!   an [`AuditReport`] (per-step table, failures naming the step, a field-by-field difference
//!   report). What a comparison leaves out, and why, is in the [`audit()`] module docs: step
//!   durations, the report's `out_dir` and `timings_s`, and every header.

mod audit;
mod diff;
mod error;
mod flatten;
mod marker;
mod message;
mod no_images;
mod record;
mod report;
mod rewrite;
mod steps;
mod topics;

pub use audit::{audit, AuditOptions};
pub use diff::{differences, Difference, FieldDifference};
pub use error::AuditError;
pub use message::CaseMsg;
pub use record::{
    host_name, in_process_messages, is_image_topic, record_messages, run_info, without_images, RecordItem, COMMIT,
};
pub use report::{AuditReport, RunAudit, StepAudit, Verdict};
pub use rewrite::rewrite_recording;
pub use steps::Step;
pub use topics::{
    recorded_namespace, select_topics, topic_for_name, topic_for_role, Delivery, RecordedTopic, DEFAULT_NAMESPACE,
    INPUTS_GROUP, RECORDED_TOPICS,
};
