//! The audit of a recording: every case message read and checked (its bytes hash to its
//! recorded `content_hash`), grouped by case and run; per run the parameters checked (case/info's
//! `parameters_json` is canonical and hashes to every message's `parameters_hash`), every
//! step's message re-computed from the recorded inputs with the vt-graph step function and
//! compared by content hash (a field-by-field difference report where they differ), and the
//! provenance chain checked (each message's `input_hashes` are the content hashes of the
//! recorded messages its step function takes, in its order).
//!
//! What a comparison leaves out, and why: the header of every message (stamps, run ids;
//! `content_hash` excludes it by definition); `outcome.duration_s` of a step's message (the
//! wall time the step took in the run: `content_hash` zeroes it, and it is adopted here only
//! so the difference report does not list it); for the report, `out_dir` (the audit writes the
//! report's files into a temporary directory, not over the run's outputs) and report.json's
//! `timings_s` (the wall times of the run's steps). The audit puts the recorded values of
//! these into the re-computed message before hashing, so everything else must match bit for
//! bit. The report step also reads the phantom's `truth/` next to the case (`case_dir`), which
//! is not a message: without it the re-computed report has no truth comparison and differs.
//! A recording made without images is audited as `no_images.rs` says.

use std::collections::BTreeMap;
use std::path::Path;
use std::time::Instant;

use vt_graph::{roles, StepContext};
use vt_msgs::CaseInfo;
use vt_record::Recording;

use crate::diff::differences;
use crate::marker::{audit_marker, belongs_to_a_run, decode_marker, RecordedMarker};
use crate::message::CaseMsg;
use crate::no_images::Unrecorded;
use crate::report::{AuditReport, RunAudit, StepAudit, Verdict};
use crate::steps::{recompute, RunMessages, Step};
use crate::topics::topic_for_name;
use crate::AuditError;

/// What to re-compute.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct AuditOptions {
    /// The steps to re-compute (every step when empty). The other steps' messages are still
    /// checked (bytes against their hash, parameters, provenance chain).
    pub steps: Vec<Step>,
}

/// One recorded case message.
#[derive(Debug, Clone)]
pub(crate) struct Recorded {
    pub topic: String,
    pub role: &'static str,
    pub message: CaseMsg,
    /// The content hash of the recorded bytes (decoded).
    pub actual_hash: String,
}

impl Recorded {
    pub fn claimed_hash(&self) -> &str {
        &self.message.header().provenance.content_hash
    }
}

/// Audits the recording at `path` (its directory or `.mcap` file).
pub fn audit(path: &Path, options: &AuditOptions) -> Result<AuditReport, AuditError> {
    let recording = Recording::open(path)?;
    let mut report = AuditReport { path: path.to_path_buf(), ..Default::default() };
    if let Some(t) = recording.truncated() {
        report
            .problems
            .push(format!("the recording is incomplete (readable up to byte {} of {})", t.offset, t.file_bytes));
    }
    let mut runs: BTreeMap<(String, String), Vec<Recorded>> = BTreeMap::new();
    let mut ignored: BTreeMap<String, u64> = BTreeMap::new();
    let mut markers: Vec<RecordedMarker> = Vec::new();
    for message in recording.messages() {
        let message = message?;
        let topic_info = &recording.topics()[message.topic_index];
        let Some(topic) = topic_for_name(&message.topic).filter(|t| t.type_name == topic_info.type_name) else {
            *ignored.entry(message.topic.to_string()).or_default() += 1;
            continue;
        };
        if topic.role == roles::STRAIN_MARKER {
            match decode_marker(&message.topic, &message.data) {
                Ok(marker) => markers.push(RecordedMarker {
                    topic: message.topic.to_string(),
                    log_time_ns: message.log_time_ns,
                    bytes: message.data.to_vec(),
                    marker,
                }),
                Err(e) => report.problems.push(format!("step strain ({}): {e}: it cannot be audited", topic.role)),
            }
            continue;
        }
        let decoded = match CaseMsg::decode(&message.topic, topic.type_name, &message.data) {
            Ok(Some(m)) => m,
            Ok(None) => continue,
            Err(e) => {
                let step = Step::of_role(topic.role).map_or("?", Step::name);
                let at = message.log_time_ns;
                report
                    .problems
                    .push(format!("step {step} ({}): {e} (log time {at} ns): it cannot be audited", topic.role));
                continue;
            }
        };
        let actual_hash = decoded.content_hash()?;
        let key = (decoded.header().case_id.clone(), decoded.header().run_id.clone());
        let recorded = Recorded { topic: message.topic.to_string(), role: topic.role, message: decoded, actual_hash };
        runs.entry(key).or_default().push(recorded);
    }
    report.ignored_topics = ignored.into_iter().collect();
    if runs.is_empty() && report.problems.is_empty() {
        return Err(AuditError::NoCaseMessages(path.display().to_string()));
    }
    for m in markers.iter().filter(|m| !belongs_to_a_run(m, runs.values().flatten())) {
        report.problems.push(format!(
            "{} at log time {} ns shows no recorded strain result (case `{}`)",
            m.topic, m.log_time_ns, m.marker.ns
        ));
    }
    let recording_parameters = recording.info().map(|i| i.parameters_json.clone()).filter(|p| !p.is_empty());
    report.images_included = recording.info().is_none_or(|i| i.images_included);
    for ((case_id, run_id), messages) in runs {
        let parameters = recording_parameters.as_deref();
        let images = report.images_included;
        report.runs.push(audit_run(case_id, run_id, &messages, &markers, parameters, options, images)?);
    }
    Ok(report)
}

/// One message per role: duplicates with the same content are one message; different
/// messages for one role are a problem of that role's step.
fn by_role(messages: &[Recorded]) -> (BTreeMap<&'static str, &Recorded>, Vec<(&'static str, String)>) {
    let mut chosen: BTreeMap<&'static str, &Recorded> = BTreeMap::new();
    let mut problems = Vec::new();
    for m in messages {
        match chosen.get(m.role) {
            None => {
                chosen.insert(m.role, m);
            }
            Some(first) if first.actual_hash == m.actual_hash && first.claimed_hash() == m.claimed_hash() => {}
            Some(_) => problems.push((m.role, format!("more than one different {} message in this run", m.role))),
        }
    }
    (chosen, problems)
}

fn audit_run(
    case_id: String,
    run_id: String,
    messages: &[Recorded],
    markers: &[RecordedMarker],
    recording_parameters: Option<&str>,
    options: &AuditOptions,
    images_included: bool,
) -> Result<RunAudit, AuditError> {
    let (chosen, duplicates) = by_role(messages);
    let unrecorded = Unrecorded { images_included, chosen: &chosen };
    let mut run = RunAudit { case_id: case_id.clone(), run_id: run_id.clone(), ..Default::default() };
    let info = chosen.get(roles::INFO).and_then(|r| match &r.message {
        CaseMsg::Info(i) => Some(i),
        _ => None,
    });
    let params = check_parameters(info, messages, recording_parameters, &mut run);
    let view: RunMessages = chosen.iter().map(|(role, r)| (*role, &r.message)).collect();
    let work = tempfile::tempdir().map_err(AuditError::TempDir)?;
    for step in Step::ALL {
        for &role in step.outputs() {
            let Some(recorded) = chosen.get(role) else {
                if unrecorded.role(role) && is_expected(step, role, info) {
                    run.steps.push(StepAudit::not_recorded(step, role));
                } else if is_expected(step, role, info) {
                    run.steps.push(StepAudit::missing(step, role));
                }
                continue;
            };
            let mut row = StepAudit::new(step, recorded);
            row.problems.extend(duplicates.iter().filter(|(r, _)| *r == role).map(|(_, p)| p.clone()));
            check_chain(step, recorded, info, &chosen, messages, &unrecorded, &mut row);
            let selected = options.steps.is_empty() || options.steps.contains(&step);
            let absent = unrecorded.inputs(step, info);
            match (&params, step) {
                (_, Step::Ingest) => {}
                (_, _) if !selected => row.verdict = row.verdict.or(Some(Verdict::NotRerun)),
                (None, _) => row.verdict = row.verdict.or(Some(Verdict::NotRun)),
                (Some(_), _) if !absent.is_empty() => row.inputs_not_recorded(&absent),
                (Some(params), _) => {
                    let ctx = StepContext {
                        case_id: &case_id,
                        run_id: &run_id,
                        node: &recorded.message.header().provenance.node,
                        params,
                        observer: &vt_observe::Silent,
                    };
                    let out_dir = work.path().join(step.name());
                    rerun(step, recorded, &view, &ctx, &out_dir, &mut row)?;
                }
            }
            run.steps.push(row.finish());
        }
        if step == Step::Strain {
            let rerun = options.steps.is_empty() || options.steps.contains(&step);
            run.steps.extend(audit_marker(&chosen, markers, rerun)?);
        }
    }
    Ok(run)
}

/// Whether a message of `role` should be in the run (optional inputs as the CaseInfo says).
fn is_expected(step: Step, role: &str, info: Option<&CaseInfo>) -> bool {
    match role {
        roles::CLOSED_SEGMENTATION => info.is_some_and(|i| i.has_closed_segmentation),
        roles::IMPORTED_SURFACE => info.is_some_and(|i| i.has_imported_surface),
        _ => step != Step::Ingest || info.is_some() || role == roles::INFO,
    }
}

/// The run's parameters, if case/info's check: canonical JSON that hashes to its
/// `parameters_hash`, the same hash in every message, the recording's metadata the same text.
fn check_parameters(
    info: Option<&CaseInfo>,
    messages: &[Recorded],
    recording_parameters: Option<&str>,
    run: &mut RunAudit,
) -> Option<vt_pipeline::PipelineParams> {
    let Some(info) = info else {
        run.parameter_problems.push("no case/info message in this run: the parameters are unknown".into());
        return None;
    };
    let params = match vt_graph::case_parameters(info) {
        Ok(p) => p,
        Err(e) => {
            run.parameter_problems.push(format!("case/info: {e}"));
            return None;
        }
    };
    let hash = match params.hash() {
        Ok(h) => h,
        Err(e) => {
            run.parameter_problems.push(format!("case/info parameters: {e}"));
            return None;
        }
    };
    run.parameters_hash = hash.clone();
    for m in messages.iter().filter(|m| m.message.header().provenance.parameters_hash != hash) {
        run.parameter_problems.push(format!(
            "{}: parameters_hash {} is not the hash {} of case/info's parameters_json",
            m.topic,
            short(&m.message.header().provenance.parameters_hash),
            short(&hash)
        ));
    }
    if recording_parameters.is_some_and(|p| p != info.parameters_json) {
        run.parameter_problems
            .push("the recording's metadata parameters_json is not case/info's parameters_json".to_string());
    }
    run.parameter_problems.is_empty().then_some(params)
}

/// A hash prefix for messages and the table.
pub(crate) fn short(hash: &str) -> &str {
    hash.get(..12).unwrap_or(hash)
}

/// The provenance chain of one message: every input hash is a recorded message of this run,
/// and the inputs are the step's (by role, in its order).
fn check_chain(
    step: Step,
    recorded: &Recorded,
    info: Option<&CaseInfo>,
    chosen: &BTreeMap<&'static str, &Recorded>,
    messages: &[Recorded],
    unrecorded: &Unrecorded,
    row: &mut StepAudit,
) {
    let given = &recorded.message.header().provenance.input_hashes;
    let expected_roles = info.map(|i| step.expected_inputs(i));
    // The position of a volume a recording without images left out: its hash cannot be looked up.
    let unrecorded_at = |n: usize| expected_roles.as_ref().and_then(|r| r.get(n)).is_some_and(|r| unrecorded.role(r));
    for (n, hash) in given.iter().enumerate() {
        if !messages.iter().any(|m| m.claimed_hash() == hash) && !unrecorded_at(n) {
            row.problems.push(format!("input hash {} is not a recorded message of this run", short(hash)));
            row.chain_ok = false;
        }
    }
    let Some(expected_roles) = &expected_roles else { return };
    let expected: Vec<Option<&str>> =
        expected_roles.iter().map(|role| chosen.get(role).map(|r| r.claimed_hash())).collect();
    let matches = expected.len() == given.len()
        && expected.iter().zip(given).enumerate().all(|(n, (e, g))| *e == Some(g.as_str()) || unrecorded_at(n));
    if !matches {
        let named: Vec<String> = given
            .iter()
            .map(|h| {
                chosen
                    .iter()
                    .find(|(_, r)| r.claimed_hash() == h)
                    .map_or_else(|| short(h).to_string(), |(role, _)| role.to_string())
            })
            .collect();
        row.problems.push(format!(
            "inputs are [{}], the {} step takes [{}]",
            named.join(", "),
            step.name(),
            expected_roles.join(", ")
        ));
        row.chain_ok = false;
    }
}

/// Re-computes the step, puts the recorded values of the excluded fields into it, and
/// compares.
fn rerun(
    step: Step,
    recorded: &Recorded,
    view: &RunMessages,
    ctx: &StepContext,
    out_dir: &Path,
    row: &mut StepAudit,
) -> Result<(), AuditError> {
    let started = Instant::now();
    let result = recompute(step, view, ctx, out_dir);
    row.audit_s = Some(started.elapsed().as_secs_f64());
    let mut made = match result {
        Ok(m) => m,
        Err(e) => {
            row.problems.push(e);
            row.verdict = row.verdict.or(Some(Verdict::Error));
            return Ok(());
        }
    };
    adopt_excluded_fields(&recorded.message, &mut made, &mut row.problems)?;
    if let (CaseMsg::Report(r), CaseMsg::Report(m)) = (&recorded.message, &made) {
        note_missing_truth(r, m, &mut row.problems);
    }
    let hash = made.content_hash()?;
    let recomputed_inputs = &made.header().provenance.input_hashes;
    if recomputed_inputs != &recorded.message.header().provenance.input_hashes {
        row.problems.push("the re-computed message's inputs differ from the recorded input_hashes".into());
        row.chain_ok = false;
    }
    if hash != recorded.claimed_hash() || hash != recorded.actual_hash {
        row.differences = differences(&recorded.message, &made)?;
        if hash != recorded.claimed_hash() {
            row.verdict = row.verdict.or(Some(Verdict::Mismatch));
        }
    }
    row.recomputed_hash = Some(hash);
    Ok(())
}

/// The recorded values of the fields a comparison leaves out (see the module docs), put
/// into the re-computed message.
fn adopt_excluded_fields(recorded: &CaseMsg, made: &mut CaseMsg, problems: &mut Vec<String>) -> Result<(), AuditError> {
    if let (Some(r), Some(m)) = (recorded.outcome(), made.outcome_mut()) {
        m.duration_s = r.duration_s;
    }
    if let (CaseMsg::Report(r), CaseMsg::Report(m)) = (recorded, made) {
        m.out_dir = r.out_dir.clone();
        let parsed = (
            serde_json::from_str::<vt_report::CaseReport>(&r.report_json),
            serde_json::from_str::<vt_report::CaseReport>(&m.report_json),
        );
        match parsed {
            (Ok(recorded_report), Ok(mut made_report)) => {
                made_report.timings_s = recorded_report.timings_s;
                m.report_json = vt_graph::convert::report_json(&made_report)
                    .map_err(|e| AuditError::Internal(format!("report.json: {e}")))?;
            }
            (Err(e), _) => problems.push(format!("the recorded report_json does not parse: {e}")),
            (_, Err(e)) => return Err(AuditError::Internal(format!("re-computed report_json: {e}"))),
        }
    }
    Ok(())
}

fn note_missing_truth(recorded: &vt_msgs::CaseReport, made: &vt_msgs::CaseReport, problems: &mut Vec<String>) {
    let has_truth =
        |text: &str| serde_json::from_str::<serde_json::Value>(text).is_ok_and(|v| v.get("truth").is_some());
    if has_truth(&recorded.report_json) && !has_truth(&made.report_json) {
        problems.push(
            "the recorded report compares with the phantom's truth/, which is not next to the case any more (the \
             report step reads it from case_dir)"
                .into(),
        );
    }
}

impl StepAudit {
    fn new(step: Step, recorded: &Recorded) -> StepAudit {
        let header = recorded.message.header();
        let mut row = StepAudit {
            step,
            role: recorded.role,
            topic: recorded.topic.clone(),
            node: header.provenance.node.clone(),
            recorded_hash: recorded.claimed_hash().to_string(),
            run_s: recorded.message.outcome().map(|o| o.duration_s),
            chain_ok: true,
            ..Default::default()
        };
        if recorded.actual_hash != recorded.claimed_hash() {
            row.problems.push(format!(
                "the recorded bytes hash to {}, their header says {}",
                short(&recorded.actual_hash),
                short(recorded.claimed_hash())
            ));
            row.verdict = Some(Verdict::Corrupt);
        }
        row
    }

    fn missing(step: Step, role: &'static str) -> StepAudit {
        StepAudit {
            step,
            role,
            verdict: Some(Verdict::Missing),
            problems: vec![format!("no {role} message in this run")],
            ..Default::default()
        }
    }

    /// The verdict from what was found (match, or an input for ingest, when nothing was).
    fn finish(mut self) -> StepAudit {
        if !self.chain_ok && self.verdict.is_none_or(|v| !v.is_failure()) {
            self.verdict = Some(Verdict::Chain);
        }
        if self.verdict.is_none() {
            self.verdict = Some(if self.step == Step::Ingest { Verdict::Input } else { Verdict::Match });
        }
        self
    }
}
