//! The node runtime: one DDS participant (domain from ROS_DOMAIN_ID or the caller, loopback-only on request,
//! large socket buffers), one ROS 2 node with its parameters declared, rosout logging, the spinner, and the
//! shutdown signal. Every node binary starts one of these first.

use std::net::Ipv4Addr;
use std::time::Duration;

use ros2_client::{Context, MessageTypeName, Name, Node, NodeName, NodeOptions, ParameterValue};
use rustdds::DomainParticipantBuilder;
use vt_launch::{NodeArgs, ParamValue};
use vt_msgs::RosMessage;

use crate::error::RosError;
use crate::logging::{Level, Logger};
use crate::pubsub::{TopicPublisher, TopicSubscription};
use crate::security::{prepare, Outcome, SecurityOptions};
use crate::shutdown::Shutdown;
use crate::topics::{resolve_name, TopicSpec};

/// The highest ROS 2 domain id (ports beyond it do not fit in 16 bits).
pub const MAX_DOMAIN_ID: u16 = 232;

/// What we ask the kernel for as UDP socket buffers: DDS_NOTES §1 (the kernel clamps it to rmem_max).
pub const SOCKET_BUFFER_BYTES: usize = 16 * 1024 * 1024;

/// Where and how the participant runs; [`RuntimeOptions::from_env`] is what a node binary uses, tests set the
/// domain here instead of in the (process-wide) environment.
#[derive(Clone, Debug, PartialEq)]
pub struct RuntimeOptions {
    pub domain_id: u16,
    /// Only 127.0.0.1 is used for discovery and data (ROS_LOCALHOST_ONLY=1).
    pub localhost_only: bool,
    pub socket_buffer_bytes: usize,
    /// Install the SIGINT/SIGTERM handlers that set the shutdown signal.
    pub handle_signals: bool,
    /// DDS Security (`None`: unsecured, the default).
    pub security: Option<SecurityOptions>,
}

impl RuntimeOptions {
    pub fn new(domain_id: u16) -> RuntimeOptions {
        RuntimeOptions {
            domain_id,
            localhost_only: false,
            socket_buffer_bytes: SOCKET_BUFFER_BYTES,
            handle_signals: true,
            security: None,
        }
    }

    /// ROS_DOMAIN_ID (unset or empty = 0), ROS_LOCALHOST_ONLY (`1` = loopback only) and the SROS2 variables
    /// (ROS_SECURITY_ENABLE, _KEYSTORE, _ENCLAVE, _STRATEGY; see [`crate::security`]).
    pub fn from_env() -> Result<RuntimeOptions, RosError> {
        let domain = std::env::var("ROS_DOMAIN_ID").ok();
        let mut options = RuntimeOptions::new(parse_domain_id(domain.as_deref())?);
        options.localhost_only = std::env::var("ROS_LOCALHOST_ONLY").is_ok_and(|v| v.trim() == "1");
        options.security = SecurityOptions::from_env()?;
        Ok(options)
    }
}

/// Reads a ROS_DOMAIN_ID value: unset or blank is domain 0, else an integer 0–232.
pub fn parse_domain_id(value: Option<&str>) -> Result<u16, RosError> {
    let Some(text) = value.map(str::trim).filter(|t| !t.is_empty()) else {
        return Ok(0);
    };
    match text.parse::<u16>() {
        Ok(id) if id <= MAX_DOMAIN_ID => Ok(id),
        _ => Err(RosError::BadDomainId { value: text.to_string() }),
    }
}

/// How large messages are cut and paced (the transport parameters every node has).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransportParams {
    pub chunk_bytes: usize,
    pub chunk_window: usize,
    pub transfer_timeout: Duration,
}

impl TransportParams {
    /// From the node's `chunk_bytes`, `chunk_window` and `transfer_timeout_s`, range-checked.
    pub fn from_args(args: &NodeArgs) -> Result<TransportParams, RosError> {
        let chunk_bytes = args.get_int("chunk_bytes");
        if !(1024..=64 * 1024 * 1024).contains(&chunk_bytes) {
            return Err(RosError::BadParameter {
                name: "chunk_bytes",
                value: chunk_bytes.to_string(),
                rule: "1 KiB to 64 MiB",
            });
        }
        let window = args.get_int("chunk_window");
        if !(1..=256).contains(&window) {
            return Err(RosError::BadParameter { name: "chunk_window", value: window.to_string(), rule: "1 to 256" });
        }
        let timeout = args.get_f64("transfer_timeout_s");
        if !(timeout > 0.0 && timeout <= 86_400.0) {
            return Err(RosError::BadParameter {
                name: "transfer_timeout_s",
                value: timeout.to_string(),
                rule: "more than 0 and at most a day",
            });
        }
        Ok(TransportParams {
            chunk_bytes: chunk_bytes as usize,
            chunk_window: window as usize,
            transfer_timeout: Duration::from_secs_f64(timeout),
        })
    }
}

/// A running ROS 2 node.
pub struct NodeRuntime {
    kind: String,
    args: NodeArgs,
    context: Context,
    node: Node,
    logger: Logger,
    shutdown: Shutdown,
    transport: TransportParams,
    enclave: Option<String>,
}

impl NodeRuntime {
    /// Starts the node with the participant settings of the environment (ROS_DOMAIN_ID, ROS_LOCALHOST_ONLY).
    /// Must run inside a tokio multi-thread runtime.
    pub async fn start(kind: &str, args: NodeArgs) -> Result<NodeRuntime, RosError> {
        NodeRuntime::start_with(kind, args, RuntimeOptions::from_env()?).await
    }

    /// Starts the node with explicit participant settings.
    pub async fn start_with(kind: &str, args: NodeArgs, options: RuntimeOptions) -> Result<NodeRuntime, RosError> {
        if options.domain_id > MAX_DOMAIN_ID {
            return Err(RosError::BadDomainId { value: options.domain_id.to_string() });
        }
        let transport = TransportParams::from_args(&args)?;
        let min_level = Level::parse(args.get_str("log_level"))?;
        let full_name = args.fully_qualified_name();
        let (context, security) = open_context(&options, &full_name)?;
        let node_error = |message: String| RosError::Node { node: full_name.clone(), message };
        let node_name = NodeName::new(args.namespace(), args.name()).map_err(|e| node_error(format!("{e:?}")))?;
        let mut node = context.new_node(node_name, node_options(&args)).map_err(|e| node_error(format!("{e:?}")))?;
        let spinner = node.spinner().map_err(|e| node_error(format!("no spinner: {e:?}")))?;
        tokio::spawn(spinner.spin());
        let logger = Logger::new(node.logging_handle(), &full_name, min_level);
        let shutdown = Shutdown::new();
        if options.handle_signals {
            shutdown.install_signal_handlers()?;
        }
        let enclave = match security {
            Some(Outcome::Secured { enclave, valid_until }) => {
                let until = vt_keystore::time::format_xsd(valid_until);
                logger.info(&format!("DDS Security on: enclave {enclave}, valid until {until}Z"));
                Some(enclave)
            }
            Some(Outcome::Unsecured { warning }) => {
                logger.warn(&warning);
                None
            }
            None => None,
        };
        logger.debug(&format!("{kind} node up on domain {}", options.domain_id));
        Ok(NodeRuntime { kind: kind.to_string(), args, context, node, logger, shutdown, transport, enclave })
    }

    pub fn kind(&self) -> &str {
        &self.kind
    }

    pub fn args(&self) -> &NodeArgs {
        &self.args
    }

    /// `/ns/name`.
    pub fn full_name(&self) -> String {
        self.args.fully_qualified_name()
    }

    pub fn namespace(&self) -> &str {
        self.args.namespace()
    }

    pub fn domain_id(&self) -> u16 {
        self.context.domain_id()
    }

    pub fn transport(&self) -> TransportParams {
        self.transport
    }

    /// The DDS Security enclave the participant authenticated with (`None`: unsecured).
    pub fn enclave(&self) -> Option<&str> {
        self.enclave.as_deref()
    }

    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    /// Logs as the node (rosout and stderr), filtered by `log_level`.
    pub fn log(&self, level: Level, text: &str) {
        self.logger.log(level, text)
    }

    /// The signal set by SIGINT/SIGTERM.
    pub fn shutdown(&self) -> &Shutdown {
        &self.shutdown
    }

    /// Escape hatch: the ros2-client node (actions, services, graph queries).
    pub fn ros_node(&mut self) -> &mut Node {
        &mut self.node
    }

    /// The ros2-client node for queries (matched readers of a publisher).
    pub fn ros_node_ref(&self) -> &Node {
        &self.node
    }

    /// Escape hatch: the ros2-client context (and through it the RustDDS participant).
    pub fn context(&self) -> &Context {
        &self.context
    }

    /// The topic's full ROS name for this node: resolved in its namespace, then remapped.
    pub fn topic_name(&self, spec: &TopicSpec) -> String {
        let namespace = self.args.namespace();
        let resolved = spec.resolve(namespace);
        self.args
            .remappings()
            .iter()
            .rev()
            .find(|(from, _)| resolve_name(namespace, from) == resolved)
            .map(|(_, to)| resolve_name(namespace, to))
            .unwrap_or(resolved)
    }

    /// The ros2-client topic of a table entry (checked: `T` is the entry's type).
    pub(crate) fn ros_topic<T: RosMessage>(
        &mut self,
        spec: &TopicSpec,
        name: &str,
        what: &'static str,
    ) -> Result<rustdds::Topic, RosError> {
        if T::TYPE_NAME != spec.type_name {
            return Err(RosError::WrongType { topic: name.to_string(), expected: spec.type_name, given: T::TYPE_NAME });
        }
        let (package, type_name) = spec.package_and_type();
        let endpoint = |message: String| RosError::Endpoint { what, topic: name.to_string(), message };
        let ros_name = Name::parse(name).map_err(|e| endpoint(format!("bad topic name: {e:?}")))?;
        self.node
            .create_topic(&ros_name, MessageTypeName::new(package, type_name), &spec.qos.profile())
            .map_err(|e| endpoint(format!("{e:?}")))
    }

    /// A typed publisher of a small topic.
    pub fn publisher<T: RosMessage>(&mut self, spec: &TopicSpec) -> Result<TopicPublisher<T>, RosError> {
        let name = self.checked_small(spec, "LargePublisher")?;
        let topic = self.ros_topic::<T>(spec, &name, "a publisher")?;
        let inner = self.node.create_publisher::<T>(&topic, None).map_err(|e| RosError::Endpoint {
            what: "a publisher",
            topic: name.clone(),
            message: format!("{e:?}"),
        })?;
        Ok(TopicPublisher::new(name, inner))
    }

    /// A typed subscription of a small topic (with the topic's QoS, so transient-local data reaches it late).
    pub fn subscription<T: RosMessage + 'static>(
        &mut self,
        spec: &TopicSpec,
    ) -> Result<TopicSubscription<T>, RosError> {
        self.subscription_with_depth(spec, None)
    }

    /// As [`NodeRuntime::subscription`] with a deeper reader history (a reader of a keep-last-1 topic written
    /// by many writers, such as the worker heartbeats).
    pub fn subscription_with_depth<T: RosMessage + 'static>(
        &mut self,
        spec: &TopicSpec,
        depth: Option<usize>,
    ) -> Result<TopicSubscription<T>, RosError> {
        let name = self.checked_small(spec, "LargeSubscription")?;
        let topic = self.ros_topic::<T>(spec, &name, "a subscription")?;
        let qos = depth.map(|depth| spec.qos.profile().history(ros2_client::qos::History::KeepLast { depth }));
        let inner = self.node.create_subscription::<T>(&topic, qos).map_err(|e| RosError::Endpoint {
            what: "a subscription",
            topic: name.clone(),
            message: format!("{e:?}"),
        })?;
        Ok(TopicSubscription::new(name, inner))
    }

    fn checked_small(&self, spec: &TopicSpec, use_instead: &'static str) -> Result<String, RosError> {
        let name = self.topic_name(spec);
        if spec.is_large() {
            return Err(RosError::WrongTransport { topic: name, kind: "chunked", use_instead });
        }
        Ok(name)
    }
}

/// The context, and what security made of the participant (`None`: security not asked for). The enclave is
/// checked (vt-keystore) before RustDDS reads its files.
fn open_context(options: &RuntimeOptions, node: &str) -> Result<(Context, Option<Outcome>), RosError> {
    let domain_id = options.domain_id;
    let fail = |message: String| RosError::Participant { domain_id, message };
    let mut builder = DomainParticipantBuilder::new(domain_id)
        .socket_receive_buffer_size(options.socket_buffer_bytes)
        .socket_send_buffer_size(options.socket_buffer_bytes);
    if options.localhost_only {
        builder = builder.with_only_networks([Ipv4Addr::LOCALHOST]);
    }
    let prepared = options.security.as_ref().map(|security| prepare(security, node)).transpose()?;
    let outcome = match prepared {
        Some(prepared) => {
            if let Some(files) = prepared.files {
                builder = builder.builtin_security(files);
            }
            Some(prepared.outcome)
        }
        None => None,
    };
    let participant = builder.build().map_err(|e| fail(format!("{e:?}")))?;
    let context = Context::from_domain_participant(participant).map_err(|e| fail(format!("{e:?}")))?;
    Ok((context, outcome))
}

/// The node's parameters as ROS 2 parameters (so `ros2 param list/get` shows them).
fn node_options(args: &NodeArgs) -> NodeOptions {
    args.params()
        .fold(NodeOptions::new().enable_rosout(true).start_parameter_services(true), |options, (name, value)| {
            options.declare_parameter(name, ros_parameter(value))
        })
}

/// A launch parameter value as a ROS 2 parameter value.
pub fn ros_parameter(value: &ParamValue) -> ParameterValue {
    match value {
        ParamValue::Bool(b) => ParameterValue::Boolean(*b),
        ParamValue::Int(i) => ParameterValue::Integer(*i),
        ParamValue::Double(x) => ParameterValue::Double(*x),
        ParamValue::Str(s) => ParameterValue::String(s.clone()),
        ParamValue::StrList(items) => ParameterValue::StringArray(items.clone()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use vt_launch::NodeKind;

    #[test]
    fn domain_ids_in_range_only() {
        assert_eq!(parse_domain_id(None).ok(), Some(0));
        assert_eq!(parse_domain_id(Some(" ")).ok(), Some(0));
        assert_eq!(parse_domain_id(Some("232")).ok(), Some(232));
        assert_eq!(parse_domain_id(Some("17")).ok(), Some(17));
        for bad in ["233", "-1", "x", "1e2", "70000"] {
            let err = parse_domain_id(Some(bad)).unwrap_err().to_string();
            assert!(err.contains(&format!("`{bad}`")) && err.contains("0–232"), "{err}");
        }
    }

    #[test]
    fn transport_params_come_from_the_args_and_are_checked() {
        let mut args = NodeArgs::new(NodeKind::Register);
        let t = TransportParams::from_args(&args).unwrap();
        assert_eq!((t.chunk_bytes, t.chunk_window, t.transfer_timeout), (1_048_576, 4, Duration::from_secs(60)));
        args.set_text("test", "register", "chunk_window", "0").unwrap();
        let err = TransportParams::from_args(&args).unwrap_err().to_string();
        assert!(err.contains("chunk_window = 0"), "{err}");
    }

    #[test]
    fn parameters_map_to_ros_types() {
        assert_eq!(ros_parameter(&ParamValue::Int(4)), ParameterValue::Integer(4));
        assert_eq!(
            ros_parameter(&ParamValue::StrList(vec!["a".into()])),
            ParameterValue::StringArray(vec!["a".to_string()])
        );
    }
}
