//! valvetrack runs as Rerun streams (issue 8: Rerun inspection). The one place that turns
//! valvetrack messages into Rerun entities; the `inspect` node (live), `valvetrack view`
//! (a recording) and `valvetrack run --rerun` (an in-process run) all go through
//! [`RunLogger`], so each shows the same entities.
//!
//! - [`open`] a stream to a [`RerunSink`] (an `.rrd` file, a viewer over gRPC, a spawned
//!   viewer) with the default layout ([`blueprint`]).
//! - [`RunLogger::log`] / [`RunLogger::log_cdr`]: one message at a time, in arrival order;
//!   [`RunLogger::finish`] flushes and closes (the `.rrd` footer).
//! - [`view_recording`], [`log_message_log`]: whole runs.
//!
//! Entities ([`paths`]), world in RAS mm (`ViewCoordinates::RIGHT_HAND_Z_UP` at `world`):
//! leaflet colours from one AnnotationContext at `/`; the open and closed frames as three
//! orthogonal u8 slices (`slices/<frame>/<plane>/image`, [`slices`]) through the open
//! segmentation's centroid with the manual, direct and proposed segmentations as
//! SegmentationImages; the FE model (`world/medial`, logged, not in the default layout), the FE closure animated on `frame` and
//! `sim_time` (`world/fe/closure`, topology static) and its last frame (`world/fe/final`); the
//! tracked closed valve per strain mode and measure with vertex colours (area-weighted vertex
//! means of the triangle strain on the report figures' colour scales, [`strain_colours`]) and
//! the colour bars (`scales/<mode>`); convergence curves (`convergence/<step>/<stage>/<name>`:
//! costs and residuals; `solver/…`: levels, load factors, time steps, counts; on `iteration`,
//! [`convergence`]); per-leaflet statistics and the scales' ranges
//! (`statistics/table`, markdown), the report (`report`), text logs (`log`).

pub mod convergence;
mod error;
mod logger;
mod message;
pub mod paths;
mod recording;
mod sink;
pub mod slices;
pub mod strain_colours;

pub use error::RerunError;
pub use logger::{statistics_markdown, LogSummary, RunLogger};
pub use message::RunMessage;
pub use recording::{log_message_log, view_recording};
pub use sink::{blueprint, open, RerunSink, APPLICATION_ID, FLUSH_TIMEOUT};
