//! The one error type of vt-launch: every message names where (file, node, parameter) and what is known.

use std::path::PathBuf;

use crate::param::ParamType;

/// Everything that can go wrong when reading a launch file, parsing a node's command line or running a graph.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    #[error("{path}: cannot read the launch file: {source}")]
    Read { path: PathBuf, source: std::io::Error },

    #[error("{origin}: at `{field}`: {message}")]
    Yaml { origin: String, field: String, message: String },

    #[error("{origin}: node `{node}`: unknown node kind `{kind}`; known kinds: {known}")]
    UnknownNodeKind { origin: String, node: String, kind: String, known: String },

    #[error("{origin}: node `{node}` ({kind}): unknown parameter `{param}`; known parameters: {known}")]
    UnknownParameter { origin: String, node: String, kind: &'static str, param: String, known: String },

    #[error("{origin}: node `{node}`: parameter `{param}` must be {expected}, got {got}")]
    WrongType { origin: String, node: String, param: String, expected: ParamType, got: String },

    #[error("{origin}: node name `{node}` is used more than once; node names must be unique within a launch file")]
    DuplicateNode { origin: String, node: String },

    #[error("{origin}: unknown node `{node}`; nodes of this launch file: {known}")]
    UnknownNode { origin: String, node: String, known: String },

    #[error("{origin}: invalid {what} `{value}`: {rule}")]
    InvalidName { origin: String, what: String, value: String, rule: String },

    #[error("{origin}: invalid domain id {value}: {reason}")]
    BadDomainId { origin: String, value: String, reason: String },

    #[error("{origin}: invalid {what} {value}: {reason}")]
    BadNumber { origin: String, what: String, value: String, reason: String },

    #[error("{origin}: {message}")]
    BadArgument { origin: String, message: String },

    #[error("node `{node}`: binary `{binary}` not found (looked in {looked_in}; set VALVETRACK_NODE_DIR to the directory of the node binaries)")]
    MissingBinary { node: String, binary: String, looked_in: PathBuf },

    /// RustDDS 0.15.1 authenticates secured participants but decrypts none of their encrypted
    /// submessages (measured, issue 9), so a secured graph would exchange nothing; starting it
    /// would look like a hang. Refused until the DDS library can do it.
    #[error(
        "{file}: DDS Security is not available yet: RustDDS 0.15.1 authenticates secured participants but cannot \
         decrypt their encrypted data, so a secured graph would exchange nothing (keystores made with `valvetrack \
         keystore` are kept for when it can); run without `security:` / `--secure`"
    )]
    SecurityUnavailable { file: String },

    #[error("node `{node}`: cannot start {binary}: {source}")]
    Spawn { node: String, binary: PathBuf, source: std::io::Error },

    #[error("cannot {what}: {source}")]
    System { what: String, source: std::io::Error },
}
