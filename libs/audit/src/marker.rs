//! The strain marker (`strain/marker`, a `visualization_msgs/Marker` for Foxglove) in the
//! audit. It is not a case message (no case header, no provenance, no content hash): it
//! belongs to the strain result whose stamp it carries (`header.stamp`, with `ns` = the case
//! id; vt-graph's `strain_marker`), so the audit re-computes it from that run's recorded
//! tracking and strain messages and compares the whole CDR, header included, bit for bit.
//! Its row is one of the strain step's (`--steps strain` re-computes it).

use std::collections::BTreeMap;
use std::time::Instant;

use vt_graph::{roles, MarkerStyle};
use vt_msgs::{Marker, StrainResult, TrackingResult};

use crate::audit::Recorded;
use crate::diff::field_differences;
use crate::flatten::flatten;
use crate::message::CaseMsg;
use crate::report::{StepAudit, Verdict};
use crate::steps::Step;
use crate::AuditError;

/// A recorded strain marker.
#[derive(Debug, Clone)]
pub(crate) struct RecordedMarker {
    pub topic: String,
    pub log_time_ns: u64,
    pub bytes: Vec<u8>,
    pub marker: Marker,
}

impl RecordedMarker {
    /// Whether the marker shows this strain result (same case, same stamp).
    fn shows(&self, strain: &StrainResult) -> bool {
        self.marker.ns == strain.header.case_id && self.marker.header.stamp == strain.header.header.stamp
    }
}

pub(crate) fn decode_marker(topic: &str, bytes: &[u8]) -> Result<Marker, AuditError> {
    vt_msgs::decode(bytes).map_err(|e| AuditError::Decode { topic: topic.to_string(), message: e.to_string() })
}

fn strain_of<'a>(chosen: &BTreeMap<&'static str, &'a Recorded>) -> Option<&'a StrainResult> {
    match chosen.get(roles::STRAIN_RESULT).map(|r| &r.message) {
        Some(CaseMsg::Strain(s)) => Some(s),
        _ => None,
    }
}

fn tracking_of<'a>(chosen: &BTreeMap<&'static str, &'a Recorded>) -> Option<&'a TrackingResult> {
    match chosen.get(roles::TRACKING_RESULT).map(|r| &r.message) {
        Some(CaseMsg::Tracking(t)) => Some(t),
        _ => None,
    }
}

/// Whether some run's recorded strain result is the one `marker` shows.
pub(crate) fn belongs_to_a_run<'a>(marker: &RecordedMarker, runs: impl IntoIterator<Item = &'a Recorded>) -> bool {
    runs.into_iter().any(|r| matches!(&r.message, CaseMsg::Strain(s) if marker.shows(s)))
}

/// The row of the run's strain marker: `None` when the run has no successful strain result and
/// no marker claims it (nothing to show, nothing shown).
pub(crate) fn audit_marker(
    chosen: &BTreeMap<&'static str, &Recorded>,
    markers: &[RecordedMarker],
    rerun: bool,
) -> Result<Option<StepAudit>, AuditError> {
    let (Some(strain), Some(tracking)) = (strain_of(chosen), tracking_of(chosen)) else { return Ok(None) };
    let mine: Vec<&RecordedMarker> = markers.iter().filter(|m| m.shows(strain)).collect();
    let started = Instant::now();
    let expected = vt_graph::strain_marker(tracking, strain, MarkerStyle::default());
    let mut row = StepAudit {
        step: Step::Strain,
        role: roles::STRAIN_MARKER,
        // The strain node publishes it with its strain result.
        node: strain.header.provenance.node.clone(),
        chain_ok: true,
        ..Default::default()
    };
    let Some(recorded) = mine.first() else {
        return Ok(match expected {
            Ok(None) => None,
            _ => {
                row.verdict = Some(Verdict::Missing);
                row.problems.push(format!("no {} message shows this run's strain result", roles::STRAIN_MARKER));
                Some(row)
            }
        });
    };
    row.topic = recorded.topic.clone();
    row.recorded_hash = vt_msgs::sha256_hex(&recorded.bytes);
    if mine.iter().any(|m| m.bytes != recorded.bytes) {
        row.problems.push(format!("more than one different {} message in this run", roles::STRAIN_MARKER));
        row.verdict = Some(Verdict::Mismatch);
    }
    if !rerun {
        row.verdict = row.verdict.or(Some(Verdict::NotRerun));
        return Ok(Some(row));
    }
    row.audit_s = Some(started.elapsed().as_secs_f64());
    match expected {
        Err(e) => {
            row.problems.push(format!("the strain marker function failed: {e}"));
            row.verdict = row.verdict.or(Some(Verdict::Error));
        }
        Ok(None) => {
            row.problems.push("a strain marker for a strain result that did not succeed".into());
            row.verdict = row.verdict.or(Some(Verdict::Mismatch));
        }
        Ok(Some(made)) => {
            let bytes = vt_msgs::encode(&made)?;
            row.recomputed_hash = Some(vt_msgs::sha256_hex(&bytes));
            if bytes != recorded.bytes {
                let fields = |m: &Marker| flatten(m).map_err(|e| AuditError::Internal(format!("marker fields: {e}")));
                row.differences = field_differences(&fields(&recorded.marker)?, &fields(&made)?);
                if recorded.marker.header != made.header {
                    row.problems.push("the marker's header is not its strain result's stamp and frame".into());
                }
                row.verdict = row.verdict.or(Some(Verdict::Mismatch));
            }
        }
    }
    row.verdict = row.verdict.or(Some(Verdict::Match));
    Ok(Some(row))
}
