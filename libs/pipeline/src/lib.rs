//! The FEM-augmented tracking pipeline (DESIGN §1) as typed steps.
//!
//! Every step is a function from values to values (volumes, meshes, affine + displacement
//! fields, FE frames, statistics); no step reads another step's files, so the same values
//! can be sent as messages between nodes. Conventions (DESIGN §3): registering moving M to
//! fixed F gives the pull-back ψ: F → M; images are resampled through ψ, points move with ψ⁻¹.
//!
//! Steps, in order ([`run_case`] runs them all, [`write_outputs`] writes the files; the
//! `step_*` functions are the units it chains, each returning its value or the report's
//! `StepError`, which vt-graph runs between messages):
//! 1. [`direct_registration`]: open (moving) → closed (fixed), affine + deformable; the
//!    direct closed segmentation by label interpolation.
//! 2. [`medial_surface`]: the tagged open mid-surface (extracted, or imported).
//! 3. [`annulus_targets`]: attached vertices moved open → closed through ψ_direct⁻¹.
//! 4. [`fe_closure`]: the FE closure with that annulus motion, pressure and contact; N frames.
//! 5. [`fe_prior`]: binary frames ([`rasterise_frames`]) registered pairwise
//!    ([`register_frames`], SSD), or the FE displacement extended into the volume
//!    ([`extension_field`]);
//! 6. …composed into the prior map φ1 ∘ φ2 ([`PriorMap`]);
//! 7. [`synthetic_image`] = I_open ∘ φ1 ∘ φ2;
//! 8. [`track_with_prior`]: φ3 synthetic → real closed (NCC);
//! 9. …the proposed segmentation S_open ∘ φ1 ∘ φ2 ∘ φ3 (one resampling); tracked mesh =
//!    φ3⁻¹(FE last frame).
//! 10. [`evaluate_segmentations`]: MSD, HD95, Dice of direct and proposed.
//! 11. [`strain`]: exact (F = F2·F1) and paper (E_FE + E_2D) per triangle, per-leaflet statistics.
//! 12. [`compare_with_truth`]: against a phantom's truth/ (mesh distance, strain errors).
//!
//! A failure after the direct registration (medial surface, FE, tracking, strain) is
//! recorded in `report.errors` and the direct result is kept.

mod error;
mod evaluation;
mod fe_step;
mod medial_step;
mod outputs;
mod params;
mod prior;
mod registration;
mod run;
mod steps;
mod strain_step;
mod timings;
mod tracking;

pub use error::PipelineError;
pub use evaluation::{
    compare_with_truth, evaluate_segmentations, match_to_truth, mesh_msd, read_truth, segmentation_scores, PhantomTruth,
};
pub use fe_step::{fe_closure, positions, with_vertices, FeClosure, FeFrame};
pub use medial_step::{annulus_targets, circumferential_directions, medial_surface, smooth_along_annulus};
pub use outputs::write_outputs;
pub use params::{FePrior, FeSettings, MedialSettings, PipelineParams, RegistrationSettings};
pub use prior::{extension_field, rasterise_frames, register_frames, synthetic_image, PriorMap};
pub use registration::{direct_registration, propagate_labels, register_pair, DirectResult, Registration};
pub use run::{label_names, read_inputs, run_case, run_inputs, CaseInputs, CaseOutcome, ClosedFrame};
pub use steps::{
    assemble_report, attach_strain, step_direct, step_error, step_evaluation, step_fe, step_medial, step_strain,
    step_tracking, step_truth, Evaluation, EvaluationInputs, FeStep, ReportParts, Results,
};
pub use strain_step::{attach_strain_arrays, strain, summarise, StrainArrays, StrainResult};
pub use timings::Timings;
pub use tracking::{
    fe_prior, smooth_displacement, smoothing_iterations, track, track_with_prior, Tracking, TrackingInputs,
};
