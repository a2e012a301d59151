//! The pipeline's steps between messages (issue 7): what a node process runs when its
//! inputs arrive, with no DDS here. The node processes move the messages over DDS; the
//! in-process path ([`run_in_process`]) runs the same functions with every message passed
//! through its CDR, so both give the report `vt_pipeline::run_case` gives.
//!
//! - [`convert`]: lossless conversions between vt-msgs messages and the pipeline's types;
//!   decoding checks the message and names the message type and field of a problem.
//! - [`ingest`], [`direct`], [`medial`], [`fe`], [`tracking`], [`strain`], [`report`]: one
//!   function per node step, messages in → message out, header filled and sealed. A failed
//!   pipeline step is a message with `outcome.ok = false`, not an error.
//! - [`strain_marker`]: the tracked closed valve with strain colours as a
//!   `visualization_msgs/Marker` (Foxglove), a function of the tracking and strain messages.
//! - [`run_in_process`]: the steps chained, returning the report and the CDR of every
//!   message in the order made (what a recording holds).

mod context;
mod convergence;
pub mod convert;
mod error;
mod in_process;
mod marker;
mod report;
mod steps;

pub use context::{case_parameters, is_skipped, CaseMeta, StepContext, FRAME_ID, SKIPPED, VERSION};
pub use convergence::ConvergenceWatch;
pub use error::GraphError;
pub use in_process::{nodes, roles, run_in_process, MessageLog};
pub use marker::{strain_marker, MarkerMeasure, MarkerStyle};
pub use report::report;
pub use steps::{direct, fe, ingest, medial, strain, tracking, CaseInputMessages, DIRECT_STEP};

#[cfg(test)]
mod convert_tests;
