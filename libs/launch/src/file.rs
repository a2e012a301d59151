//! Launch files: the YAML that lists a graph's nodes, their parameters and remappings, the DDS domain and the
//! restart and stop rules. Reading checks every node kind, parameter and type against the catalogue, so a launch
//! file that loads is one the nodes accept.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Deserializer};

use crate::catalogue::NodeKind;
use crate::error::LaunchError;
use crate::node_args::{check_namespace, NodeArgs};

/// The highest ROS 2 domain id (the RTPS port mapping leaves no room above it).
pub const MAX_DOMAIN_ID: u32 = 232;

/// Which DDS domain the graph runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DomainSpec {
    /// This id.
    Id(u32),
    /// A private id in 100–199 from the launcher's pid and the time, so parallel runs rarely meet.
    Auto,
    /// `ROS_DOMAIN_ID` of the launcher's environment, else 0 (a worker joining another machine's graph).
    Env,
}

/// When a node that ended is started again.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum RestartPolicy {
    #[default]
    Never,
    /// After a non-zero exit or a death by signal.
    OnFailure,
    /// After any exit.
    Always,
}

/// What a secured node does when its enclave's files are missing (ROS_SECURITY_STRATEGY).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum SecurityStrategy {
    /// Refuse to start (the default in launch files).
    #[default]
    Enforce,
    /// Start unsecured with a warning.
    Permissive,
}

impl SecurityStrategy {
    /// The ROS_SECURITY_STRATEGY spelling.
    pub fn as_env(self) -> &'static str {
        match self {
            SecurityStrategy::Enforce => "Enforce",
            SecurityStrategy::Permissive => "Permissive",
        }
    }
}

/// DDS Security for every node of the graph: `security: {keystore: PATH, strategy: enforce}`, or
/// `valvetrack launch/run --secure KEYSTORE`. Each node's enclave is its fully qualified name.
#[derive(Clone, Debug, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SecuritySpec {
    /// The SROS2 keystore directory (relative: to the launcher's working directory).
    pub keystore: PathBuf,
    #[serde(default)]
    pub strategy: SecurityStrategy,
}

impl SecuritySpec {
    /// Enforced security from this keystore (`--secure KEYSTORE`).
    pub fn enforce(keystore: &Path) -> SecuritySpec {
        SecuritySpec { keystore: keystore.to_path_buf(), strategy: SecurityStrategy::Enforce }
    }
}

/// A node's restart rule.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Restart {
    pub policy: RestartPolicy,
    #[serde(default = "default_max_restarts")]
    pub max_restarts: u32,
    #[serde(default = "default_delay_s")]
    pub delay_s: f64,
}

impl Default for Restart {
    fn default() -> Restart {
        Restart { policy: RestartPolicy::Never, max_restarts: default_max_restarts(), delay_s: default_delay_s() }
    }
}

fn default_max_restarts() -> u32 {
    3
}

fn default_delay_s() -> f64 {
    1.0
}

/// One node of a launch file, checked against the catalogue.
#[derive(Clone, Debug, PartialEq)]
pub struct LaunchNode {
    /// Name, namespace, remappings and parameters: exactly what its command line carries.
    pub args: NodeArgs,
    pub restart: Restart,
    /// This node's end ends the graph, and its exit status is the graph's.
    pub stops_graph: bool,
}

impl LaunchNode {
    pub fn name(&self) -> &str {
        self.args.name()
    }
}

/// A validated launch file.
#[derive(Clone, Debug, PartialEq)]
pub struct LaunchFile {
    /// Where it came from (the path, or what `from_str` was told), for messages.
    pub origin: String,
    pub name: String,
    pub domain_id: DomainSpec,
    pub localhost_only: bool,
    pub namespace: String,
    pub stop_timeout_s: f64,
    pub nodes: Vec<LaunchNode>,
    /// `None`: unsecured (the default).
    pub security: Option<SecuritySpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    name: String,
    #[serde(default = "default_domain")]
    domain_id: DomainSpec,
    #[serde(default)]
    localhost_only: bool,
    #[serde(default = "default_namespace")]
    namespace: String,
    #[serde(default = "default_stop_timeout_s")]
    stop_timeout_s: f64,
    nodes: Vec<RawNode>,
    #[serde(default)]
    security: Option<SecuritySpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNode {
    name: String,
    node: String,
    #[serde(default)]
    namespace: Option<String>,
    #[serde(default)]
    parameters: BTreeMap<String, serde_yaml::Value>,
    #[serde(default)]
    remappings: BTreeMap<String, String>,
    #[serde(default)]
    restart: Restart,
    #[serde(default)]
    stops_graph: bool,
}

fn default_domain() -> DomainSpec {
    DomainSpec::Env
}

fn default_namespace() -> String {
    "/".to_string()
}

fn default_stop_timeout_s() -> f64 {
    5.0
}

impl LaunchFile {
    pub fn load(path: &Path) -> Result<LaunchFile, LaunchError> {
        let text = std::fs::read_to_string(path).map_err(|source| LaunchError::Read { path: path.into(), source })?;
        LaunchFile::from_str(&text, &path.display().to_string())
    }

    /// Reads a launch file's text; `origin` names it in every error.
    #[allow(clippy::should_implement_trait)] // two arguments: FromStr cannot carry the origin
    pub fn from_str(text: &str, origin: &str) -> Result<LaunchFile, LaunchError> {
        let raw: RawFile = serde_path_to_error::deserialize(serde_yaml::Deserializer::from_str(text)).map_err(|e| {
            LaunchError::Yaml {
                origin: origin.to_string(),
                field: e.path().to_string(),
                message: e.inner().to_string(),
            }
        })?;
        check_namespace(origin, &raw.namespace)?;
        check_seconds(origin, "stop_timeout_s", raw.stop_timeout_s)?;
        if let Some(security) = &raw.security {
            check_keystore(origin, &security.keystore)?;
        }
        let mut nodes: Vec<LaunchNode> = Vec::with_capacity(raw.nodes.len());
        for node in raw.nodes {
            let node = node_from_raw(origin, &raw.namespace, node)?;
            if nodes.iter().any(|n| n.name() == node.name()) {
                return Err(LaunchError::DuplicateNode { origin: origin.to_string(), node: node.name().to_string() });
            }
            nodes.push(node);
        }
        Ok(LaunchFile {
            origin: origin.to_string(),
            name: raw.name,
            domain_id: raw.domain_id,
            localhost_only: raw.localhost_only,
            namespace: raw.namespace,
            stop_timeout_s: raw.stop_timeout_s,
            nodes,
            security: raw.security,
        })
    }

    /// Applies one `--set node.param=value` override; the value is read by the parameter's type.
    pub fn apply_set(&mut self, assignment: &str) -> Result<(), LaunchError> {
        let origin = format!("--set {assignment}");
        let bad = |message: &str| LaunchError::BadArgument { origin: origin.clone(), message: message.to_string() };
        let (target, value) = assignment.split_once('=').ok_or_else(|| bad("expected node.param=value"))?;
        let (node_name, param) = target.split_once('.').ok_or_else(|| bad("expected node.param=value"))?;
        let known = self.node_names();
        let node = self.nodes.iter_mut().find(|n| n.name() == node_name).ok_or_else(|| LaunchError::UnknownNode {
            origin: format!("{}: {origin}", self.origin),
            node: node_name.to_string(),
            known,
        })?;
        node.args.set_text(&origin, node_name, param, value)
    }

    /// Moves the graph to namespace `namespace`: every node in the file's namespace goes along
    /// (nodes placed elsewhere by their own `namespace:` stay). Two workers on one domain must
    /// differ here, or they would read each other's case topics.
    pub fn set_namespace(&mut self, namespace: &str) -> Result<(), LaunchError> {
        let old = std::mem::replace(&mut self.namespace, namespace.to_string());
        for node in &mut self.nodes {
            if node.args.namespace() == old {
                node.args.set_namespace(&self.origin, namespace)?;
            }
        }
        Ok(())
    }

    pub fn node(&self, name: &str) -> Option<&LaunchNode> {
        self.nodes.iter().find(|n| n.name() == name)
    }

    /// The node names, comma separated, for error messages.
    pub fn node_names(&self) -> String {
        self.nodes.iter().map(|n| n.name()).collect::<Vec<_>>().join(", ")
    }

    /// The domain id the graph's nodes get. `Auto` gives a new value on every call; call once per graph.
    pub fn resolve_domain_id(&self) -> Result<u32, LaunchError> {
        self.domain_id.resolve(std::env::var("ROS_DOMAIN_ID").ok().as_deref())
    }
}

impl DomainSpec {
    /// The id, with `env` the value of `ROS_DOMAIN_ID` (given here so tests need not touch the environment).
    pub fn resolve(self, ros_domain_id: Option<&str>) -> Result<u32, LaunchError> {
        match self {
            DomainSpec::Id(id) => Ok(id),
            DomainSpec::Auto => Ok(auto_domain_id()),
            DomainSpec::Env => match ros_domain_id.map(str::trim) {
                None | Some("") => Ok(0),
                Some(text) => match text.parse::<u32>() {
                    Ok(id) if id <= MAX_DOMAIN_ID => Ok(id),
                    _ => Err(LaunchError::BadDomainId {
                        origin: "ROS_DOMAIN_ID".to_string(),
                        value: format!("`{text}`"),
                        reason: format!("expected an integer 0–{MAX_DOMAIN_ID}"),
                    }),
                },
            },
        }
    }
}

/// 100 + (a mix of pid and clock) mod 100. Not part of any computed result, so the clock is allowed here.
fn auto_domain_id() -> u32 {
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64);
    let mut x = nanos ^ (u64::from(std::process::id()) << 32);
    // splitmix64 finaliser: every input bit reaches the low digits.
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^= x >> 31;
    100 + (x % 100) as u32
}

/// A keystore path is not empty (whether it holds valid enclaves is checked when the graph starts).
fn check_keystore(origin: &str, keystore: &Path) -> Result<(), LaunchError> {
    if keystore.as_os_str().is_empty() {
        return Err(LaunchError::BadArgument {
            origin: origin.to_string(),
            message: "security.keystore is empty; expected the keystore directory".to_string(),
        });
    }
    Ok(())
}

fn check_seconds(origin: &str, what: &str, value: f64) -> Result<(), LaunchError> {
    if value.is_finite() && (0.0..=86_400.0).contains(&value) {
        Ok(())
    } else {
        Err(LaunchError::BadNumber {
            origin: origin.to_string(),
            what: what.to_string(),
            value: value.to_string(),
            reason: "expected seconds between 0 and 86400".to_string(),
        })
    }
}

fn node_from_raw(origin: &str, default_namespace: &str, raw: RawNode) -> Result<LaunchNode, LaunchError> {
    let kind = NodeKind::from_name(&raw.node).ok_or_else(|| LaunchError::UnknownNodeKind {
        origin: origin.to_string(),
        node: raw.name.clone(),
        kind: raw.node.clone(),
        known: NodeKind::known_names(),
    })?;
    let mut args = NodeArgs::new(kind);
    args.set_name(origin, &raw.name)?;
    let node_origin = format!("{origin}: node `{}`", raw.name);
    args.set_namespace(&node_origin, raw.namespace.as_deref().unwrap_or(default_namespace))?;
    for (from, to) in &raw.remappings {
        args.apply_remapping(&node_origin, from, to)?;
    }
    for (param, value) in &raw.parameters {
        args.set_yaml(origin, &raw.name, param, value)?;
    }
    check_seconds(origin, &format!("restart.delay_s of node `{}`", raw.name), raw.restart.delay_s)?;
    Ok(LaunchNode { args, restart: raw.restart, stops_graph: raw.stops_graph })
}

impl<'de> Deserialize<'de> for DomainSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<DomainSpec, D::Error> {
        deserializer.deserialize_any(DomainVisitor)
    }
}

struct DomainVisitor;

impl serde::de::Visitor<'_> for DomainVisitor {
    type Value = DomainSpec;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "an integer 0–{MAX_DOMAIN_ID}, \"auto\" or \"env\"")
    }

    fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<DomainSpec, E> {
        if v <= u64::from(MAX_DOMAIN_ID) {
            Ok(DomainSpec::Id(v as u32))
        } else {
            Err(E::custom(format!("domain id {v} is above {MAX_DOMAIN_ID}, the highest ROS 2 domain id")))
        }
    }

    fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<DomainSpec, E> {
        match u64::try_from(v) {
            Ok(v) => self.visit_u64(v),
            Err(_) => Err(E::custom(format!("domain id {v} is negative; expected 0–{MAX_DOMAIN_ID}"))),
        }
    }

    fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<DomainSpec, E> {
        match v {
            "auto" => Ok(DomainSpec::Auto),
            "env" => Ok(DomainSpec::Env),
            _ => Err(E::custom(format!("domain id `{v}`: expected an integer 0–{MAX_DOMAIN_ID}, \"auto\" or \"env\""))),
        }
    }
}
