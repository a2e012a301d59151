//! `valvetrack run`: the whole FEM-augmented pipeline on one case (DESIGN §1).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use vt_case::Modality;
use vt_observe::Observer;
use vt_phantom::{Age, CaseSpec, ImageSize, ValveType};
use vt_pipeline::PipelineParams;

/// Track the valve from open to closed and measure leaflet strain.
///
/// Steps: direct registration open → closed; medial surface of the open leaflets; annulus
/// motion through the direct registration; FE closure; the FE frames as binary images,
/// registered pairwise; the synthetic closed image; its registration to the real closed
/// image; the proposed closed segmentation and the tracked closed mesh; strain (exact and
/// paper modes); evaluation against the closed segmentation and a phantom's truth/ when
/// present. Writes into --out: report.json, the meshes (VTK, with strain arrays), the
/// segmentations (NIfTI) and every transform (transforms/, Greedy-compatible).
///
/// Without CASE, the built-in default phantom (full-size adult trileaflet TEE) is written
/// to OUT/case/ and run.
///
/// By default the case runs on the node graph of launch_configs/single_case.yaml (ingest,
/// medial, fesim, register, strain and a coordinator as separate processes talking ROS 2 over
/// DDS on a private domain of this machine's loopback); --in-process runs the same steps in
/// this process (for debugging). Both give the same report and files.
#[derive(clap::Args)]
pub struct Args {
    /// The case manifest (case.yaml); default: the built-in phantom.
    case: Option<PathBuf>,
    /// Output directory (created if needed).
    #[arg(long)]
    out: PathBuf,
    /// Pipeline parameters as JSON (any subset of the keys of parameters.json).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Target edge length of the medial mesh (mm), overriding --params (paper: 0.4).
    #[arg(long)]
    edge_mm: Option<f64>,
    /// Run the steps in this process instead of on the node graph.
    #[arg(long)]
    in_process: bool,
    /// Record every message of the run into this directory (default: OUT/recording;
    /// `valvetrack audit` re-computes it). On the graph, its record node writes it.
    #[arg(long, value_name = "PATH", conflicts_with = "no_record")]
    record: Option<PathBuf>,
    /// Do not record the run.
    #[arg(long)]
    no_record: bool,
    /// With --in-process: record meshes, transforms and results only, without the image and
    /// label volumes (the recording's metadata says images_included: false).
    #[arg(long, requires = "in_process", conflicts_with = "no_record")]
    no_images: bool,
    /// Run the graph with DDS Security from this SROS2 keystore (`valvetrack keystore`; one enclave per
    /// node: /vt/ingest, /vt/medial, /vt/fesim, /vt/register, /vt/strain, /vt/coordinator).
    #[arg(long, value_name = "KEYSTORE", conflicts_with = "in_process")]
    secure: Option<PathBuf>,
    /// Also show the run in Rerun, written to this .rrd file (on the graph: an inspect node
    /// logs the messages live; --in-process: the run's recording is logged, as `valvetrack view`).
    #[cfg(feature = "rerun")]
    #[arg(long, value_name = "FILE.rrd", conflicts_with_all = ["rerun_connect", "rerun_spawn", "no_record"])]
    rerun: Option<PathBuf>,
    /// Also show the run in a running Rerun viewer or server (rerun+http://127.0.0.1:9876/proxy).
    #[cfg(feature = "rerun")]
    #[arg(long, value_name = "URL", conflicts_with_all = ["rerun_spawn", "no_record"])]
    rerun_connect: Option<String>,
    /// Also show the run in a Rerun viewer started from PATH (needs a display).
    #[cfg(feature = "rerun")]
    #[arg(long, conflicts_with = "no_record")]
    rerun_spawn: bool,
}

/// The paper's parameters, or those of a JSON file (any subset of parameters.json's keys).
pub fn load_params(path: Option<&Path>) -> Result<PipelineParams> {
    let Some(path) = path else { return Ok(PipelineParams::default()) };
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: pipeline parameters", path.display()))
}

pub fn run(args: Args, observer: &dyn Observer) -> Result<()> {
    let mut params = load_params(args.params.as_deref())?;
    if let Some(edge) = args.edge_mm {
        params.medial.edge_mm = edge;
    }
    let manifest = match &args.case {
        Some(path) => path.clone(),
        None => {
            let spec = CaseSpec {
                valve: ValveType::Tav,
                age: Age::Adult,
                modality: Modality::Tee,
                seed: 1,
                size: ImageSize::Full,
            };
            let dir = args.out.join("case");
            vt_phantom::write_case(&spec, &dir, observer)
                .with_context(|| format!("writing the default phantom to {}", dir.display()))?
                .manifest
        }
    };
    let (case, warnings) = vt_case::Case::load(&manifest)?;
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    #[cfg(feature = "rerun")]
    let rerun = super::view::rerun_sink(args.rerun.as_deref(), args.rerun_connect.as_deref(), args.rerun_spawn);
    let report = if args.in_process {
        let record = (!args.no_record).then(|| args.record.clone().unwrap_or_else(|| args.out.join("recording")));
        let report =
            super::audit::run_in_process(&case, &params, &args.out, record.as_deref(), !args.no_images, observer)?;
        #[cfg(feature = "rerun")]
        if let (Some(sink), Some(record)) = (&rerun, &record) {
            super::view::view(record, sink)?;
        }
        report
    } else {
        let mut graph = graph_file()?;
        graph.security = args.secure.as_deref().map(vt_launch::SecuritySpec::enforce);
        #[cfg(feature = "rerun")]
        let graph = match &rerun {
            Some(sink) => super::view::with_inspect_node(graph, sink)?,
            None => graph,
        };
        let record = (!args.no_record).then(|| args.record.clone().unwrap_or_else(|| args.out.join("recording")));
        run_on_graph(graph, &manifest, &args.out, &params, record.as_deref())?
    };
    print_summary(&report);
    println!("  written to {}", args.out.display());
    Ok(())
}

/// The single-case launch file, built in so the binary runs anywhere.
const SINGLE_CASE_GRAPH: &str = include_str!("../../launch_configs/single_case.yaml");

/// The built-in single-case graph.
fn graph_file() -> Result<vt_launch::LaunchFile> {
    Ok(vt_launch::LaunchFile::from_str(SINGLE_CASE_GRAPH, "single_case.yaml (built in)")?)
}

/// Runs the case on `graph` (the single-case node graph) and reads back its report.
fn run_on_graph(
    mut graph: vt_launch::LaunchFile,
    manifest: &Path,
    out: &Path,
    params: &PipelineParams,
    record: Option<&Path>,
) -> Result<vt_report::CaseReport> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let out = out.canonicalize().with_context(|| format!("resolving {}", out.display()))?;
    // The graph's record node writes the recording (without a path it only relays the report,
    // which the graph's ingest waits for: see single_case.yaml).
    if let Some(dir) = record {
        if std::fs::read_dir(dir).is_ok_and(|mut entries| entries.next().is_some()) {
            bail!("{}: already holds files; a recording goes into a new or empty directory (--record)", dir.display());
        }
        let dir = std::path::absolute(dir).with_context(|| format!("resolving {}", dir.display()))?;
        graph.apply_set(&format!("record.path={}", yaml_string(&dir)))?;
    }
    let manifest = manifest.canonicalize().with_context(|| format!("resolving {}", manifest.display()))?;
    // The coordinator reads the parameters from a file; keep it beside the outputs.
    let params_file = out.join("parameters.request.json");
    vt_atomic_file::write_bytes(&params_file, params.canonical_json()?.as_bytes())?;
    for (key, value) in [
        ("cases", yaml_list(&manifest)),
        ("out", yaml_string(&out)),
        ("params", yaml_string(&params_file)),
        ("out_per_case", "false".to_string()),
    ] {
        graph.apply_set(&format!("coordinator.{key}={value}"))?;
    }
    let options = vt_launch::GraphOptions { handle_signals: true, ..Default::default() };
    let outcome = vt_launch::Graph::start(&graph, options)?.wait();
    let _ = std::fs::remove_file(&params_file);
    if !outcome.success() {
        let failed: Vec<String> = outcome.failures().map(|n| format!("{} ({})", n.name, n.describe())).collect();
        bail!("the node graph failed: {}", failed.join(", "));
    }
    if let Some(dir) = record {
        println!("  recorded to {}", dir.display());
    }
    let report = out.join("report.json");
    vt_report::read_report(&report).with_context(|| format!("reading {}", report.display()))
}

/// A path as a one-element YAML flow list.
fn yaml_list(path: &Path) -> String {
    format!("[{}]", yaml_string(path))
}

/// A path as a quoted YAML string (paths may hold YAML punctuation).
fn yaml_string(path: &Path) -> String {
    serde_json::to_string(&path.display().to_string()).unwrap_or_default()
}

fn print_summary(report: &vt_report::CaseReport) {
    println!("{} ({}, {})", report.case_id, report.group, report.modality);
    if let Some(s) = &report.segmentation {
        println!(
            "  MSD direct {:.2} mm → proposed {:.2} mm ({:+.0} %); Dice {:.3} → {:.3}",
            s.direct.msd_mm,
            s.proposed.msd_mm,
            -100.0 * s.improvement,
            s.direct.dice,
            s.proposed.dice
        );
    }
    if let Some(strain) = &report.strain {
        for (mode, table) in [("exact", &strain.exact), ("paper", &strain.paper)] {
            for (leaflet, s) in table {
                println!(
                    "  {mode:<5} {leaflet:<4} areal {:6.1} %  effective {:6.1} %  magnitude {:6.1} %",
                    100.0 * s.areal.mean,
                    100.0 * s.effective.mean,
                    100.0 * s.gl_magnitude.mean
                );
            }
        }
    }
    if let Some(t) = &report.truth {
        println!("  tracked mesh to the true closed surface: {:.2} mm", t.tracked_mesh_msd_mm);
    }
    for e in &report.errors {
        println!("  step {} failed: {}", e.step, e.message);
    }
    let times: Vec<String> = report.timings_s.iter().map(|(k, v)| format!("{k} {v:.1} s")).collect();
    println!("  times: {}", times.join(", "));
}
