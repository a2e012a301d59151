//! Typed publishers and subscriptions of the small topics (plain ros2-client endpoints, so stock ROS 2 tools
//! see them as `rt/<name>` with type `valvetrack_msgs::msg::dds_::X_`).

use std::time::Duration;

use ros2_client::{MessageInfo, Publisher, Subscription};
use vt_msgs::RosMessage;

use crate::error::RosError;

pub struct TopicPublisher<T: RosMessage> {
    topic: String,
    inner: Publisher<T>,
}

impl<T: RosMessage> TopicPublisher<T> {
    pub(crate) fn new(topic: String, inner: Publisher<T>) -> Self {
        TopicPublisher { topic, inner }
    }

    /// The full ROS name.
    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// Publishes one message (waits at most a second for room in the reliable send window).
    pub async fn publish(&self, message: T) -> Result<(), RosError> {
        self.inner
            .async_publish(message)
            .await
            .map_err(|e| RosError::Publish { topic: self.topic.clone(), message: e.to_string() })
    }

    /// The raw ros2-client publisher (for its GUID or liveliness).
    pub fn inner(&self) -> &Publisher<T> {
        &self.inner
    }
}

pub struct TopicSubscription<T: RosMessage> {
    topic: String,
    inner: Subscription<T>,
}

impl<T: RosMessage + 'static> TopicSubscription<T> {
    pub(crate) fn new(topic: String, inner: Subscription<T>) -> Self {
        TopicSubscription { topic, inner }
    }

    pub fn topic(&self) -> &str {
        &self.topic
    }

    /// The next message, waiting at most `limit`.
    pub async fn next(&self, limit: Duration) -> Result<(T, MessageInfo), RosError> {
        match tokio::time::timeout(limit, self.inner.async_take()).await {
            Err(_) => Err(RosError::ReceiveTimeout { topic: self.topic.clone(), waited: limit }),
            Ok(result) => result.map_err(|e| RosError::Receive { topic: self.topic.clone(), message: e.to_string() }),
        }
    }

    /// A message already received, if any (never waits).
    pub fn try_next(&self) -> Result<Option<(T, MessageInfo)>, RosError> {
        self.inner.take().map_err(|e| RosError::Receive { topic: self.topic.clone(), message: e.to_string() })
    }
}
