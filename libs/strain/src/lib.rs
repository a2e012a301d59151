//! Per-triangle strain between a reference (open) and a current (closed) configuration
//! of a triangle mesh with the same vertex order, and the continuum strain of a
//! parametrised surface from its two metric tensors (PHANTOM §2.4, DESIGN §1 step 11).
//!
//! Conventions (DESIGN §3): tensors are expressed in a per-triangle orthonormal frame of
//! the reference triangle: e1 = the caller's circumferential direction projected into the
//! triangle's plane, e3 = the triangle normal, e2 = e3 × e1. The shell is taken as
//! incompressible: the through-thickness stretch is λ3 = 1/J with J the areal stretch.
//! Strains are fractions (0.1 = 10 %).

// `!(x > y)` is used on purpose: it is also true when x is NaN, which must be rejected too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod measures;
mod metric;
mod stats;
mod triangle;

pub use measures::{PaperStrain, StrainMeasures};
pub use metric::strain_from_metrics;
pub use stats::{area_weighted_statistics, Statistic, StrainStatistics, StrainSummary};
pub use triangle::{reference_frame, triangle_areas, triangle_strain, triangle_strains, TriangleStrain};

/// Errors of the strain computations; each names the triangle or the input at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StrainError {
    #[error("reference triangle {triangle} is degenerate (area {area:e} mm²); its strain is undefined")]
    DegenerateReference { triangle: usize, area: f64 },
    #[error(
        "triangle {triangle}: the circumferential direction {direction:?} is (nearly) parallel to the \
         triangle normal or zero, so the local frame e1 cannot be built"
    )]
    DegenerateDirection { triangle: usize, direction: [f64; 3] },
    #[error("triangle {triangle}: the current triangle is inverted or collapsed (area ratio {ratio:e})")]
    CollapsedCurrent { triangle: usize, ratio: f64 },
    #[error("triangle {triangle} refers to vertex {vertex}, but {which} has {count} vertices")]
    VertexIndex { triangle: usize, vertex: u32, which: &'static str, count: usize },
    #[error("input length mismatch: {what}: expected {expected}, got {got}")]
    Length { what: &'static str, expected: usize, got: usize },
    #[error("non-finite value in {what}")]
    NonFinite { what: &'static str },
    #[error("no triangle with positive area to summarise{}", group.map(|g| format!(" in group {g}")).unwrap_or_default())]
    NoTriangles { group: Option<u16> },
    #[error("metric tensor {which} is not positive definite: {values:?}")]
    Metric { which: &'static str, values: [f64; 4] },
}

#[cfg(test)]
mod tests;
