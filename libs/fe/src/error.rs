//! Errors of the FE solver.

use crate::material::MaterialError;

#[derive(Debug, thiserror::Error)]
pub enum FeError {
    #[error("fe: mesh: {0}")]
    Mesh(String),
    #[error("fe: settings: {0}")]
    Settings(String),
    #[error("fe: reference triangle {triangle} is degenerate (zero area)")]
    DegenerateTriangle { triangle: usize },
    #[error("fe: triangle {triangle}: {source}")]
    Material { triangle: usize, source: MaterialError },
    #[error("fe: {0}")]
    MaterialParameters(#[from] MaterialError),
    #[error("fe: sparse linear solve failed: {0}")]
    LinearSolve(String),
    #[error(
        "fe: load stepping diverged at step {step}, load factor {load_factor:.6} (last converged {last_converged:.6}), \
         after {cutbacks} cut-backs; last Newton norms: residual {residual:.3e}, displacement {displacement:.3e}: {reason}"
    )]
    Diverged {
        step: usize,
        load_factor: f64,
        last_converged: f64,
        cutbacks: usize,
        residual: f64,
        displacement: f64,
        reason: String,
    },
    #[error(
        "fe: dynamic run diverged at step {step}, time {time:.6e} s (last converged {last_converged:.6e} s, time step \
         {time_step:.3e} s) after {retries} cut-backs; last Newton norms: residual {residual:.3e}, displacement \
         {displacement:.3e}: {reason}"
    )]
    DynamicDiverged {
        step: usize,
        time: f64,
        last_converged: f64,
        time_step: f64,
        retries: usize,
        residual: f64,
        displacement: f64,
        reason: String,
    },
}
