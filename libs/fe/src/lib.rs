//! The FE closure solver: nonlinear rotation-free shells on leaflet triangle meshes.
//!
//! Model (FE_NOTES §2.2): Kirchhoff–Love triangles with 3 translational DOF per vertex —
//! a hyperelastic constant-strain membrane under exact plane stress ([`material`],
//! [`membrane`]) plus bending from a discrete second fundamental form built from mid-edge
//! normals on the 6-vertex face stencil, relative to the curved reference ([`bending`]).
//! Loads: follower pressure on the aortic side ([`pressure`]), dead nodal forces; prescribed
//! displacements of any vertex components (the annulus, ramped); free, hinged, clamped and
//! mirror-symmetric boundary edges.
//!
//! Solvers: static/quasi-static Newton with line search and load stepping ([`statics`]);
//! implicit Newmark / generalised-α dynamics with time-step control ([`dynamics`]): FEBio's
//! convergence norms and energy line search, modified Newton (the factorised tangent is reused
//! while it contracts the residual), a round-off floor relative to the cancelling forces.
//! Sparse Cholesky (faer; symbolic factor once per sparsity pattern, the contact pattern
//! reserved for pairs within 1.25 d̂) with LU fallback; parallel element evaluation into a
//! reused tangent buffer, sequential assembly in face order (bitwise deterministic for any
//! thread count). Progress through a `vt_observe::Observer`. Frames as VTK files ([`frames`]);
//! closure measures (coaptation area, gaps, folds, free edge to axis, strain) in
//! [`closure_metrics`].
//!
//! Mesh requirement for accurate bending: the averaged mid-edge normal is exact for
//! quadratic surfaces only on "parallelogram" meshes (see [`bending`]); elsewhere bending
//! with twist is overestimated (up to 1.75× on alternating-diagonal grids, ≈1.2× on a 25 %
//! jittered grid). The membrane, which carries the closing valve, is unaffected.
//!
//! Contact ([`contact`], optional): penalty on vertex–triangle mid-surface distances with a
//! thickness offset, spatial-hash search at every evaluation (exclusions precomputed), a
//! relative-motion step limiter in the line search.
//!
//! FEBio bridge ([`febio`]): the same closure problem as an FEBio 4.0 input file (tri3 shells,
//! Lee–Sacks, follower pressure, prescribed annulus, sliding-elastic contact, dynamic control).
//!
//! Not (yet) here: edge–edge contact.
//! Units: mm, N, MPa, tonne/mm³, s.

pub mod bending;
pub mod closure_metrics;
pub mod contact;
mod contact_search;
pub mod dynamics;
mod error;
pub mod febio;
pub mod frames;
pub(crate) mod hyperdual;
pub mod material;
pub mod membrane;
pub mod model;
mod motion_extension;
pub mod pressure;
pub mod statics;
mod system;

pub use closure_metrics::{closure_metrics, ClosureMetrics};
pub use contact::ContactSettings;
pub use dynamics::{solve_dynamic, DynamicLoads, DynamicRun, DynamicSettings, Frame, Integrator, DYNAMICS_STAGE};
pub use error::FeError;
pub use febio::{write_feb, FebProblem};
pub use frames::{frame_mesh, write_frames};
pub use material::{Compressibility, LeeSacks, MaterialError, MembraneResponse, VolumetricModel, MMHG_IN_MPA};
pub use model::{AnnulusSupport, FaceState, ShellModel, ShellSettings, SymmetryPlane};
pub use statics::{solve_static, Constraints, Loads, StaticSettings, StaticSolution, StepReport, STATICS_STAGE};

#[cfg(test)]
mod contact_tests;
#[cfg(test)]
mod dynamics_tests;
#[cfg(test)]
mod element_tests;
#[cfg(test)]
mod febio_tests;
#[cfg(test)]
mod test_meshes;
#[cfg(test)]
mod verification_tests;
