//! What the node processes (`nodes/*`) share: the ProcessCase action on both sides, pipeline
//! progress as Progress messages, the collection of a case's input messages, and the main
//! function every node runs (arguments, runtime, shutdown, exit status).
//!
//! The nodes themselves are thin: each takes its inputs from topics, calls one vt-graph step
//! per case, and publishes the step's message.

pub mod case_action;
mod node;
mod progress;
mod steps;

pub use node::{forward, forward_large, min_readers, next_input, node_main, progress_sender, Runs, KEEP_RUNS};
pub use progress::ProgressObserver;
pub use steps::{run_params, shared, SharedLarge, StepRunner};

use vt_msgs::{CaseHeader, CaseReport, Time};

/// The wall-clock time as a ROS time.
pub fn now() -> Time {
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    Time::from_nanos(nanos.min(u64::MAX as u128) as u64)
}

/// The header of a message about (case, run) made by `node`.
pub fn header(case_id: &str, run_id: &str, node: &str) -> CaseHeader {
    let mut h = CaseHeader { case_id: case_id.into(), run_id: run_id.into(), ..Default::default() };
    h.header.stamp = now();
    h.header.frame_id = "ras".into();
    h.provenance.node = node.into();
    h.provenance.version = env!("CARGO_PKG_VERSION").into();
    h
}

/// The report of a run that a node could not carry on (a fatal step error): the case ends
/// with it, and the worker returns it as the action's result.
pub fn failure_report(case_id: &str, run_id: &str, node: &str, step: &str, error: &str) -> CaseReport {
    CaseReport {
        header: header(case_id, run_id, node),
        complete: false,
        msd_direct_mm: f64::NAN,
        msd_proposed_mm: f64::NAN,
        dice_direct: f64::NAN,
        dice_proposed: f64::NAN,
        errors: vec![format!("{step}: {error}")],
        ..Default::default()
    }
}

#[doc(hidden)]
pub use vt_msgs as __vt_msgs;

/// Calls `$f::<T>(args)` for the recorded message type named `$type_name` (a type of vt-audit's
/// `RECORDED_TOPICS`); `None` for any other type. The record and replay nodes dispatch on the
/// recorded type names with it; their tests check that it covers vt-audit's map.
#[macro_export]
macro_rules! for_recorded_type {
    ($type_name:expr, $f:ident ( $($arg:expr),* )) => {{
        use $crate::__vt_msgs::RosMessage as _;
        use $crate::__vt_msgs as m;
        match $type_name {
            m::CaseInfo::TYPE_NAME => Some($f::<m::CaseInfo>($($arg),*)),
            m::Volume::TYPE_NAME => Some($f::<m::Volume>($($arg),*)),
            m::TriangleMesh::TYPE_NAME => Some($f::<m::TriangleMesh>($($arg),*)),
            m::DirectRegistration::TYPE_NAME => Some($f::<m::DirectRegistration>($($arg),*)),
            m::MedialModel::TYPE_NAME => Some($f::<m::MedialModel>($($arg),*)),
            m::FeClosure::TYPE_NAME => Some($f::<m::FeClosure>($($arg),*)),
            m::TrackingResult::TYPE_NAME => Some($f::<m::TrackingResult>($($arg),*)),
            m::StrainResult::TYPE_NAME => Some($f::<m::StrainResult>($($arg),*)),
            m::CaseReport::TYPE_NAME => Some($f::<m::CaseReport>($($arg),*)),
            m::Marker::TYPE_NAME => Some($f::<m::Marker>($($arg),*)),
            _ => None,
        }
    }};
}
