//! Lossless conversions between vt-msgs messages and the pipeline's types, both ways.
//! `*_to_msg` fills the message's data fields (headers and outcomes are the steps' job);
//! `*_from_msg` checks the message first and returns an error naming the message type and
//! field instead of panicking: messages come from the network.

mod grid;
mod mesh;
mod results;

pub use grid::{
    affine_from_msg, affine_to_msg, binary_from_msg, binary_gray_from_msg, binary_gray_to_msg, binary_to_msg,
    field_from_msg, field_to_msg, geometry_from_msg, geometry_to_msg, gray_from_msg, gray_to_msg, label_from_msg,
    label_to_msg, registration_from_msg, registration_to_msg,
};
pub use mesh::{medial_from_msg, medial_to_msg, mesh_from_msg, mesh_to_msg};
pub use results::{
    fe_from_msg, fe_summary_from_msg, fe_summary_to_msg, fe_to_msg, report_from_msg, report_json, report_to_msg,
    strain_from_msg, strain_to_msg, tracking_from_msg, tracking_to_msg,
};
