//! vt-ros: the ROS 2 runtime of the valvetrack nodes, the only library that links DDS.
//!
//! - [`topics`]: every topic with its type, QoS, producers and consumers ([`topics::topics_markdown`] for the
//!   README).
//! - [`NodeRuntime`]: participant (ROS_DOMAIN_ID, ROS_LOCALHOST_ONLY, 16 MiB socket buffers), node, parameters,
//!   rosout logging, spinner, SIGINT/SIGTERM shutdown signal, typed pub/sub of the small topics.
//! - [`security`]: DDS Security (SROS2 variables, enclave checks, RustDDS's built-in plugins).
//! - [`transfer`]: large messages as flow-controlled chunks with reassembly, SHA-256 check and
//!   application-level acknowledgement.

pub mod error;
pub mod logging;
pub mod pubsub;
pub mod reassembly;
pub mod runtime;
pub mod security;
pub mod shutdown;
pub mod topics;
pub mod transfer;

pub use error::RosError;
pub use logging::{Level, Logger};
pub use pubsub::{TopicPublisher, TopicSubscription};
pub use runtime::{parse_domain_id, NodeRuntime, RuntimeOptions, TransportParams, MAX_DOMAIN_ID};
pub use security::{SecurityOptions, SecurityStrategy};
pub use shutdown::Shutdown;
pub use topics::{QosClass, TopicSpec, ALL_TOPICS};
pub use transfer::{LargePublisher, LargeSubscription, TransferInfo};

/// Re-exported so nodes use the same versions.
pub use ros2_client;
pub use rustdds;
