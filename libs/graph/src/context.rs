//! What every step shares: the run's identity ([`StepContext`]), the case's metadata from
//! its [`CaseInfo`] message, headers with provenance, and step outcomes (ran, failed, or
//! skipped because an earlier step failed).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{SystemTime, UNIX_EPOCH};

use vt_msgs::{CaseHeader, CaseInfo, CaseMessage, ConvergenceSeries, Header, Provenance, StepOutcome, Time};
use vt_observe::Observer;
use vt_pipeline::PipelineParams;
use vt_report::StepError;

use crate::GraphError;

/// The world frame of every case message: RAS millimetres.
pub const FRAME_ID: &str = "ras";

/// The valvetrack version in every provenance.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// How a skipped step's outcome error begins; the report leaves such outcomes out of its
/// errors (the step that failed is listed once, by its own message).
pub const SKIPPED: &str = "skipped: ";

/// Who is running a step, for which case and run.
pub struct StepContext<'a> {
    pub case_id: &'a str,
    pub run_id: &'a str,
    /// The node (or in-process step) named in the provenance of what it makes.
    pub node: &'a str,
    /// The run's parameters; each step checks that the case's `parameters_json` is these.
    pub params: &'a PipelineParams,
    pub observer: &'a dyn Observer,
}

impl StepContext<'_> {
    /// A header for a message computed from messages with these headers.
    pub fn header(&self, inputs: &[&CaseHeader]) -> Result<CaseHeader, GraphError> {
        let nanos = SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64);
        Ok(CaseHeader {
            header: Header { stamp: Time::from_nanos(nanos), frame_id: FRAME_ID.to_string() },
            case_id: self.case_id.to_string(),
            run_id: self.run_id.to_string(),
            provenance: Provenance {
                node: self.node.to_string(),
                version: VERSION.to_string(),
                parameters_hash: self.params.hash()?,
                input_hashes: inputs.iter().map(|h| h.provenance.content_hash.clone()).collect(),
                content_hash: String::new(),
            },
        })
    }

    /// Fills the header of `message` (made from `inputs`) and seals its content hash.
    pub fn finish<T: CaseMessage>(&self, mut message: T, inputs: &[&CaseHeader]) -> Result<T, GraphError> {
        *message.case_header_mut() = self.header(inputs)?;
        vt_msgs::seal(&mut message)?;
        Ok(message)
    }

    /// The case's metadata, checked against this run (case id, parameters).
    pub fn case_meta(&self, info: &CaseInfo) -> Result<CaseMeta, GraphError> {
        let meta = CaseMeta::from_msg(info)?;
        if meta.case_id != self.case_id {
            return Err(GraphError::Inconsistent(format!(
                "CaseInfo is for case `{}`, this step runs case `{}`",
                meta.case_id, self.case_id
            )));
        }
        if meta.params != *self.params {
            return Err(GraphError::Inconsistent(format!(
                "CaseInfo parameters (hash {}) are not this run's (hash {})",
                meta.params.hash()?,
                self.params.hash()?
            )));
        }
        Ok(meta)
    }
}

/// What a [`CaseInfo`] says, parsed.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseMeta {
    pub case_id: String,
    pub case_dir: PathBuf,
    pub out_dir: PathBuf,
    pub group: String,
    pub modality: String,
    /// Leaflet name → label.
    pub labels: BTreeMap<String, u16>,
    pub thickness_mm: f64,
    pub pressure_mmhg: f64,
    pub params: PipelineParams,
    pub has_closed_segmentation: bool,
    pub has_imported_surface: bool,
}

impl CaseMeta {
    /// Parses and checks a CaseInfo: one label per leaflet name, parameters that parse,
    /// validate, are canonical and hash to the header's `parameters_hash`.
    pub fn from_msg(info: &CaseInfo) -> Result<CaseMeta, GraphError> {
        let bad = |field: &str, problem: String| GraphError::malformed::<CaseInfo>(field, problem);
        if info.leaflet_names.len() != info.leaflet_labels.len() {
            return Err(bad(
                "leaflet_labels",
                format!("{} labels for {} leaflet names", info.leaflet_labels.len(), info.leaflet_names.len()),
            ));
        }
        let labels: BTreeMap<String, u16> =
            info.leaflet_names.iter().cloned().zip(info.leaflet_labels.iter().copied()).collect();
        if labels.len() != info.leaflet_names.len() || labels.is_empty() {
            return Err(bad(
                "leaflet_names",
                format!("{:?}: expected distinct names, at least one", info.leaflet_names),
            ));
        }
        let params = case_parameters(info)?;
        Ok(CaseMeta {
            case_id: info.header.case_id.clone(),
            case_dir: PathBuf::from(&info.case_dir),
            out_dir: PathBuf::from(&info.out_dir),
            group: info.group.clone(),
            modality: info.modality.clone(),
            labels,
            thickness_mm: info.thickness_mm,
            pressure_mmhg: info.pressure_mmhg,
            params,
            has_closed_segmentation: info.has_closed_segmentation,
            has_imported_surface: info.has_imported_surface,
        })
    }
}

/// The pipeline parameters a CaseInfo carries (what a node builds its [`StepContext`] from):
/// `parameters_json` must parse, validate, be canonical and hash to the header's
/// `parameters_hash`.
pub fn case_parameters(info: &CaseInfo) -> Result<PipelineParams, GraphError> {
    let bad = |field: &str, problem: String| GraphError::malformed::<CaseInfo>(field, problem);
    let params: PipelineParams =
        serde_json::from_str(&info.parameters_json).map_err(|e| bad("parameters_json", e.to_string()))?;
    params.validate().map_err(|e| bad("parameters_json", e.to_string()))?;
    if params.canonical_json()? != info.parameters_json {
        return Err(bad("parameters_json", "is not the canonical JSON of the parameters it holds".into()));
    }
    let hash = params.hash()?;
    if hash != info.header.provenance.parameters_hash {
        return Err(bad(
            "header.provenance.parameters_hash",
            format!("{} is not the hash {hash} of parameters_json", info.header.provenance.parameters_hash),
        ));
    }
    Ok(params)
}

/// The outcome of a step that ran.
pub fn outcome<T>(
    step: &str,
    result: &Result<T, StepError>,
    duration_s: f64,
    convergence: Vec<ConvergenceSeries>,
) -> StepOutcome {
    let (step, ok, error) = match result {
        Ok(_) => (step.to_string(), true, String::new()),
        Err(e) => (e.step.clone(), false, e.message.clone()),
    };
    StepOutcome { step, ok, error, duration_s, convergence }
}

/// The outcome of `step` skipped because an input's step failed (`None` when every input
/// is fine): it names the step that failed first, also through skipped inputs.
pub fn skipped(step: &str, inputs: &[&StepOutcome]) -> Option<StepOutcome> {
    let failed = inputs.iter().find(|o| !o.ok)?;
    let error = if failed.error.starts_with(SKIPPED) {
        failed.error.clone()
    } else {
        format!("{SKIPPED}step `{}` failed", failed.step)
    };
    Some(StepOutcome { step: step.to_string(), ok: false, error, ..Default::default() })
}

/// Whether an outcome is a skip (not an error of its own).
pub fn is_skipped(outcome: &StepOutcome) -> bool {
    !outcome.ok && outcome.error.starts_with(SKIPPED)
}

/// The report's error of a failed (not skipped) outcome.
pub fn step_error(outcome: &StepOutcome) -> Option<StepError> {
    (!outcome.ok && !is_skipped(outcome))
        .then(|| StepError { step: outcome.step.clone(), message: outcome.error.clone() })
}
