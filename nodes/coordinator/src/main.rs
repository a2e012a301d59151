//! The coordinator: hands the cases of a cohort (its `cases` parameter, and any CaseRequest
//! published on /valvetrack/case_requests) to the workers it hears on /valvetrack/workers,
//! at most `max_cases_per_worker` each, through their ProcessCase actions. A worker whose
//! heartbeat stops for `worker_timeout_s` is given up on and its cases go to another
//! worker; the [`ledger`] makes sure each case is reported exactly once. Finished reports go
//! out on /valvetrack/reports; with several cases, the cohort tables are written to `out`.

mod directory;
mod ledger;
mod resume;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use tokio::sync::{mpsc, watch};
use vt_launch::NodeKind;
use vt_msgs::{CaseReport, CaseRequest, ProcessCaseGoal, ProcessCaseResult, WorkerStatus};
use vt_nodes::case_action::{ActionError, CaseActionClient, CaseTimeouts};
use vt_nodes::{forward, node_main};
use vt_ros::{topics, Logger, NodeRuntime};

use directory::Directory;
use ledger::{CaseState, Ledger, Verdict};

/// Attempts per case before it is reported failed (a worker lost, a goal refused, a timeout).
const MAX_ATTEMPTS: u32 = 3;
const TICK: Duration = Duration::from_millis(200);
const GOAL_TIMEOUT: Duration = Duration::from_secs(20);
/// A new worker gets cases only this long after its action client was made: DDS discovery
/// of the action's services (several topics, across machines) must finish first, or the
/// first goal is lost.
const DISCOVERY_GRACE: Duration = Duration::from_secs(3);

fn main() -> ExitCode {
    node_main(NodeKind::Coordinator, run)
}

struct Settings {
    out: PathBuf,
    out_per_case: bool,
    parameters_json: String,
    parameters_hash: String,
    /// Take a waiting case whose out dir holds its complete result as done ([`resume`]).
    resume: bool,
    max_per_worker: usize,
    worker_timeout: Duration,
    timeouts: CaseTimeouts,
    wait_for_workers: Duration,
    exit_when_done: bool,
}

impl Settings {
    fn from_args(args: &vt_launch::NodeArgs) -> anyhow::Result<Settings> {
        let params = match args.get_str("params") {
            "" => vt_pipeline::PipelineParams::default(),
            path => {
                let text = std::fs::read_to_string(path).with_context(|| format!("reading the parameters {path}"))?;
                serde_json::from_str(&text).with_context(|| format!("{path}: pipeline parameters"))?
            }
        };
        params.validate()?;
        let seconds = |name: &str| Duration::from_secs_f64(args.get_f64(name).max(0.0));
        Ok(Settings {
            out: PathBuf::from(args.get_str("out")),
            out_per_case: args.get_bool("out_per_case"),
            parameters_json: params.canonical_json()?,
            parameters_hash: params.hash()?,
            resume: args.get_bool("resume"),
            max_per_worker: args.get_int("max_cases_per_worker").max(1) as usize,
            worker_timeout: seconds("worker_timeout_s"),
            timeouts: CaseTimeouts { goal: GOAL_TIMEOUT, result: seconds("case_timeout_s") },
            wait_for_workers: seconds("wait_for_workers_s"),
            exit_when_done: args.get_bool("exit_when_done"),
        })
    }

    /// Where a case's files go: `out/<case id>`, or `out` itself for a single-case run.
    fn case_out(&self, case_id: &str) -> PathBuf {
        if self.out_per_case {
            self.out.join(case_id)
        } else {
            self.out.clone()
        }
    }
}

enum Event {
    Status(WorkerStatus),
    Request(CaseRequest),
    Ended { case: String, attempt: u32, worker: String, result: Result<ProcessCaseResult, ActionError> },
}

struct Coordinator {
    settings: Settings,
    log: Logger,
    ledger: Ledger,
    directory: Directory,
    /// Action clients by action name, with when each was made.
    clients: HashMap<String, (Arc<CaseActionClient>, Instant)>,
    /// Per worker: set to true when the worker is given up on (its running calls stop).
    lost: HashMap<String, watch::Sender<bool>>,
    run_id: String,
    /// Request id of cases that came as CaseRequests (their report carries it as run id).
    requested: HashMap<String, String>,
}

async fn run(mut rt: NodeRuntime) -> anyhow::Result<()> {
    let (stop, log) = (rt.shutdown().clone(), rt.logger().clone());
    let settings = Settings::from_args(rt.args())?;
    let mut c = Coordinator {
        directory: Directory::new(settings.worker_timeout),
        settings,
        log: log.clone(),
        ledger: Ledger::new(MAX_ATTEMPTS),
        clients: HashMap::new(),
        lost: HashMap::new(),
        run_id: format!("{}-{}", std::process::id(), vt_nodes::now().as_nanos()),
        requested: HashMap::new(),
    };
    let mut failed_early = Vec::new();
    for path in rt.args().get_list("cases").to_vec() {
        if let Err(e) = c.add_case(&path, None, None) {
            log.error(&format!("{e:#}"));
            failed_early.push(format!("{e:#}"));
        }
    }
    let (tx, mut events) = mpsc::unbounded_channel();
    forward(rt.subscription(&topics::WORKERS)?, tx.clone(), Event::Status, stop.clone(), log.clone());
    if rt.args().get_bool("accept_requests") {
        forward(rt.subscription(&topics::CASE_REQUESTS)?, tx.clone(), Event::Request, stop.clone(), log.clone());
    }
    let published = rt.publisher::<CaseReport>(&topics::REPORTS)?;
    let started = Instant::now();
    let mut tick = tokio::time::interval(TICK);
    log.info(&format!("coordinator up on domain {}: {} case(s) queued", rt.domain_id(), c.ledger.cases().len()));
    loop {
        tokio::select! {
            _ = stop.wait() => {
                if !c.ledger.finished() {
                    log.warn("stopped before every case finished");
                }
                break;
            }
            _ = tick.tick() => {}
            Some(event) = events.recv() => {
                if let Some(report) = c.handle(event) {
                    if let Err(e) = published.publish(report).await {
                        log.warn(&format!("report not published: {e}"));
                    }
                }
            }
        }
        c.check_workers(&mut rt)?;
        if c.settings.resume {
            c.adopt_finished();
        }
        c.start_cases(&tx);
        let (done, failed, running, waiting) = c.ledger.counts();
        if c.settings.exit_when_done
            && c.ledger.finished()
            && (running, waiting) == (0, 0)
            && !c.ledger.cases().is_empty()
        {
            log.info(&format!("all cases finished: {done} done, {failed} failed"));
            break;
        }
        if c.directory.ever_seen() == 0 && waiting > 0 && started.elapsed() > c.settings.wait_for_workers {
            bail!(
                "no worker answered on domain {} within {:.0} s: is a worker graph running with the same ROS_DOMAIN_ID \
                 (and can its multicast reach this machine)?",
                rt.domain_id(),
                c.settings.wait_for_workers.as_secs_f64()
            );
        }
    }
    c.write_cohort()?;
    let failures: Vec<String> = c
        .ledger
        .cases()
        .iter()
        .filter_map(|case| match &case.state {
            CaseState::Failed { error } => Some(format!("{}: {error}", case.id)),
            _ => None,
        })
        .chain(failed_early)
        .collect();
    if !failures.is_empty() {
        bail!("{} case(s) failed:\n  {}", failures.len(), failures.join("\n  "));
    }
    if !c.ledger.finished() {
        bail!("stopped with cases unfinished");
    }
    Ok(())
}

impl Coordinator {
    /// Queues the case at `path` (a directory or its case.yaml), named by its manifest;
    /// `out` overrides where its files go (a CaseRequest's out_dir).
    fn add_case(&mut self, path: &str, out: Option<&str>, request_id: Option<&str>) -> anyhow::Result<String> {
        let manifest = vt_case::manifest_path(Path::new(path));
        let (case, _) = vt_case::Case::load(&manifest).with_context(|| format!("case {path}"))?;
        let id = case.manifest.case_id.clone();
        let out = match out {
            Some(dir) if !dir.is_empty() => PathBuf::from(dir),
            _ => self.settings.case_out(&id),
        };
        self.ledger.add(&id, &manifest.display().to_string(), &out.display().to_string())?;
        if let Some(r) = request_id {
            self.requested.insert(id.clone(), r.to_string());
        }
        Ok(id)
    }

    /// Handles one event; returns a report to publish.
    fn handle(&mut self, event: Event) -> Option<CaseReport> {
        match event {
            Event::Status(status) => {
                self.directory.heard(status, Instant::now());
                None
            }
            Event::Request(request) => {
                match self.add_case(&request.case_path, Some(&request.out_dir), Some(&request.request_id)) {
                    Ok(id) => self.log.info(&format!("request {}: case {id} queued", request.request_id)),
                    Err(e) => self.log.error(&format!("request {} refused: {e:#}", request.request_id)),
                }
                None
            }
            Event::Ended { case, attempt, worker, result } => self.ended(&case, attempt, &worker, result),
        }
    }

    fn ended(
        &mut self,
        case: &str,
        attempt: u32,
        worker: &str,
        result: Result<ProcessCaseResult, ActionError>,
    ) -> Option<CaseReport> {
        let result = match result {
            Ok(r) => r,
            Err(e) => {
                if self.ledger.abandon(case, attempt, &e.to_string()) {
                    self.log.warn(&format!("case {case} attempt {attempt} on {worker}: {e}; it will run again"));
                } else {
                    self.log.warn(&format!("case {case} attempt {attempt} on {worker}: {e}"));
                }
                return None;
            }
        };
        let error = (!result.ok).then(|| result.error.clone());
        let ok = result.ok;
        match self.ledger.finish(case, attempt, worker, error) {
            Verdict::Ignored(why) => {
                self.log.warn(&why);
                None
            }
            Verdict::Accepted => {
                let mut report = result.report;
                self.log.info(&summary_line(case, worker, ok, &report));
                if let Some(request) = self.requested.get(case) {
                    report.header.run_id = request.clone();
                }
                Some(report)
            }
        }
    }

    /// Gives up on workers that stopped answering; makes action clients for new ones.
    fn check_workers(&mut self, rt: &mut NodeRuntime) -> anyhow::Result<()> {
        let now = Instant::now();
        for (name, reason) in self.directory.newly_lost(now) {
            let cases = self.ledger.worker_lost(&name, &reason);
            if let Some(flag) = self.lost.remove(&name) {
                flag.send_replace(true);
            }
            self.log.warn(&format!("worker {name} lost ({reason}); case(s) {cases:?} go back to the queue"));
        }
        for worker in self.directory.alive(now) {
            if !self.clients.contains_key(&worker.action) {
                let client = CaseActionClient::new(rt.ros_node(), &worker.action)?;
                self.clients.insert(worker.action.clone(), (Arc::new(client), now));
                self.log.info(&format!(
                    "worker {} found ({}, {} case(s) at a time)",
                    worker.worker, worker.host, worker.capacity
                ));
            }
        }
        Ok(())
    }

    /// With `resume`: every waiting case whose out dir holds its complete result (made with
    /// these parameters) is done without running it. Checked on every tick, so it covers the
    /// cases finished before a restart and also the case a killed coordinator had in flight:
    /// its worker finishes it (the result goes to the dead coordinator, the files to the out
    /// dir) while this one waits for the worker ([`Directory::slots`] and [`Self::held`]),
    /// then it is taken from its files instead of running a second time.
    fn adopt_finished(&mut self) {
        let waiting: Vec<(String, String)> = self
            .ledger
            .cases()
            .iter()
            .filter(|c| c.state == CaseState::Waiting)
            .map(|c| (c.id.clone(), c.out_dir.clone()))
            .collect();
        for (id, out_dir) in waiting {
            let found = resume::finished_report(
                Path::new(&out_dir),
                &id,
                &self.settings.parameters_hash,
                env!("CARGO_PKG_VERSION"),
            );
            if found.is_ok() && self.ledger.adopt(&id, "its out dir") {
                self.log.info(&format!(
                    "case {id} done: complete in {out_dir} (report.json, same parameters), not run again"
                ));
            }
        }
    }

    /// Cases this coordinator waits with: a live worker runs them, but not for this ledger
    /// (for a coordinator that was restarted, or an attempt given up on while the worker was
    /// unreachable). Starting them elsewhere would run them twice at once into one out dir.
    fn held(&self, now: Instant) -> std::collections::BTreeSet<String> {
        self.directory
            .alive(now)
            .into_iter()
            .flat_map(|s| s.active_cases.iter().filter(|case| !self.ledger.runs_on(&s.worker, case)).cloned())
            .collect()
    }

    /// Starts every case that has a worker with room.
    fn start_cases(&mut self, events: &mpsc::UnboundedSender<Event>) {
        let now = Instant::now();
        let ready = |action: &str| {
            self.clients.get(action).is_some_and(|(_, since)| now.duration_since(*since) >= DISCOVERY_GRACE)
        };
        let slots: Vec<_> = self
            .directory
            .slots(now, |worker, case| self.ledger.runs_on(worker, case))
            .into_iter()
            .filter(|slot| self.directory.status(&slot.name).is_some_and(|s| ready(&s.action)))
            .collect();
        let held = self.held(now);
        while let Some((case, worker, attempt)) =
            self.ledger.assign_where(&slots, self.settings.max_per_worker, |id| !held.contains(id))
        {
            let Some(status) = self.directory.status(&worker) else { break };
            let Some(client) = self.clients.get(&status.action).map(|(c, _)| c.clone()) else { break };
            let mut lost = self.lost.entry(worker.clone()).or_insert_with(|| watch::channel(false).0).subscribe();
            let goal = ProcessCaseGoal {
                case_id: case.id.clone(),
                case_path: case.path.clone(),
                out_dir: case.out_dir.clone(),
                parameters_json: self.settings.parameters_json.clone(),
                run_id: format!("{}-{}-{attempt}", self.run_id, case.id),
            };
            self.log.info(&format!("case {} → {worker} (attempt {attempt})", case.id));
            let (events, timeouts, log) = (events.clone(), self.settings.timeouts, self.log.clone());
            tokio::spawn(async move {
                let case_id = goal.case_id.clone();
                let feedback = |f: vt_msgs::ProcessCaseFeedback| {
                    let p = f.progress;
                    if p.fraction == 1.0 {
                        log.info(&format!("case {case_id}: {}", p.message));
                    }
                };
                let gone = async move {
                    while !*lost.borrow() {
                        if lost.changed().await.is_err() {
                            std::future::pending::<()>().await;
                        }
                    }
                };
                let result = client.run(goal, timeouts, feedback, gone).await;
                let _ = events.send(Event::Ended { case: case.id, attempt, worker, result });
            });
        }
    }

    /// With several cases, the cohort tables (Table 3 / 4 rows) from the reports.
    fn write_cohort(&self) -> anyhow::Result<()> {
        if !self.settings.out_per_case || self.ledger.cases().len() < 2 || self.settings.out.as_os_str().is_empty() {
            return Ok(());
        }
        // The action's result is a summary; the full reports are the workers' report.json files.
        let mut outcomes: Vec<vt_report::CaseOutcome> = self
            .ledger
            .cases()
            .iter()
            .filter(|case| matches!(case.state, CaseState::Done { .. }))
            .map(|case| {
                let path = Path::new(&case.out_dir).join("report.json");
                vt_report::read_report(&path)
                    .map_err(|e| vt_report::CaseFailure { case: case.id.clone(), error: e.to_string() })
            })
            .collect();
        for case in self.ledger.cases() {
            if let CaseState::Failed { error } = &case.state {
                outcomes.push(Err(vt_report::CaseFailure { case: case.id.clone(), error: error.clone() }));
            }
        }
        let cohort = vt_report::Cohort::from_reports(outcomes);
        std::fs::create_dir_all(&self.settings.out)
            .with_context(|| format!("creating {}", self.settings.out.display()))?;
        vt_report::write_cohort(&self.settings.out, &cohort)
            .with_context(|| format!("writing the cohort tables to {}", self.settings.out.display()))?;
        Ok(())
    }
}

fn summary_line(case: &str, worker: &str, ok: bool, report: &CaseReport) -> String {
    if !ok {
        return format!("case {case} failed on {worker}: {}", report.errors.join("; "));
    }
    let mut line = format!("case {case} done on {worker}");
    if report.msd_proposed_mm.is_finite() {
        line += &format!(": MSD direct {:.2} mm → proposed {:.2} mm", report.msd_direct_mm, report.msd_proposed_mm);
    }
    if !report.errors.is_empty() {
        line += &format!(" ({} step error(s): {})", report.errors.len(), report.errors.join("; "));
    }
    line
}
