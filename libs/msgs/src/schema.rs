//! The interface definitions as text: our `.msg` / `.action` files (compiled in), the few
//! standard ones they use, a parser for the `.msg` syntax, and the `ros2msg` schema text
//! that MCAP recordings carry (a type's definition followed by those of its dependencies,
//! the way rosbag2 stores it).

use std::collections::BTreeSet;

use crate::MsgError;

/// (package/Name, definition) of every interface we know: ours and the standard ones we use.
/// The standard texts are the fields of the ROS 2 Jazzy definitions (comments left out).
const DEFINITIONS: &[(&str, &str)] = &[
    ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"),
    ("std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id\n"),
    ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
    // What Foxglove's strain map needs (`visualization_msgs/Marker`): files in ros_std/.
    ("builtin_interfaces/Duration", include_str!("../ros_std/builtin_interfaces/msg/Duration.msg")),
    ("std_msgs/ColorRGBA", include_str!("../ros_std/std_msgs/msg/ColorRGBA.msg")),
    ("geometry_msgs/Quaternion", include_str!("../ros_std/geometry_msgs/msg/Quaternion.msg")),
    ("geometry_msgs/Pose", include_str!("../ros_std/geometry_msgs/msg/Pose.msg")),
    ("sensor_msgs/CompressedImage", include_str!("../ros_std/sensor_msgs/msg/CompressedImage.msg")),
    ("visualization_msgs/UVCoordinate", include_str!("../ros_std/visualization_msgs/msg/UVCoordinate.msg")),
    ("visualization_msgs/MeshFile", include_str!("../ros_std/visualization_msgs/msg/MeshFile.msg")),
    ("visualization_msgs/Marker", include_str!("../ros_std/visualization_msgs/msg/Marker.msg")),
    ("valvetrack_msgs/AffineTransform", include_str!("../../../msgs/msg/AffineTransform.msg")),
    ("valvetrack_msgs/CaseHeader", include_str!("../../../msgs/msg/CaseHeader.msg")),
    ("valvetrack_msgs/CaseInfo", include_str!("../../../msgs/msg/CaseInfo.msg")),
    ("valvetrack_msgs/CaseReport", include_str!("../../../msgs/msg/CaseReport.msg")),
    ("valvetrack_msgs/CaseRequest", include_str!("../../../msgs/msg/CaseRequest.msg")),
    ("valvetrack_msgs/Chunk", include_str!("../../../msgs/msg/Chunk.msg")),
    ("valvetrack_msgs/ChunkAck", include_str!("../../../msgs/msg/ChunkAck.msg")),
    ("valvetrack_msgs/ConvergenceSeries", include_str!("../../../msgs/msg/ConvergenceSeries.msg")),
    ("valvetrack_msgs/DataArray", include_str!("../../../msgs/msg/DataArray.msg")),
    ("valvetrack_msgs/DirectRegistration", include_str!("../../../msgs/msg/DirectRegistration.msg")),
    ("valvetrack_msgs/DisplacementField", include_str!("../../../msgs/msg/DisplacementField.msg")),
    ("valvetrack_msgs/FeClosure", include_str!("../../../msgs/msg/FeClosure.msg")),
    ("valvetrack_msgs/FeFrame", include_str!("../../../msgs/msg/FeFrame.msg")),
    ("valvetrack_msgs/FeSummary", include_str!("../../../msgs/msg/FeSummary.msg")),
    ("valvetrack_msgs/LeafletStatistics", include_str!("../../../msgs/msg/LeafletStatistics.msg")),
    ("valvetrack_msgs/MedialModel", include_str!("../../../msgs/msg/MedialModel.msg")),
    ("valvetrack_msgs/Progress", include_str!("../../../msgs/msg/Progress.msg")),
    ("valvetrack_msgs/Provenance", include_str!("../../../msgs/msg/Provenance.msg")),
    ("valvetrack_msgs/Registration", include_str!("../../../msgs/msg/Registration.msg")),
    ("valvetrack_msgs/Statistic", include_str!("../../../msgs/msg/Statistic.msg")),
    ("valvetrack_msgs/StepOutcome", include_str!("../../../msgs/msg/StepOutcome.msg")),
    ("valvetrack_msgs/StrainField", include_str!("../../../msgs/msg/StrainField.msg")),
    ("valvetrack_msgs/StrainResult", include_str!("../../../msgs/msg/StrainResult.msg")),
    ("valvetrack_msgs/TrackingResult", include_str!("../../../msgs/msg/TrackingResult.msg")),
    ("valvetrack_msgs/TriangleMesh", include_str!("../../../msgs/msg/TriangleMesh.msg")),
    ("valvetrack_msgs/ValveAxis", include_str!("../../../msgs/msg/ValveAxis.msg")),
    ("valvetrack_msgs/Volume", include_str!("../../../msgs/msg/Volume.msg")),
    ("valvetrack_msgs/VolumeGeometry", include_str!("../../../msgs/msg/VolumeGeometry.msg")),
    ("valvetrack_msgs/WorkerStatus", include_str!("../../../msgs/msg/WorkerStatus.msg")),
];

/// The action file; its three parts are the goal, result and feedback definitions.
pub const PROCESS_CASE_ACTION: &str = include_str!("../../../msgs/action/ProcessCase.action");

const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64", "float32",
    "float64", "string", "wstring",
];

/// A parsed `.msg` definition, types package-qualified.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Definition {
    /// (name, type) in order.
    pub fields: Vec<(String, String)>,
    /// (name, type, value).
    pub constants: Vec<(String, String, String)>,
    /// (field name, default value as written) of fields with a default (`float64 w 1`).
    pub defaults: Vec<(String, String)>,
}

/// The definition text of `package/Name` (or `package/msg/Name`), if we know it.
pub fn definition_text(type_name: &str) -> Option<&'static str> {
    let key = short_name(type_name);
    DEFINITIONS.iter().find(|(name, _)| *name == key).map(|(_, text)| *text)
}

/// Every interface we know, as `package/Name`.
pub fn known_types() -> impl Iterator<Item = &'static str> {
    DEFINITIONS.iter().map(|(name, _)| *name)
}

/// `package/msg/Name` → `package/Name`.
pub fn short_name(type_name: &str) -> String {
    type_name.replacen("/msg/", "/", 1).replacen("/action/", "/", 1)
}

/// The goal, result and feedback parts of an action file.
pub fn action_parts(text: &str) -> Result<[&str; 3], MsgError> {
    let parts: Vec<&str> = text.split("\n---\n").collect();
    <[&str; 3]>::try_from(parts).map_err(|parts| MsgError::Invalid {
        type_name: "action",
        message: format!("an action has 3 parts separated by '---', this one has {}", parts.len()),
    })
}

/// Parses `.msg` text of a type in `package`: `TYPE name`, `TYPE name default`, `TYPE NAME=value`,
/// `#` comments.
/// Types without a package that are not primitives are taken to be in `package`.
pub fn parse(text: &str, package: &str) -> Result<Definition, MsgError> {
    let mut def = Definition::default();
    for (n, raw) in text.lines().enumerate() {
        let line = strip_comment(raw).trim();
        if line.is_empty() {
            continue;
        }
        let bad =
            |what: &str| MsgError::Invalid { type_name: "msg", message: format!("line {}: {what}: {raw:?}", n + 1) };
        let (ty, rest) = line.split_once(char::is_whitespace).ok_or_else(|| bad("expected 'TYPE name'"))?;
        let ty = qualify(ty, package);
        let rest = rest.trim();
        match rest.split_once('=') {
            Some((name, value)) => def.constants.push((name.trim().into(), ty, value.trim().into())),
            None => match rest.split_once(char::is_whitespace) {
                None => def.fields.push((rest.into(), ty)),
                // A field with a default value ("float64 w 1", geometry_msgs/Quaternion): only
                // primitives have defaults.
                Some((name, value)) if PRIMITIVES.contains(&ty.split('[').next().unwrap_or(&ty)) => {
                    def.defaults.push((name.into(), value.trim().into()));
                    def.fields.push((name.into(), ty));
                }
                Some(_) => return Err(bad("only primitive fields have default values")),
            },
        }
    }
    Ok(def)
}

fn strip_comment(line: &str) -> &str {
    line.split_once('#').map_or(line, |(code, _)| code)
}

/// `Name` → `package/Name`, `pkg/msg/Name` → `pkg/Name`; primitives and arrays keep their form.
fn qualify(ty: &str, package: &str) -> String {
    let (base, array) = match ty.find('[') {
        Some(i) => ty.split_at(i),
        None => (ty, ""),
    };
    let base =
        if PRIMITIVES.contains(&base) || base.contains('/') { short_name(base) } else { format!("{package}/{base}") };
    format!("{base}{array}")
}

/// The message types a definition refers to (no primitives), in field order.
fn dependencies(def: &Definition) -> Vec<String> {
    def.fields
        .iter()
        .map(|(_, ty)| ty.split('[').next().unwrap_or(ty).to_string())
        .filter(|base| !PRIMITIVES.contains(&base.as_str()))
        .collect()
}

/// The `ros2msg` schema of `type_name` (`pkg/msg/Name`) as rosbag2 writes it: the type's
/// own text, then for each dependency (depth first, each once) a line of 80 `=`, a line
/// `MSG: pkg/Name` and its text.
pub fn ros2msg_schema(type_name: &str) -> Result<String, MsgError> {
    let mut order = Vec::new();
    collect_dependencies(&short_name(type_name), &mut BTreeSet::new(), &mut order)?;
    let mut out = String::new();
    for (n, name) in order.iter().enumerate() {
        if n > 0 {
            out.push_str(&"=".repeat(80));
            out.push_str(&format!("\nMSG: {name}\n"));
        }
        out.push_str(known_text(name)?.trim_end());
        out.push('\n');
    }
    Ok(out)
}

fn known_text(name: &str) -> Result<&'static str, MsgError> {
    definition_text(name)
        .ok_or_else(|| MsgError::Invalid { type_name: "schema", message: format!("no definition of {name} is known") })
}

/// `name` and then, depth first, every type it uses, each once.
fn collect_dependencies(name: &str, seen: &mut BTreeSet<String>, order: &mut Vec<String>) -> Result<(), MsgError> {
    if !seen.insert(name.to_string()) {
        return Ok(());
    }
    order.push(name.to_string());
    let package = name.split('/').next().unwrap_or_default();
    for dep in dependencies(&parse(known_text(name)?, package)?) {
        collect_dependencies(&dep, seen, order)?;
    }
    Ok(())
}
