//! `valvetrack cohort`: runs many cases through the pipeline (or reads reports already
//! written) and makes the cohort tables and figures (paper Table 3, Table 4, Fig. 7).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use vt_report::{CaseFailure, CaseOutcome, Cohort};

/// Summarise many cases like the paper: Table 3 (MSD, HD95, Dice per group × modality,
/// direct vs proposed, mean ± SD, next to the paper's numbers), Table 4 (per case) and a
/// Fig. 7-like strain figure.
///
/// Each case CASE.yaml runs into OUT/cases/<case_id>/ (as `valvetrack run --in-process` would,
/// recorded into OUT/cases/<case_id>/recording unless --no-record); a case
/// that fails is listed with its error and does not stop the others. `--jobs` cases run at
/// once, sharing the threads (results do not depend on it).
///
/// Writes cohort.json, cohort.md, cohort.csv (per case × mode × leaflet), cohort_groups.csv
/// (Table 3) and cohort_strain_exact.png / cohort_strain_paper.png. A report that cannot be
/// read is listed as a failed case with its error; the others are still summarised.
#[derive(clap::Args)]
pub struct Args {
    /// Case manifests (case.yaml) to run.
    #[arg(value_name = "CASE")]
    cases: Vec<PathBuf>,
    /// Case output directories holding a report.json (or report.json files themselves).
    #[arg(long = "from-reports", num_args = 1.., value_name = "DIR")]
    from_reports: Vec<PathBuf>,
    /// Pipeline parameters as JSON (as for `valvetrack run --params`).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Cases processed at the same time (each gets an equal share of the threads).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Output directory (created if needed).
    #[arg(long)]
    out: PathBuf,
    /// Do not record the cases (by default each case's messages go to OUT/cases/<case id>/recording,
    /// which `valvetrack audit` re-computes).
    #[arg(long)]
    no_record: bool,
}

/// The report.json of a case directory, or the path itself when it names a file.
fn report_path(path: &Path) -> PathBuf {
    if path.is_dir() {
        path.join("report.json")
    } else {
        path.to_path_buf()
    }
}

fn load(path: &Path) -> CaseOutcome {
    let file = report_path(path);
    vt_report::read_report(&file).map_err(|e| CaseFailure { case: file.display().to_string(), error: e.to_string() })
}

/// Runs one case into OUT/cases/<case id>/ as `valvetrack run --in-process` does, recorded into
/// its `recording/` unless `record` is false; any error becomes the case's listed failure.
fn run_one(manifest: &Path, params: &vt_pipeline::PipelineParams, out: &Path, record: bool) -> CaseOutcome {
    let failure =
        |error: anyhow::Error| CaseFailure { case: manifest.display().to_string(), error: format!("{error:#}") };
    let run = || -> Result<vt_report::CaseReport> {
        let (case, _warnings) = vt_case::Case::load(manifest)?;
        let dir = out.join("cases").join(&case.manifest.case_id);
        let recording = record.then(|| dir.join("recording"));
        super::audit::run_in_process(&case, params, &dir, recording.as_deref(), true, &vt_observe::Silent)
    };
    run().map_err(failure)
}

/// Runs the cases `jobs` at a time, each in its own thread pool, in manifest order.
fn run_cases(args: &Args) -> Result<Vec<CaseOutcome>> {
    if args.cases.is_empty() {
        return Ok(Vec::new());
    }
    let params = super::run::load_params(args.params.as_deref())?;
    let jobs = args.jobs.clamp(1, args.cases.len());
    let threads = (rayon::current_num_threads() / jobs).max(1);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(vec![None; args.cases.len()]);
    std::thread::scope(|scope| -> Result<()> {
        for _ in 0..jobs {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
            let (next, results, params) = (&next, &results, &params);
            scope.spawn(move || loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                let Some(manifest) = args.cases.get(i) else { break };
                let outcome = pool.install(|| run_one(manifest, params, &args.out, !args.no_record));
                match &outcome {
                    Ok(r) => println!("done: {} ({:.0} s)", r.case_id, r.timings_s.get("total").unwrap_or(&0.0)),
                    Err(f) => println!("failed: {}: {}", f.case, f.error),
                }
                if let Ok(mut slots) = results.lock() {
                    slots[i] = Some(outcome);
                }
            });
        }
        Ok(())
    })?;
    let slots = results.into_inner().map_err(|_| anyhow::anyhow!("a case thread panicked"))?;
    Ok(slots.into_iter().flatten().collect())
}

pub fn run(args: Args) -> Result<()> {
    if args.cases.is_empty() && args.from_reports.is_empty() {
        bail!("give case manifests to run, or --from-reports with report directories");
    }
    let mut outcomes = run_cases(&args)?;
    outcomes.extend(args.from_reports.iter().map(|p| load(p)));
    let cohort = Cohort::from_reports(outcomes);
    if cohort.cases.is_empty() {
        let errors: Vec<String> = cohort.failures.iter().map(|f| format!("  {}", f.error)).collect();
        bail!("no report could be read:\n{}", errors.join("\n"));
    }
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let files =
        vt_report::write_cohort(&args.out, &cohort).with_context(|| format!("writing {}", args.out.display()))?;
    println!("{} cases, {} failed", cohort.cases.len(), cohort.failures.len());
    for f in &cohort.failures {
        println!("  failed: {}: {}", f.case, f.error);
    }
    let all = &cohort.all;
    if let (Some(d), Some(p), Some(i)) = (all.direct, all.proposed, all.improvement) {
        println!(
            "MSD over {} evaluated cases: direct {:.2} mm, proposed {:.2} mm, improvement {:.1} % (paper: 3.70 → 2.23 mm, 40 %)",
            all.n_evaluated,
            d.msd_mm.mean,
            p.msd_mm.mean,
            100.0 * i
        );
    }
    for path in
        [&files.markdown, &files.json, &files.cases_csv, &files.groups_csv].into_iter().chain(&files.strain_figures)
    {
        println!("wrote {}", path.display());
    }
    Ok(())
}
