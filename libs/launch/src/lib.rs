//! vt-launch: the node graph as processes.
//!
//! - [`catalogue`]: which node kinds exist, their binaries and parameters (the single source).
//! - [`node_args`]: the ROS 2 style command line (`--ros-args -r __node:=… -p k:=v`) the launcher writes and
//!   every node binary parses.
//! - [`file`]: launch files (YAML), validated against the catalogue, with `--set node.param=value` overrides.
//! - [`supervisor`]: runs a graph as child processes — prefixed output, restarts by policy, signal forwarding,
//!   clean stop (SIGTERM, timeout, SIGKILL, reap).
//!
//! No DDS here: this crate only starts processes. The nodes open the DDS participants.

pub mod builtin;
pub mod catalogue;
pub mod error;
pub mod file;
pub mod node_args;
pub mod output;
pub mod param;
mod process;
mod signals;
pub mod supervisor;

pub use builtin::BUILTIN_LAUNCH_FILES;
pub use catalogue::{DefaultValue, NodeKind, ParamSpec, TRANSPORT_PARAMS};
pub use error::LaunchError;
pub use file::{
    DomainSpec, LaunchFile, LaunchNode, Restart, RestartPolicy, SecuritySpec, SecurityStrategy, MAX_DOMAIN_ID,
};
pub use node_args::NodeArgs;
pub use output::{CaptureSink, OutputSink, StdioSink, Stream};
pub use param::{ParamType, ParamValue};
pub use process::NodeExit;
pub use signals::signal_name;
pub use supervisor::{Graph, GraphOptions, GraphOutcome, NodeOutcome, StopReason, NODE_DIR_ENV};
