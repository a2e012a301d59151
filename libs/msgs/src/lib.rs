//! The `valvetrack_msgs` ROS 2 interfaces (the `.msg` and `.action` files in `msgs/` at the
//! repository root) as Rust types, their CDR encoding as on the ROS 2 wire, content hashes for
//! provenance, and the `ros2msg` schema texts recordings need.
//!
//! The `.msg` files are the source of truth. Each Rust type is declared once with
//! [`ros_message!`], which derives its ROS field list from the Rust field types ([`RosType`]);
//! the tests parse the `.msg` files and check that every type agrees with its file field for
//! field (names, order, types, constants). So a change on one side without the other fails.
//!
//! No DDS here: the DDS runtime, the recorder and the Python interop tests all share these
//! types. Feature `ros2` adds `impl ros2_client::Message` (needed by the action API).

mod macros;
pub mod schema;
mod std_types;
mod types;
mod visualization;

use byteorder::LittleEndian;
use serde::de::DeserializeOwned;
use serde::Serialize;
use sha2::{Digest, Sha256};

pub use std_types::{Header, Point, Time, Vector3};
pub use types::*;
pub use visualization::{ColorRGBA, CompressedImage, Duration, Marker, MeshFile, Pose, Quaternion, UVCoordinate};

/// The ROS 2 package of our interfaces.
pub const PACKAGE: &str = "valvetrack_msgs";

/// The 4-byte encapsulation header of CDR little-endian (XCDR1), as ROS 2 sends it.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

#[derive(Debug, thiserror::Error)]
pub enum MsgError {
    #[error("cannot encode {type_name} as CDR: {message}")]
    Encode { type_name: &'static str, message: String },
    #[error("cannot decode {type_name} from {len} bytes of CDR: {message}")]
    Decode { type_name: &'static str, len: usize, message: String },
    #[error("{type_name}: {message}")]
    Invalid { type_name: &'static str, message: String },
}

/// A Rust type with a ROS 2 interface type (a primitive, an array, or a message).
pub trait RosType {
    /// The type as written in a `.msg` file, package-qualified for messages
    /// (`uint32[3]`, `float64[]`, `valvetrack_msgs/VolumeGeometry`).
    fn ros_type() -> String;
}

macro_rules! primitive {
    ($($rust:ty => $ros:literal),* $(,)?) => {
        $(impl RosType for $rust {
            fn ros_type() -> String {
                $ros.to_string()
            }
        })*
    };
}

primitive!(bool => "bool", u8 => "uint8", i8 => "int8", u16 => "uint16", i16 => "int16", u32 => "uint32",
    i32 => "int32", u64 => "uint64", i64 => "int64", f32 => "float32", f64 => "float64", String => "string");

impl<T: RosType> RosType for Vec<T> {
    fn ros_type() -> String {
        format!("{}[]", T::ros_type())
    }
}

impl<T: RosType, const N: usize> RosType for [T; N] {
    fn ros_type() -> String {
        format!("{}[{N}]", T::ros_type())
    }
}

/// A ROS 2 message type.
pub trait RosMessage: RosType + Serialize + DeserializeOwned + Default + Clone {
    /// `package/msg/Name` (the form recordings and `ros2 topic` use).
    const TYPE_NAME: &'static str;
    /// (field name, ROS type) in declaration order.
    fn fields() -> Vec<(&'static str, String)>;
    /// (name, ROS type, value as written in the `.msg` file) of the constants.
    fn constants() -> Vec<(&'static str, String, String)>;
}

/// A case message: one with a [`CaseHeader`] as its first field.
pub trait CaseMessage: RosMessage {
    fn case_header(&self) -> &CaseHeader;
    fn case_header_mut(&mut self) -> &mut CaseHeader;
    /// The step outcome of a step's result message.
    fn outcome_mut(&mut self) -> Option<&mut StepOutcome> {
        None
    }
}

/// The message's CDR as on the wire: encapsulation header, then the little-endian body.
pub fn encode<T: RosMessage>(message: &T) -> Result<Vec<u8>, MsgError> {
    let body = cdr_encoding::to_vec::<T, LittleEndian>(message)
        .map_err(|e| MsgError::Encode { type_name: T::TYPE_NAME, message: e.to_string() })?;
    let mut bytes = Vec::with_capacity(body.len() + 4);
    bytes.extend_from_slice(&CDR_LE_HEADER);
    bytes.extend_from_slice(&body);
    Ok(bytes)
}

/// Decodes a message from its wire CDR (little-endian encapsulation only, which is what
/// every ROS 2 implementation sends on little-endian hosts). Trailing bytes beyond the
/// padding to 4 are an error: they mean a different type.
pub fn decode<T: RosMessage>(bytes: &[u8]) -> Result<T, MsgError> {
    let fail = |message: String| MsgError::Decode { type_name: T::TYPE_NAME, len: bytes.len(), message };
    let (header, body) = bytes.split_at_checked(4).ok_or_else(|| fail("shorter than the 4-byte header".into()))?;
    if header[..2] != CDR_LE_HEADER[..2] {
        return Err(fail(format!("encapsulation {:02x}{:02x} is not CDR little-endian (0001)", header[0], header[1])));
    }
    let (message, used) = cdr_encoding::from_bytes::<T, LittleEndian>(body).map_err(|e| fail(e.to_string()))?;
    if body.len() - used > 3 {
        return Err(fail(format!("{} bytes left over after the message", body.len() - used)));
    }
    Ok(message)
}

/// SHA-256 (hex) of bytes.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// The content hash of a case message: SHA-256 of its CDR with the header emptied and the
/// step's duration zeroed, so the same data made at another time, by another run or node,
/// hashes the same (what an audit compares).
pub fn content_hash<T: CaseMessage>(message: &T) -> Result<String, MsgError> {
    let mut bare = message.clone();
    *bare.case_header_mut() = CaseHeader::default();
    if let Some(outcome) = bare.outcome_mut() {
        outcome.duration_s = 0.0;
    }
    Ok(sha256_hex(&encode(&bare)?))
}

/// Sets the content hash in the message's provenance (after every other field is final).
pub fn seal<T: CaseMessage>(message: &mut T) -> Result<(), MsgError> {
    let hash = content_hash(message)?;
    message.case_header_mut().provenance.content_hash = hash;
    Ok(())
}

#[cfg(test)]
mod tests;
