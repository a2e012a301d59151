//! The audit of a recording made without images (`RecordingInfo::images_included` false,
//! `valvetrack run --no-images`): it holds no image or label volumes of the case.
//!
//! Its audit shows the ingest volumes as `not recorded` and the steps that take one of them
//! (direct, medial, tracking, report) as `inputs not recorded`, naming those inputs: they
//! cannot be re-computed. Everything else is checked as always: every message's bytes
//! against its hash, the parameters, the provenance chain (an input hash in the position of
//! a left-out volume cannot be looked up and is accepted in that position only), and the
//! steps whose inputs are all recorded (fe, strain) are re-computed bit for bit. Neither
//! verdict is a failure; a volume missing from a recording whose metadata says it includes
//! images still is (`MISSING`).

use std::collections::BTreeMap;

use vt_msgs::CaseInfo;

use crate::audit::Recorded;
use crate::report::{StepAudit, Verdict};
use crate::steps::Step;
use crate::topics::topic_for_role;

/// Which roles a run's recording left out because it was made without images.
pub(crate) struct Unrecorded<'a> {
    pub images_included: bool,
    pub chosen: &'a BTreeMap<&'static str, &'a Recorded>,
}

impl Unrecorded<'_> {
    /// Whether `role` is a volume that is absent because images were not recorded.
    pub fn role(&self, role: &str) -> bool {
        !self.images_included && !self.chosen.contains_key(role) && topic_for_role(role).is_some_and(|t| t.is_image)
    }

    /// The inputs of `step` (for this case) that were left out.
    pub fn inputs(&self, step: Step, info: Option<&CaseInfo>) -> Vec<&'static str> {
        info.map(|i| step.expected_inputs(i)).unwrap_or_default().into_iter().filter(|r| self.role(r)).collect()
    }
}

impl StepAudit {
    /// The row of an ingest volume the recording left out.
    pub(crate) fn not_recorded(step: Step, role: &'static str) -> StepAudit {
        StepAudit {
            step,
            role,
            verdict: Some(Verdict::NotRecorded),
            problems: vec![format!("{role} is not recorded: the recording was made without images")],
            // Nothing recorded, so no chain to break.
            chain_ok: true,
            ..Default::default()
        }
    }

    /// Marks a step that cannot be re-computed because `absent` inputs were left out.
    pub(crate) fn inputs_not_recorded(&mut self, absent: &[&str]) {
        self.problems.push(format!(
            "not re-computed: its inputs {} are not in the recording (recorded without images)",
            absent.join(", ")
        ));
        self.verdict = self.verdict.or(Some(Verdict::InputsNotRecorded));
    }
}
