//! The errors of the node runtime: each names what failed and where (topic, node, reader).

use std::time::Duration;

#[derive(Debug, thiserror::Error)]
pub enum RosError {
    #[error("ROS_DOMAIN_ID `{value}` is not a domain id: expected an integer 0–232")]
    BadDomainId { value: String },
    #[error("log_level `{value}` is not one of debug, info, warn, error")]
    BadLogLevel { value: String },
    #[error("parameter {name} = {value} is out of range: {rule}")]
    BadParameter { name: &'static str, value: String, rule: &'static str },
    #[error("cannot create the DDS participant on domain {domain_id}: {message}")]
    Participant { domain_id: u16, message: String },
    #[error("cannot create node {node}: {message}")]
    Node { node: String, message: String },
    #[error("cannot create {what} for topic {topic}: {message}")]
    Endpoint { what: &'static str, topic: String, message: String },
    #[error("topic {topic} carries {expected}, not {given}")]
    WrongType { topic: String, expected: &'static str, given: &'static str },
    #[error("topic {topic} is {kind}: use {use_instead}")]
    WrongTransport { topic: String, kind: &'static str, use_instead: &'static str },
    #[error("cannot publish on {topic}: {message}")]
    Publish { topic: String, message: String },
    #[error("cannot read from {topic}: {message}")]
    Receive { topic: String, message: String },
    #[error("nothing arrived on {topic} within {:.1} s", waited.as_secs_f64())]
    ReceiveTimeout { topic: String, waited: Duration },
    #[error("no reader of {topic} after {:.0} s: is {consumers} running?", waited.as_secs_f64())]
    NoReader { topic: String, waited: Duration, consumers: String },
    #[error("{topic}: only {acked} of {wanted} readers confirmed transfer {transfer_id} within {:.0} s", waited.as_secs_f64())]
    AckTimeout { topic: String, transfer_id: u64, acked: usize, wanted: usize, waited: Duration },
    #[error("{topic}: reader {reader} rejected transfer {transfer_id}: {error}")]
    Rejected { topic: String, reader: String, transfer_id: u64, error: String },
    #[error("cannot encode for {topic}: {message}")]
    Encode { topic: String, message: String },
    #[error("cannot install the {signal} handler: {message}")]
    Signal { signal: &'static str, message: String },
    #[error("node {node}: DDS Security enclave {enclave}: {source}")]
    Security { node: String, enclave: String, source: vt_keystore::KeystoreError },
    #[error("{variable} `{value}`: expected {expected}")]
    SecurityEnv { variable: &'static str, value: String, expected: &'static str },
}
