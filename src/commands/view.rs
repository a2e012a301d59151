//! `valvetrack view REC`: a recording as a Rerun stream (vt-rerun), and the `--rerun` sinks
//! `valvetrack run` shares.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use vt_rerun::RerunSink;

/// Show a recorded run in Rerun.
///
/// Reads every message of the recording (its directory or its .mcap file) in log-time order
/// and logs it as valvetrack's inspect node does live: the open and closed frames as three
/// orthogonal slices with the manual, direct and proposed segmentations, the FE closure
/// animated on the `frame` / `sim_time` timelines, the tracked closed valve with areal,
/// effective and magnitude strain colours and their colour bars, convergence curves on the
/// `iteration` timeline, per-leaflet statistics, the report and the step log, with a default
/// layout. Without --connect or --spawn it writes an .rrd file (open it with `rerun FILE.rrd`).
#[derive(clap::Args)]
pub struct Args {
    /// The recording: its directory (with metadata.yaml) or its .mcap file.
    recording: PathBuf,
    /// The .rrd file to write (default: the recording's path with the extension .rrd).
    #[arg(long, value_name = "FILE.rrd", conflicts_with_all = ["connect", "spawn"])]
    out: Option<PathBuf>,
    /// Stream to a running Rerun viewer or server, e.g. rerun+http://127.0.0.1:9876/proxy.
    #[arg(long, value_name = "URL", conflicts_with = "spawn")]
    connect: Option<String>,
    /// Start the Rerun viewer (the `rerun` executable on PATH; needs a display) and stream to it.
    #[arg(long)]
    spawn: bool,
}

/// The sink of a file / URL / spawn choice; `None` when none is given.
pub fn rerun_sink(file: Option<&Path>, connect: Option<&str>, spawn: bool) -> Option<RerunSink> {
    match (file, connect, spawn) {
        (Some(path), _, _) => Some(RerunSink::File(path.to_path_buf())),
        (None, Some(url), _) => Some(RerunSink::Connect(url.to_string())),
        (None, None, true) => Some(RerunSink::Spawn),
        (None, None, false) => None,
    }
}

/// Logs the recording at `recording` to `sink` and prints what went where.
pub fn view(recording: &Path, sink: &RerunSink) -> Result<()> {
    let started = Instant::now();
    let summary = vt_rerun::view_recording(recording, sink)
        .with_context(|| format!("showing {} in Rerun", recording.display()))?;
    println!(
        "  Rerun: {} messages ({} FE frames) logged in {:.2} s to {sink}{}",
        summary.messages,
        summary.fe_frames,
        started.elapsed().as_secs_f64(),
        if summary.other_runs > 0 {
            format!("; {} messages of other runs left out", summary.other_runs)
        } else {
            String::new()
        }
    );
    Ok(())
}

pub fn run(args: Args) -> Result<()> {
    let default_file = || {
        let base = args.recording.as_path();
        let base =
            if base.extension().is_some_and(|e| e == "mcap") { base.with_extension("") } else { base.to_path_buf() };
        let name = base.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "recording".into());
        base.with_file_name(format!("{name}.rrd"))
    };
    let sink = rerun_sink(args.out.as_deref(), args.connect.as_deref(), args.spawn)
        .unwrap_or_else(|| RerunSink::File(default_file()));
    view(&args.recording, &sink)
}

/// `graph` with an inspect node (vt-inspect-node) in its namespace that logs the run's
/// messages live to `sink`.
pub fn with_inspect_node(mut graph: vt_launch::LaunchFile, sink: &RerunSink) -> Result<vt_launch::LaunchFile> {
    use vt_launch::{NodeArgs, NodeKind, ParamValue};
    let origin = "valvetrack run --rerun";
    let mut args = NodeArgs::new(NodeKind::Inspect);
    args.set_name(origin, "inspect")?;
    args.set_namespace(origin, &graph.namespace)?;
    let (name, value) = match sink {
        RerunSink::File(path) => {
            let path = std::path::absolute(path).with_context(|| format!("resolving {}", path.display()))?;
            ("rrd", ParamValue::Str(path.display().to_string()))
        }
        RerunSink::Connect(url) => ("connect", ParamValue::Str(url.clone())),
        RerunSink::Spawn => ("spawn", ParamValue::Bool(true)),
    };
    args.set(origin, "inspect", name, value)?;
    graph.nodes.push(vt_launch::LaunchNode { args, restart: Default::default(), stops_graph: false });
    Ok(graph)
}
