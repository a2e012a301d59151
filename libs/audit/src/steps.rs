//! The pipeline's steps as the audit sees them: which messages each makes and takes (in the
//! order of its provenance's `input_hashes`), and re-computing a step's message from the
//! recorded inputs with the vt-graph step function the run used.

use std::collections::BTreeMap;
use std::path::Path;

use vt_graph::{roles, CaseInputMessages, StepContext};
use vt_msgs::{CaseInfo, RosMessage, TriangleMesh, Volume};

use crate::message::CaseMsg;

/// A step of the pipeline (one node function of vt-graph).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub enum Step {
    #[default]
    Ingest,
    Direct,
    Medial,
    Fe,
    Tracking,
    Strain,
    Report,
}

/// An input of a step: its role, and whether it is present only when the case has it
/// (`CaseInfo.has_closed_segmentation`, `has_imported_surface`).
type Input = (&'static str, bool);

impl Step {
    /// Every step in pipeline order.
    pub const ALL: [Step; 7] =
        [Step::Ingest, Step::Direct, Step::Medial, Step::Fe, Step::Tracking, Step::Strain, Step::Report];

    pub fn name(self) -> &'static str {
        match self {
            Step::Ingest => "ingest",
            Step::Direct => "direct",
            Step::Medial => "medial",
            Step::Fe => "fe",
            Step::Tracking => "tracking",
            Step::Strain => "strain",
            Step::Report => "report",
        }
    }

    /// The step of a name as [`Step::name`] spells it.
    pub fn parse(name: &str) -> Option<Step> {
        Step::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The roles of the messages the step makes.
    pub fn outputs(self) -> &'static [&'static str] {
        match self {
            Step::Ingest => &[
                roles::INFO,
                roles::OPEN_FRAME,
                roles::CLOSED_FRAME,
                roles::OPEN_SEGMENTATION,
                roles::CLOSED_SEGMENTATION,
                roles::IMPORTED_SURFACE,
            ],
            Step::Direct => &[roles::DIRECT_REGISTRATION],
            Step::Medial => &[roles::MEDIAL_MODEL],
            Step::Fe => &[roles::FE_CLOSURE],
            Step::Tracking => &[roles::TRACKING_RESULT],
            Step::Strain => &[roles::STRAIN_RESULT],
            Step::Report => &[roles::CASE_REPORT],
        }
    }

    /// The step that makes messages of `role`.
    pub fn of_role(role: &str) -> Option<Step> {
        Step::ALL.into_iter().find(|s| s.outputs().contains(&role))
    }

    /// The step's inputs in the order of its messages' `input_hashes` (vt-graph's steps).
    pub fn inputs(self) -> &'static [Input] {
        use roles::*;
        match self {
            Step::Ingest => &[],
            Step::Direct => &[(INFO, false), (OPEN_FRAME, false), (CLOSED_FRAME, false), (OPEN_SEGMENTATION, false)],
            Step::Medial => &[(INFO, false), (OPEN_SEGMENTATION, false), (IMPORTED_SURFACE, true)],
            Step::Fe => &[(INFO, false), (MEDIAL_MODEL, false), (DIRECT_REGISTRATION, false)],
            Step::Tracking => &[
                (INFO, false),
                (OPEN_FRAME, false),
                (CLOSED_FRAME, false),
                (OPEN_SEGMENTATION, false),
                (MEDIAL_MODEL, false),
                (FE_CLOSURE, false),
            ],
            Step::Strain => &[(INFO, false), (MEDIAL_MODEL, false), (FE_CLOSURE, false), (TRACKING_RESULT, false)],
            Step::Report => &[
                (INFO, false),
                (OPEN_SEGMENTATION, false),
                (CLOSED_FRAME, false),
                (CLOSED_SEGMENTATION, true),
                (DIRECT_REGISTRATION, false),
                (MEDIAL_MODEL, false),
                (FE_CLOSURE, false),
                (TRACKING_RESULT, false),
                (STRAIN_RESULT, false),
            ],
        }
    }

    /// The input roles this case's messages of the step take (optional ones as the
    /// CaseInfo says).
    pub fn expected_inputs(self, info: &CaseInfo) -> Vec<&'static str> {
        self.inputs()
            .iter()
            .filter(|(role, optional)| {
                !optional
                    || (*role == roles::CLOSED_SEGMENTATION && info.has_closed_segmentation)
                    || (*role == roles::IMPORTED_SURFACE && info.has_imported_surface)
            })
            .map(|(role, _)| *role)
            .collect()
    }
}

/// A run's recorded messages, one per role (the audit has resolved duplicates).
pub(crate) type RunMessages<'a> = BTreeMap<&'static str, &'a CaseMsg>;

fn missing(role: &str) -> String {
    format!("no recorded {role} message in this run")
}

/// The recorded message of `role`, as type `T`.
fn get<'a, T: RosMessage>(
    run: &RunMessages<'a>,
    role: &str,
    pick: fn(&'a CaseMsg) -> Option<&'a T>,
) -> Result<&'a T, String> {
    let message = run.get(role).ok_or_else(|| missing(role))?;
    pick(message).ok_or_else(|| format!("the {role} message is a {}, not a {}", message.type_name(), T::TYPE_NAME))
}

macro_rules! picker {
    ($variant:ident) => {
        |m| match m {
            CaseMsg::$variant(x) => Some(x),
            _ => None,
        }
    };
}

fn volume<'a>(run: &RunMessages<'a>, role: &str) -> Result<&'a Volume, String> {
    get(run, role, picker!(Volume))
}

fn optional<'a, T: RosMessage>(
    run: &RunMessages<'a>,
    role: &str,
    wanted: bool,
    pick: fn(&'a CaseMsg) -> Option<&'a T>,
) -> Result<Option<&'a T>, String> {
    wanted.then(|| get(run, role, pick)).transpose()
}

/// Re-computes the message `step` made, from the recorded inputs of `run`, with `ctx` (the
/// recorded case, run, node and parameters). The report step writes its files into
/// `out_dir`. Errors say what was missing or what the step function rejected.
pub(crate) fn recompute(step: Step, run: &RunMessages, ctx: &StepContext, out_dir: &Path) -> Result<CaseMsg, String> {
    use roles::*;
    let info = get(run, INFO, picker!(Info))?;
    let failed = |e: vt_graph::GraphError| format!("the {} step function failed: {e}", step.name());
    let medial = || get(run, MEDIAL_MODEL, picker!(Medial));
    let direct = || get(run, DIRECT_REGISTRATION, picker!(Direct));
    let fe = || get(run, FE_CLOSURE, picker!(Fe));
    let tracking = || get(run, TRACKING_RESULT, picker!(Tracking));
    Ok(match step {
        Step::Ingest => return Err("ingest reads the case files; its messages are the recorded inputs".into()),
        Step::Direct => {
            let (open, closed, seg) =
                (volume(run, OPEN_FRAME)?, volume(run, CLOSED_FRAME)?, volume(run, OPEN_SEGMENTATION)?);
            CaseMsg::Direct(vt_graph::direct(ctx, info, open, closed, seg).map_err(failed)?)
        }
        Step::Medial => {
            let imported: Option<&TriangleMesh> =
                optional(run, IMPORTED_SURFACE, info.has_imported_surface, picker!(Mesh))?;
            CaseMsg::Medial(vt_graph::medial(ctx, info, volume(run, OPEN_SEGMENTATION)?, imported).map_err(failed)?)
        }
        Step::Fe => CaseMsg::Fe(vt_graph::fe(ctx, info, medial()?, direct()?).map_err(failed)?),
        Step::Tracking => {
            let (open, closed, seg) =
                (volume(run, OPEN_FRAME)?, volume(run, CLOSED_FRAME)?, volume(run, OPEN_SEGMENTATION)?);
            CaseMsg::Tracking(vt_graph::tracking(ctx, info, open, closed, seg, medial()?, fe()?).map_err(failed)?)
        }
        Step::Strain => CaseMsg::Strain(vt_graph::strain(ctx, info, medial()?, fe()?, tracking()?).map_err(failed)?),
        Step::Report => {
            let inputs = CaseInputMessages {
                info: info.clone(),
                open: volume(run, OPEN_FRAME)?.clone(),
                closed: volume(run, CLOSED_FRAME)?.clone(),
                open_segmentation: volume(run, OPEN_SEGMENTATION)?.clone(),
                closed_segmentation: optional(run, CLOSED_SEGMENTATION, info.has_closed_segmentation, picker!(Volume))?
                    .cloned(),
                imported_surface: optional(run, IMPORTED_SURFACE, info.has_imported_surface, picker!(Mesh))?.cloned(),
            };
            let strain = get(run, STRAIN_RESULT, picker!(Strain))?;
            let made = vt_graph::report(ctx, &inputs, direct()?, medial()?, fe()?, tracking()?, strain, out_dir);
            CaseMsg::Report(made.map_err(failed)?)
        }
    })
}
