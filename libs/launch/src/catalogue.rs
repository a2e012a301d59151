//! The node catalogue: the one place that says which node kinds exist, which binary runs each and which
//! parameters each accepts (with type, default and a one-line doc). Launch files, `--set`, the launcher's
//! command lines and every node's own argument parsing all read it.

use std::fmt;

use crate::param::{ParamType, ParamValue};

/// A kind of node process.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum NodeKind {
    Ingest,
    Medial,
    Fesim,
    Register,
    Strain,
    Coordinator,
    Record,
    Inspect,
    Replay,
}

/// A parameter's default, in a form that can live in a `static`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DefaultValue {
    Bool(bool),
    Int(i64),
    Double(f64),
    Str(&'static str),
    StrList(&'static [&'static str]),
}

/// One parameter a node kind accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec {
    pub name: &'static str,
    pub default: DefaultValue,
    pub doc: &'static str,
}

impl ParamSpec {
    pub fn param_type(&self) -> ParamType {
        match self.default {
            DefaultValue::Bool(_) => ParamType::Bool,
            DefaultValue::Int(_) => ParamType::Int,
            DefaultValue::Double(_) => ParamType::Double,
            DefaultValue::Str(_) => ParamType::String,
            DefaultValue::StrList(_) => ParamType::StringList,
        }
    }

    pub fn default_value(&self) -> ParamValue {
        match self.default {
            DefaultValue::Bool(b) => ParamValue::Bool(b),
            DefaultValue::Int(i) => ParamValue::Int(i),
            DefaultValue::Double(x) => ParamValue::Double(x),
            DefaultValue::Str(s) => ParamValue::Str(s.to_string()),
            DefaultValue::StrList(items) => ParamValue::StrList(items.iter().map(|s| s.to_string()).collect()),
        }
    }
}

const fn spec(name: &'static str, default: DefaultValue, doc: &'static str) -> ParamSpec {
    ParamSpec { name, default, doc }
}

/// Parameters of every node: how large payloads cross DDS, and logging.
pub static TRANSPORT_PARAMS: &[ParamSpec] = &[
    spec("chunk_bytes", DefaultValue::Int(1_048_576), "size of one chunk of a large payload (bytes)"),
    spec("chunk_window", DefaultValue::Int(4), "chunks in flight before waiting for acknowledgement"),
    spec("transfer_timeout_s", DefaultValue::Double(60.0), "time allowed for one large payload to arrive (s)"),
    spec("log_level", DefaultValue::Str("info"), "lowest level logged: debug, info, warn, error"),
];

static INGEST_PARAMS: &[ParamSpec] = &[
    spec("worker_name", DefaultValue::Str(""), "name this worker announces; empty = host name and pid"),
    spec("max_cases", DefaultValue::Int(1), "cases this worker accepts at the same time"),
    spec("heartbeat_period_s", DefaultValue::Double(0.5), "period of the worker status message (s)"),
];

static COORDINATOR_PARAMS: &[ParamSpec] = &[
    spec("cases", DefaultValue::StrList(&[]), "case manifests (case.yaml) to process"),
    spec("out", DefaultValue::Str(""), "output directory of the run"),
    spec("out_per_case", DefaultValue::Bool(true), "each case into out/<case id>; false: one case straight into out"),
    spec("params", DefaultValue::Str(""), "path to a PipelineParams JSON; empty = the paper's defaults"),
    spec("max_cases_per_worker", DefaultValue::Int(1), "cases handed to one worker at the same time"),
    spec("worker_timeout_s", DefaultValue::Double(5.0), "silence after which a worker counts as gone (s)"),
    spec("case_timeout_s", DefaultValue::Double(3600.0), "time allowed for one case before it is retried (s)"),
    spec("wait_for_workers_s", DefaultValue::Double(30.0), "time to wait for a first worker before failing (s)"),
    spec("exit_when_done", DefaultValue::Bool(true), "exit once every case has a result"),
    spec("accept_requests", DefaultValue::Bool(true), "accept case requests published by other nodes"),
    spec("resume", DefaultValue::Bool(false), "take a case whose out dir holds its complete report.json as done"),
];

static RECORD_PARAMS: &[ParamSpec] = &[
    spec(
        "path",
        DefaultValue::Str(""),
        "the recording directory (new or empty); with {out_dir} or {case_id} one per run; empty = relay reports only",
    ),
    spec("topics", DefaultValue::StrList(&[]), "topics to record; empty = every valvetrack topic"),
    spec("no_images", DefaultValue::Bool(false), "leave volume messages out of the recording"),
    spec("drain_timeout_s", DefaultValue::Double(3.0), "on stop, how long to wait for the report of a run under way"),
    spec(
        "close_after_s",
        DefaultValue::Double(5.0),
        "per run: how long after its report a run's recording is closed (s)",
    ),
];

static INSPECT_PARAMS: &[ParamSpec] = &[
    spec("rrd", DefaultValue::Str(""), "the Rerun .rrd file to write; empty = none"),
    spec("connect", DefaultValue::Str(""), "a Rerun viewer or server to stream to (rerun+http://127.0.0.1:9876/proxy)"),
    spec("spawn", DefaultValue::Bool(false), "start the Rerun viewer from PATH and stream to it (needs a display)"),
];

static REPLAY_PARAMS: &[ParamSpec] = &[
    spec("recording", DefaultValue::Str(""), "the recording to re-publish: its directory or its .mcap file"),
    spec("rate", DefaultValue::Double(1.0), "speed of the replay: 2 = twice as fast as recorded"),
    spec("topics", DefaultValue::StrList(&[]), "topics to replay (relative names; `inputs` = what ingest publishes); empty = all"),
    spec("loop", DefaultValue::Bool(false), "start again after the last message, until stopped"),
    spec("out_dir", DefaultValue::Str(""), "rewrite the out_dir of each case/info (the fresh graph's files go there); empty = as recorded"),
    spec("readers", DefaultValue::Int(-1), "readers each topic waits for before the replay starts (large messages: and their acks); -1 = its consumers in the graph"),
    spec("linger_s", DefaultValue::Double(2.0), "after the last message, keep the publishers this long for late readers (s)"),
];

impl NodeKind {
    pub const ALL: [NodeKind; 9] = [
        NodeKind::Ingest,
        NodeKind::Medial,
        NodeKind::Fesim,
        NodeKind::Register,
        NodeKind::Strain,
        NodeKind::Coordinator,
        NodeKind::Record,
        NodeKind::Inspect,
        NodeKind::Replay,
    ];

    /// The kind's name in launch files (`node: ingest`).
    pub fn name(self) -> &'static str {
        match self {
            NodeKind::Ingest => "ingest",
            NodeKind::Medial => "medial",
            NodeKind::Fesim => "fesim",
            NodeKind::Register => "register",
            NodeKind::Strain => "strain",
            NodeKind::Coordinator => "coordinator",
            NodeKind::Record => "record",
            NodeKind::Inspect => "inspect",
            NodeKind::Replay => "replay",
        }
    }

    /// The executable that runs a node of this kind.
    pub fn binary(self) -> &'static str {
        match self {
            NodeKind::Ingest => "vt-ingest",
            NodeKind::Medial => "vt-medial-node",
            NodeKind::Fesim => "vt-fesim",
            NodeKind::Register => "vt-register",
            NodeKind::Strain => "vt-strain-node",
            NodeKind::Coordinator => "vt-coordinator",
            NodeKind::Record => "vt-record-node",
            NodeKind::Inspect => "vt-inspect-node",
            NodeKind::Replay => "vt-replay-node",
        }
    }

    pub fn from_name(name: &str) -> Option<NodeKind> {
        NodeKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The kind names, comma separated, for error messages.
    pub fn known_names() -> String {
        NodeKind::ALL.map(|k| k.name()).join(", ")
    }

    /// The parameters of this kind only (without the transport parameters every node has).
    pub fn own_params(self) -> &'static [ParamSpec] {
        match self {
            NodeKind::Ingest => INGEST_PARAMS,
            NodeKind::Coordinator => COORDINATOR_PARAMS,
            NodeKind::Record => RECORD_PARAMS,
            NodeKind::Inspect => INSPECT_PARAMS,
            NodeKind::Replay => REPLAY_PARAMS,
            NodeKind::Medial | NodeKind::Fesim | NodeKind::Register | NodeKind::Strain => &[],
        }
    }

    /// Every parameter a node of this kind accepts: the transport parameters, then its own.
    pub fn params(self) -> impl Iterator<Item = &'static ParamSpec> {
        TRANSPORT_PARAMS.iter().chain(self.own_params())
    }

    pub fn param(self, name: &str) -> Option<&'static ParamSpec> {
        self.params().find(|p| p.name == name)
    }

    /// The parameter names, comma separated, for error messages.
    pub fn known_params(self) -> String {
        self.params().map(|p| p.name).collect::<Vec<_>>().join(", ")
    }
}

impl fmt::Display for NodeKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
