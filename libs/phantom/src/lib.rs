//! Parametric aortic-valve phantoms with TEE- and CT-like images and exact ground truth.

pub mod anatomy;
