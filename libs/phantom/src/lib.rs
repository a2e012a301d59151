//! Parametric aortic-valve phantoms with TEE- and CT-like images and exact ground truth.

pub mod anatomy;
pub mod case_writer;
pub mod imaging;
// Valve geometry, motion and ground truth (PHANTOM §2).
pub mod bezier;
pub mod cusp;
pub mod derived;
#[cfg(test)]
mod geometry_tests;
pub mod intersect;
pub mod leaflet;
pub mod leaflet_mesh;
pub mod motion;
pub mod params;
pub mod phantom;
pub mod state_anatomy;
pub mod truth;
pub mod wall;

pub use case_writer::{write_case, write_case_preview, CaseSpec, CaseWriteError, ImageSize, WrittenCase};
pub use leaflet::{RadialDilation, ValveGeometry, ValveState};
pub use motion::{Motion, MotionSpec, MotionTruth, StateMotion};
pub use params::{Age, ValveParams, ValveType};
pub use phantom::{Phantom, PhantomError, PhantomSpec};
pub use state_anatomy::StateAnatomy;
pub use truth::{StrainTruth, TriangleTruth};
