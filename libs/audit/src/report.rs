//! What an audit found: per run and step a verdict, the hashes, times, problems and the
//! difference report; the per-step table the CLI prints.

use std::fmt::Write;
use std::path::PathBuf;

use crate::audit::short;
use crate::diff::FieldDifference;
use crate::steps::Step;

/// The verdict on one recorded message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Re-computed from the recorded inputs: the same content hash.
    Match,
    /// An ingest message (read from the case files, not re-computed): its bytes, parameters
    /// and (empty) inputs check.
    Input,
    /// Not re-computed because the audit was asked for other steps; the other checks passed.
    NotRerun,
    /// The re-computed message differs from the recorded one.
    Mismatch,
    /// The recorded bytes do not hash to the message's own `content_hash`.
    Corrupt,
    /// The provenance chain is broken (inputs not recorded, or not the step's inputs).
    Chain,
    /// The step function rejected the recorded inputs, or an input is missing.
    Error,
    /// The message the run should have is not in the recording.
    Missing,
    /// Not re-computed: the run's parameters do not check.
    NotRun,
    /// An ingest volume left out of a recording made without images (not a failure).
    NotRecorded,
    /// Not re-computed: an input is a volume the recording (made without images) left out;
    /// the bytes, parameters and provenance checks passed (not a failure).
    InputsNotRecorded,
}

impl Verdict {
    pub fn is_failure(self) -> bool {
        !matches!(
            self,
            Verdict::Match | Verdict::Input | Verdict::NotRerun | Verdict::NotRecorded | Verdict::InputsNotRecorded
        )
    }

    pub fn label(self) -> &'static str {
        match self {
            Verdict::Match => "match",
            Verdict::Input => "input ok",
            Verdict::NotRerun => "not re-run",
            Verdict::Mismatch => "MISMATCH",
            Verdict::Corrupt => "CORRUPT",
            Verdict::Chain => "CHAIN",
            Verdict::Error => "ERROR",
            Verdict::Missing => "MISSING",
            Verdict::NotRun => "NOT RUN",
            Verdict::NotRecorded => "not recorded",
            Verdict::InputsNotRecorded => "inputs not recorded",
        }
    }
}

/// The audit of one recorded message of a step.
#[derive(Debug, Clone, Default)]
pub struct StepAudit {
    pub step: Step,
    /// vt-graph's role of the message.
    pub role: &'static str,
    /// The recorded topic (empty when missing).
    pub topic: String,
    /// The node named in its provenance.
    pub node: String,
    /// Its recorded `content_hash`.
    pub recorded_hash: String,
    /// The content hash of the re-computed message (with the recorded values of the
    /// excluded fields), when the step was re-computed.
    pub recomputed_hash: Option<String>,
    pub verdict: Option<Verdict>,
    /// The step's recorded duration (`outcome.duration_s`), for steps that have one.
    pub run_s: Option<f64>,
    /// How long the re-computation took.
    pub audit_s: Option<f64>,
    /// Whether the provenance chain of the message checks.
    pub chain_ok: bool,
    pub problems: Vec<String>,
    /// Where the recorded and the re-computed message differ.
    pub differences: Vec<FieldDifference>,
}

impl StepAudit {
    pub fn verdict(&self) -> Verdict {
        self.verdict.unwrap_or(Verdict::Error)
    }

    pub fn passed(&self) -> bool {
        !self.verdict().is_failure() && self.chain_ok
    }
}

/// The audit of one run of one case.
#[derive(Debug, Clone, Default)]
pub struct RunAudit {
    pub case_id: String,
    pub run_id: String,
    /// The hash of case/info's parameters (empty when they do not parse).
    pub parameters_hash: String,
    /// Why the parameters do not check (empty when they do).
    pub parameter_problems: Vec<String>,
    /// One row per recorded (or missing) message, in pipeline order.
    pub steps: Vec<StepAudit>,
}

impl RunAudit {
    pub fn passed(&self) -> bool {
        self.parameter_problems.is_empty() && self.steps.iter().all(StepAudit::passed)
    }
}

/// The audit of a recording.
#[derive(Debug, Clone, Default)]
pub struct AuditReport {
    pub path: PathBuf,
    pub runs: Vec<RunAudit>,
    /// Problems of the recording as a whole (incomplete file, undecodable messages).
    pub problems: Vec<String>,
    /// Topics that are not case messages of the pipeline, with their message counts.
    pub ignored_topics: Vec<(String, u64)>,
    /// The recording's `images_included` (true when its metadata does not say).
    pub images_included: bool,
}

impl AuditReport {
    /// Whether every check passed.
    pub fn passed(&self) -> bool {
        self.problems.is_empty() && self.runs.iter().all(RunAudit::passed)
    }

    /// One line per failure, naming the parameters or the step (and its topic).
    pub fn failures(&self) -> Vec<String> {
        let mut out: Vec<String> = self.problems.iter().map(|p| format!("recording: {p}")).collect();
        for run in &self.runs {
            let which = format!("case {} run {}", run.case_id, run.run_id);
            if !run.parameter_problems.is_empty() {
                out.push(format!("parameters ({which}): {}", run.parameter_problems.join("; ")));
            }
            for s in run.steps.iter().filter(|s| !s.passed()) {
                let mut line = format!("step {} ({which}, {}): {}", s.step.name(), s.role, s.verdict().label());
                if let Some(first) = s.problems.first() {
                    let _ = write!(line, ": {first}");
                } else if let Some(d) = s.differences.first() {
                    let _ = write!(line, ": {d}");
                }
                out.push(line);
            }
        }
        out
    }

    /// The per-step table with problems and differences under their rows.
    pub fn table(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "audit of {}", self.path.display());
        for run in &self.runs {
            write_run(&mut out, run);
        }
        for (topic, count) in &self.ignored_topics {
            let _ = writeln!(out, "not audited: {topic} ({count} messages, not a case message of the pipeline)");
        }
        for p in &self.problems {
            let _ = writeln!(out, "recording: {p}");
        }
        let mut skipped: Vec<&str> = self
            .runs
            .iter()
            .flat_map(|r| &r.steps)
            .filter(|s| s.verdict() == Verdict::InputsNotRecorded)
            .map(|s| s.step.name())
            .collect();
        skipped.dedup();
        let verdict = match (self.passed(), skipped.is_empty()) {
            (false, _) => "FAILED".to_string(),
            (true, true) => "passed: every step re-computes bit for bit".to_string(),
            (true, false) => format!(
                "passed: every step whose inputs are recorded re-computes bit for bit; not re-computed (recorded \
                 without images): {}",
                skipped.join(", ")
            ),
        };
        let _ = writeln!(out, "{verdict}");
        out
    }
}

/// Differences shown per row (the rest are counted).
const SHOWN_DIFFERENCES: usize = 12;

fn seconds(s: Option<f64>) -> String {
    s.map_or_else(|| "-".to_string(), |s| format!("{s:.2}"))
}

fn write_run(out: &mut String, run: &RunAudit) {
    let params = if run.parameter_problems.is_empty() { "ok" } else { "FAILED" };
    let _ = writeln!(
        out,
        "case {}  run {}  parameters {} {params}",
        run.case_id,
        run.run_id,
        if run.parameters_hash.is_empty() { "-" } else { short(&run.parameters_hash) }
    );
    for p in &run.parameter_problems {
        let _ = writeln!(out, "    parameters: {p}");
    }
    let _ = writeln!(
        out,
        "  {:<9} {:<9} {:<28} {:<13} {:<13} {:<10} {:>7} {:>7}",
        "step", "node", "topic", "recorded", "recomputed", "verdict", "run s", "audit s"
    );
    for s in &run.steps {
        let recomputed = s.recomputed_hash.as_deref().map_or("-", short);
        let recorded = if s.recorded_hash.is_empty() { "-" } else { short(&s.recorded_hash) };
        let topic = if s.topic.is_empty() { s.role } else { s.topic.as_str() };
        let _ = writeln!(
            out,
            "  {:<9} {:<9} {:<28} {:<13} {:<13} {:<10} {:>7} {:>7}",
            s.step.name(),
            if s.node.is_empty() { "-" } else { &s.node },
            topic,
            recorded,
            recomputed,
            s.verdict().label(),
            seconds(s.run_s),
            seconds(s.audit_s)
        );
        for p in &s.problems {
            let _ = writeln!(out, "      {p}");
        }
        for d in s.differences.iter().take(SHOWN_DIFFERENCES) {
            let _ = writeln!(out, "      differs: {d}");
        }
        if s.differences.len() > SHOWN_DIFFERENCES {
            let _ = writeln!(out, "      … and {} more differing fields", s.differences.len() - SHOWN_DIFFERENCES);
        }
    }
}
