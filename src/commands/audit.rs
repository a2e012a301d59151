//! `valvetrack audit REC`, and the recording of an in-process run (`valvetrack run
//! --in-process`), both through vt-audit.

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::{bail, Context, Result};
use vt_observe::Observer;
use vt_pipeline::PipelineParams;

/// Re-compute every step of a recorded run and compare it with the recording.
///
/// Reads every message of the recording (its directory or its .mcap file), groups them by
/// case and run, checks that each message's bytes hash to its own content hash, that the
/// parameters of case/info hash to every message's parameters_hash and that every
/// message's inputs are recorded messages of its run (the ones its step takes), then
/// re-computes each step from the recorded inputs with the recorded parameters and compares
/// content hashes (step durations, the report's out_dir and timings are left out). Prints a
/// per-step table and a field-by-field difference report where a step differs; exits with 1
/// on any mismatch, naming the step.
#[derive(clap::Args)]
pub struct Args {
    /// The recording: its directory (with metadata.yaml) or its .mcap file.
    recording: PathBuf,
    /// Re-compute only these steps (ingest, direct, medial, fe, tracking, strain, report);
    /// repeatable. Every message is still checked against its hash and its inputs.
    #[arg(long = "step", value_name = "STEP")]
    steps: Vec<String>,
}

pub fn run(args: Args) -> Result<()> {
    let steps = args
        .steps
        .iter()
        .map(|name| {
            vt_audit::Step::parse(name).with_context(|| {
                let names: Vec<&str> = vt_audit::Step::ALL.iter().map(|s| s.name()).collect();
                format!("--step {name}: expected one of {}", names.join(", "))
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let report = vt_audit::audit(&args.recording, &vt_audit::AuditOptions { steps })
        .with_context(|| format!("auditing {}", args.recording.display()))?;
    print!("{}", report.table());
    if !report.passed() {
        bail!("audit failed:\n  {}", report.failures().join("\n  "));
    }
    Ok(())
}

/// Runs a case through the node steps in this process (vt-graph's in-process graph: the
/// same files as `run_case` + `write_outputs`) and, unless `record` is `None`, records every
/// message it made into that directory (the graph's topic names in namespace /vt); without
/// `images`, the image and label volumes are left out and the metadata says so.
pub fn run_in_process(
    case: &vt_case::Case,
    params: &PipelineParams,
    out: &Path,
    record: Option<&Path>,
    images: bool,
    observer: &dyn Observer,
) -> Result<vt_report::CaseReport> {
    if let Some(dir) = record {
        if std::fs::read_dir(dir).is_ok_and(|mut entries| entries.next().is_some()) {
            bail!("{}: already holds files; a recording goes into a new or empty directory (--record)", dir.display());
        }
    }
    let start_ns = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64);
    let run_id = format!("{}-{start_ns}", std::process::id());
    let (report, log) = vt_graph::run_in_process(case, params, out, &run_id, observer)
        .with_context(|| format!("running the pipeline on {}", case.dir.display()))?;
    if let Some(dir) = record {
        let started = std::time::Instant::now();
        let mut info =
            vt_audit::run_info(&params.canonical_json()?, std::slice::from_ref(&case.manifest.case_id), start_ns);
        info.images_included = images;
        let mut items = vt_audit::in_process_messages(&log, vt_audit::DEFAULT_NAMESPACE)?;
        if !images {
            items = vt_audit::without_images(items);
        }
        let summary = vt_audit::record_messages(dir, &info, items)
            .with_context(|| format!("recording the run into {}", dir.display()))?;
        println!(
            "  recorded {} messages ({} bytes) in {:.2} s to {}",
            summary.message_count,
            summary.file_bytes,
            started.elapsed().as_secs_f64(),
            summary.dir.display()
        );
    }
    Ok(report)
}
