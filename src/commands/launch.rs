//! `valvetrack launch`: run a launch file's node graph as child processes until it ends.

use std::path::PathBuf;
use std::process::ExitCode;

use vt_launch::{signal_name, Graph, GraphOptions, GraphOutcome, LaunchFile, StopReason};

/// Run a graph of nodes from a launch file (launch_configs/*.yaml).
///
/// Starts every node as a child process (binaries from $VALVETRACK_NODE_DIR, else beside this
/// executable) with its output prefixed by `[name] `, restarts nodes by their policy, forwards
/// SIGINT/SIGTERM to the nodes and stops the graph cleanly (SIGTERM, stop_timeout_s, SIGKILL).
/// Exit status: 0 when no node failed, 1 when one did (or could not start), 2 for a bad launch
/// file or --set, 128 + the signal when stopped by SIGINT/SIGTERM.
#[derive(clap::Args)]
pub struct Args {
    /// The launch file (YAML).
    file: PathBuf,
    /// Override a node parameter, `node.param=value` (value read by the parameter's type; lists as [a, b]).
    #[arg(long = "set", value_name = "NODE.PARAM=VALUE")]
    set: Vec<String>,
    /// Run the graph in this namespace instead of the file's (each worker on a domain needs its own).
    #[arg(long)]
    namespace: Option<String>,
    /// Run the graph on this DDS domain instead of the file's `domain_id`.
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=232))]
    domain_id: Option<u32>,
    /// Run every node with DDS Security from this SROS2 keystore (enclave = the node's fully qualified
    /// name, strategy Enforce), as the launch file's `security:` does; every enclave is checked first.
    #[arg(long, value_name = "KEYSTORE")]
    secure: Option<PathBuf>,
}

const EXIT_NODE_FAILED: u8 = 1;
const EXIT_BAD_FILE: u8 = 2;

pub fn run(args: Args) -> ExitCode {
    let file = match load(&args) {
        Ok(file) => file,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(EXIT_BAD_FILE);
        }
    };
    let options = GraphOptions { handle_signals: true, ..GraphOptions::default() };
    let outcome = match Graph::start(&file, options) {
        Ok(graph) => graph.wait(),
        Err(e) => {
            eprintln!("error: {}: {e}", file.origin);
            return ExitCode::from(EXIT_NODE_FAILED);
        }
    };
    exit_code(&outcome)
}

fn load(args: &Args) -> Result<LaunchFile, vt_launch::LaunchError> {
    let mut file = LaunchFile::load(&args.file)?;
    if let Some(ns) = &args.namespace {
        file.set_namespace(ns)?;
    }
    if let Some(id) = args.domain_id {
        file.domain_id = vt_launch::DomainSpec::Id(id);
    }
    for assignment in &args.set {
        file.apply_set(assignment)?;
    }
    if let Some(keystore) = &args.secure {
        file.security = Some(vt_launch::SecuritySpec::enforce(keystore));
    }
    Ok(file)
}

/// Names every failed node with its status; a clean stop by signal exits 128 + the signal, as a shell would.
pub(crate) fn exit_code(outcome: &GraphOutcome) -> ExitCode {
    for node in outcome.failures() {
        eprintln!("error: node `{}` failed ({})", node.name, node.describe());
    }
    if !outcome.success() {
        return ExitCode::from(EXIT_NODE_FAILED);
    }
    match outcome.reason {
        StopReason::Signal(signal) => {
            eprintln!("graph `{}` stopped by {}", outcome.graph, signal_name(signal));
            ExitCode::from(128u8.saturating_add(signal.clamp(0, 127) as u8))
        }
        _ => ExitCode::SUCCESS,
    }
}
