//! `valvetrack replay REC`: a recording back onto DDS (the replay node, vt-replay-node, as a
//! one-node graph: this binary links no DDS).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use vt_launch::{DomainSpec, Graph, GraphOptions, LaunchFile, LaunchNode, NodeArgs, NodeKind, ParamValue};

/// Re-publish a recording on DDS with its original timing.
///
/// Every valvetrack message of the recording (its directory or its .mcap file), or those of
/// --topics, goes out on its recorded topic at its recorded time since the first, with the
/// graph's QoS and chunked transport, so a fresh graph (or any ROS 2 tool) consumes it as if
/// live. To run a recorded case again on a graph started with `valvetrack launch` (without its
/// ingest and coordinator):
///
///   valvetrack replay REC --topics inputs --out DIR --domain-id 42
///
/// The replay starts once every topic has its readers: by default its consumers in the graph
/// (case/open_frame: the medial and register nodes, …), --readers N for another count (a
/// recorder, a ROS 2 tool), --no-wait for none; a large message also waits for their
/// acknowledgements. Exit status: 0 when every message went out, 1 otherwise, 128 + the signal
/// when stopped.
#[derive(clap::Args)]
pub struct Args {
    /// The recording: its directory (with metadata.yaml) or its .mcap file.
    recording: PathBuf,
    /// Speed: 2 replays twice as fast as recorded, 0.5 half as fast.
    #[arg(long, default_value_t = 1.0)]
    rate: f64,
    /// Topics to replay, comma separated, relative to the namespace (case/info, strain/marker, …)
    /// or absolute; `inputs` = the case's inputs as ingest publishes them. Default: all.
    #[arg(long, value_delimiter = ',')]
    topics: Vec<String>,
    /// Start again after the last message, until stopped (Ctrl-C).
    #[arg(long = "loop")]
    repeat: bool,
    /// Rewrite the out_dir of every case/info: where the fresh graph writes the case's files
    /// (default: the recorded run's directory, whose files it would replace).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// The DDS domain (default: ROS_DOMAIN_ID, else 0).
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=232))]
    domain_id: Option<u32>,
    /// Publish in this namespace instead of the recorded one.
    #[arg(long)]
    namespace: Option<String>,
    /// Readers every topic waits for before the replay starts (default: its consumers in the graph).
    #[arg(long, value_name = "N", conflicts_with = "no_wait")]
    readers: Option<u32>,
    /// Wait for no reader: every message goes to whoever listens when it is due.
    #[arg(long)]
    no_wait: bool,
    /// How long to wait for the readers, and for one large message's acknowledgements (s).
    #[arg(long, value_name = "S", default_value_t = 60.0)]
    timeout: f64,
    /// Keep the traffic on this machine's loopback (ROS_LOCALHOST_ONLY).
    #[arg(long)]
    localhost_only: bool,
}

pub fn run(args: Args) -> ExitCode {
    match graph(&args) {
        Ok(file) => {
            let options = GraphOptions { handle_signals: true, ..GraphOptions::default() };
            match Graph::start(&file, options) {
                Ok(graph) => super::launch::exit_code(&graph.wait()),
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// The one-node graph that replays `args.recording`.
fn graph(args: &Args) -> Result<LaunchFile> {
    let origin = "valvetrack replay";
    let recording = vt_record::Recording::open(&args.recording)
        .with_context(|| format!("opening the recording {}", args.recording.display()))?;
    let namespace = match &args.namespace {
        Some(ns) => ns.clone(),
        None => vt_audit::recorded_namespace(recording.topics().iter().map(|t| t.name.as_str()))
            .map_err(|e| anyhow::anyhow!("{}: {e}; choose one with --namespace", args.recording.display()))?
            .with_context(|| format!("{}: holds no valvetrack topic", args.recording.display()))?,
    };
    // The selection is checked here, before any node starts.
    vt_audit::select_topics(&args.topics, &namespace).map_err(anyhow::Error::msg)?;
    let path =
        std::path::absolute(&args.recording).with_context(|| format!("resolving {}", args.recording.display()))?;
    let mut node = NodeArgs::new(NodeKind::Replay);
    node.set_namespace(origin, &namespace)?;
    let mut set = |name: &str, value: ParamValue| node.set(origin, "replay", name, value);
    set("recording", ParamValue::Str(path.display().to_string()))?;
    set("rate", ParamValue::Double(args.rate))?;
    set("topics", ParamValue::StrList(args.topics.clone()))?;
    set("loop", ParamValue::Bool(args.repeat))?;
    set("transfer_timeout_s", ParamValue::Double(args.timeout))?;
    let readers = if args.no_wait { Some(0) } else { args.readers };
    set("readers", ParamValue::Int(readers.map_or(-1, i64::from)))?;
    if let Some(out) = &args.out {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        let out = out.canonicalize().with_context(|| format!("resolving {}", out.display()))?;
        set("out_dir", ParamValue::Str(out.display().to_string()))?;
    }
    Ok(LaunchFile {
        origin: origin.to_string(),
        name: "replay".to_string(),
        domain_id: args.domain_id.map_or(DomainSpec::Env, DomainSpec::Id),
        localhost_only: args.localhost_only,
        namespace,
        stop_timeout_s: 5.0,
        nodes: vec![LaunchNode { args: node, restart: Default::default(), stops_graph: true }],
        security: None,
    })
}
