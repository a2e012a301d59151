//! The node command-line contract, ROS 2 style:
//! `BINARY --ros-args -r __node:=NAME -r __ns:=/NS -r from:=to -p key:=value ...`.
//!
//! The launcher builds these command lines with [`NodeArgs::to_command_line`]; every node binary reads its own
//! with [`NodeArgs::parse`], which checks names and types against the catalogue and fills in defaults.

use crate::catalogue::{NodeKind, ParamSpec};
use crate::error::LaunchError;
use crate::param::{ParamType, ParamValue};

/// A node's name, namespace, remappings and parameters (every catalogue parameter of its kind, defaults filled).
#[derive(Clone, Debug, PartialEq)]
pub struct NodeArgs {
    kind: NodeKind,
    name: String,
    namespace: String,
    remappings: Vec<(String, String)>,
    /// In catalogue order, one entry per parameter of the kind.
    params: Vec<(&'static ParamSpec, ParamValue)>,
}

impl NodeArgs {
    /// Defaults: the node is named after its kind, in the root namespace, with no remappings.
    pub fn new(kind: NodeKind) -> NodeArgs {
        NodeArgs {
            kind,
            name: kind.name().to_string(),
            namespace: "/".to_string(),
            remappings: Vec::new(),
            params: kind.params().map(|p| (p, p.default_value())).collect(),
        }
    }

    /// Reads the arguments after the program name. Arguments outside a `--ros-args … [--]` section, unknown
    /// flags, unknown parameters and values of the wrong type are errors.
    pub fn parse(kind: NodeKind, args: impl IntoIterator<Item = String>) -> Result<NodeArgs, LaunchError> {
        let origin = format!("{} command line", kind.binary());
        let bad = |message: String| LaunchError::BadArgument { origin: origin.clone(), message };
        let mut out = NodeArgs::new(kind);
        let mut in_ros_args = false;
        let mut args = args.into_iter();
        while let Some(arg) = args.next() {
            match (in_ros_args, arg.as_str()) {
                (_, "--ros-args") => in_ros_args = true,
                (true, "--") => in_ros_args = false,
                (true, flag @ ("-r" | "--remap" | "-p" | "--param")) => {
                    let value = args.next().ok_or_else(|| bad(format!("`{flag}` needs a `name:=value` after it")))?;
                    let (key, text) = value
                        .split_once(":=")
                        .ok_or_else(|| bad(format!("`{flag} {value}`: expected `name:=value`")))?;
                    if flag.starts_with("-r") || flag == "--remap" {
                        out.apply_remapping(&origin, key, text)?;
                    } else {
                        let node = out.name.clone();
                        out.set_text(&origin, &node, key, text)?;
                    }
                }
                (true, other) => return Err(bad(format!("unknown ROS argument `{other}`; expected -r or -p"))),
                (false, other) => return Err(bad(format!("unexpected argument `{other}` outside --ros-args"))),
            }
        }
        Ok(out)
    }

    /// The arguments (after the binary) that [`NodeArgs::parse`] reads back to an equal value. Parameters
    /// equal to their default are left out.
    pub fn to_command_line(&self) -> Vec<String> {
        let mut line = vec!["--ros-args".to_string()];
        line.extend(["-r".to_string(), format!("__node:={}", self.name)]);
        line.extend(["-r".to_string(), format!("__ns:={}", self.namespace)]);
        for (from, to) in &self.remappings {
            line.extend(["-r".to_string(), format!("{from}:={to}")]);
        }
        for (spec, value) in &self.params {
            if *value != spec.default_value() {
                line.extend(["-p".to_string(), format!("{}:={}", spec.name, value.to_text())]);
            }
        }
        line
    }

    pub fn kind(&self) -> NodeKind {
        self.kind
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// `/ns/name`, the node's fully qualified ROS 2 name.
    pub fn fully_qualified_name(&self) -> String {
        if self.namespace == "/" {
            format!("/{}", self.name)
        } else {
            format!("{}/{}", self.namespace, self.name)
        }
    }

    /// Topic and service remappings (`from`, `to`) in the order given; a later one for the same `from` wins.
    pub fn remappings(&self) -> &[(String, String)] {
        &self.remappings
    }

    /// Every parameter of the kind with its value, in catalogue order.
    pub fn params(&self) -> impl Iterator<Item = (&'static str, &ParamValue)> {
        self.params.iter().map(|(spec, value)| (spec.name, value))
    }

    pub fn value(&self, name: &str) -> Option<&ParamValue> {
        self.params.iter().find(|(spec, _)| spec.name == name).map(|(_, value)| value)
    }

    pub fn set_name(&mut self, origin: &str, name: &str) -> Result<(), LaunchError> {
        check_node_name(origin, name)?;
        self.name = name.to_string();
        Ok(())
    }

    pub fn set_namespace(&mut self, origin: &str, namespace: &str) -> Result<(), LaunchError> {
        check_namespace(origin, namespace)?;
        self.namespace = namespace.to_string();
        Ok(())
    }

    /// Adds `from:=to`; `__node`/`__name` and `__ns` set the name and namespace instead.
    pub fn apply_remapping(&mut self, origin: &str, from: &str, to: &str) -> Result<(), LaunchError> {
        match from {
            "__node" | "__name" => self.set_name(origin, to),
            "__ns" => self.set_namespace(origin, to),
            _ => {
                check_topic_name(origin, "remapping source", from)?;
                check_topic_name(origin, "remapping target", to)?;
                self.remappings.retain(|(f, _)| f != from);
                self.remappings.push((from.to_string(), to.to_string()));
                Ok(())
            }
        }
    }

    /// Sets a parameter from a typed value; the type must be the catalogue's.
    pub fn set(&mut self, origin: &str, node: &str, name: &str, value: ParamValue) -> Result<(), LaunchError> {
        let slot = self.slot(origin, node, name)?;
        let expected = slot.0.param_type();
        if value.param_type() != expected {
            return Err(LaunchError::WrongType {
                origin: origin.to_string(),
                node: node.to_string(),
                param: name.to_string(),
                expected,
                got: value.to_text(),
            });
        }
        slot.1 = value;
        Ok(())
    }

    /// Sets a parameter from its text (`-p name:=text`, `--set node.name=text`), read by the catalogue's type.
    pub fn set_text(&mut self, origin: &str, node: &str, name: &str, text: &str) -> Result<(), LaunchError> {
        let slot = self.slot(origin, node, name)?;
        let expected = slot.0.param_type();
        let value = expected.parse_text(text).map_err(|got| wrong_type(origin, node, name, expected, got))?;
        slot.1 = value;
        Ok(())
    }

    /// Sets a parameter from a launch file's YAML value.
    pub fn set_yaml(
        &mut self,
        origin: &str,
        node: &str,
        name: &str,
        yaml: &serde_yaml::Value,
    ) -> Result<(), LaunchError> {
        let slot = self.slot(origin, node, name)?;
        let expected = slot.0.param_type();
        let value = expected.from_yaml(yaml).map_err(|got| wrong_type(origin, node, name, expected, got))?;
        slot.1 = value;
        Ok(())
    }

    fn slot(
        &mut self,
        origin: &str,
        node: &str,
        name: &str,
    ) -> Result<&mut (&'static ParamSpec, ParamValue), LaunchError> {
        let kind = self.kind;
        self.params.iter_mut().find(|(spec, _)| spec.name == name).ok_or_else(|| LaunchError::UnknownParameter {
            origin: origin.to_string(),
            node: node.to_string(),
            kind: kind.name(),
            param: name.to_string(),
            known: kind.known_params(),
        })
    }

    /// The value of an int parameter of the catalogue.
    ///
    /// # Panics
    /// When `name` is not an int parameter of this kind: a mistake in the calling node's code (the catalogue and
    /// the node disagree), never a consequence of input, since `parse` type-checks every value.
    pub fn get_int(&self, name: &str) -> i64 {
        match self.value(name) {
            Some(ParamValue::Int(i)) => *i,
            other => self.misuse(name, "int", other),
        }
    }

    /// The value of a double parameter of the catalogue. Panics as [`NodeArgs::get_int`].
    pub fn get_f64(&self, name: &str) -> f64 {
        match self.value(name) {
            Some(ParamValue::Double(x)) => *x,
            other => self.misuse(name, "double", other),
        }
    }

    /// The value of a bool parameter of the catalogue. Panics as [`NodeArgs::get_int`].
    pub fn get_bool(&self, name: &str) -> bool {
        match self.value(name) {
            Some(ParamValue::Bool(b)) => *b,
            other => self.misuse(name, "bool", other),
        }
    }

    /// The value of a string parameter of the catalogue. Panics as [`NodeArgs::get_int`].
    pub fn get_str(&self, name: &str) -> &str {
        match self.value(name) {
            Some(ParamValue::Str(s)) => s,
            other => self.misuse(name, "string", other),
        }
    }

    /// The value of a string-list parameter of the catalogue. Panics as [`NodeArgs::get_int`].
    pub fn get_list(&self, name: &str) -> &[String] {
        match self.value(name) {
            Some(ParamValue::StrList(items)) => items,
            other => self.misuse(name, "string list", other),
        }
    }

    fn misuse(&self, name: &str, wanted: &str, found: Option<&ParamValue>) -> ! {
        match found {
            None => panic!("node kind `{}` has no parameter `{name}` in the catalogue", self.kind),
            Some(v) => {
                panic!("parameter `{name}` of node kind `{}` is {:?}, not a {wanted}", self.kind, v.param_type())
            }
        }
    }
}

fn wrong_type(origin: &str, node: &str, name: &str, expected: ParamType, got: String) -> LaunchError {
    LaunchError::WrongType {
        origin: origin.to_string(),
        node: node.to_string(),
        param: name.to_string(),
        expected,
        got,
    }
}

fn is_token(s: &str) -> bool {
    s.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn invalid(origin: &str, what: &str, value: &str, rule: &str) -> LaunchError {
    LaunchError::InvalidName {
        origin: origin.to_string(),
        what: what.to_string(),
        value: value.to_string(),
        rule: rule.to_string(),
    }
}

/// A ROS 2 node name: letters, digits and underscores, not starting with a digit.
pub(crate) fn check_node_name(origin: &str, name: &str) -> Result<(), LaunchError> {
    if is_token(name) {
        Ok(())
    } else {
        Err(invalid(origin, "node name", name, "letters, digits and _, not starting with a digit"))
    }
}

/// A ROS 2 namespace: `/` or `/a/b` with node-name tokens, no trailing slash.
pub(crate) fn check_namespace(origin: &str, namespace: &str) -> Result<(), LaunchError> {
    let ok = namespace == "/" || (namespace.starts_with('/') && namespace[1..].split('/').all(is_token));
    if ok {
        Ok(())
    } else {
        Err(invalid(origin, "namespace", namespace, "`/` or `/a/b`, each part letters, digits and _"))
    }
}

/// A topic or service name as a remapping side: relative (`a/b`), absolute (`/a/b`) or private (`~/a`).
fn check_topic_name(origin: &str, what: &str, name: &str) -> Result<(), LaunchError> {
    let body = name.strip_prefix("~/").or_else(|| name.strip_prefix('/')).unwrap_or(name);
    if !body.is_empty() && body.split('/').all(is_token) {
        Ok(())
    } else {
        Err(invalid(origin, what, name, "a topic name such as `a/b`, `/a/b` or `~/a`"))
    }
}
