//! ROS 2 logging: a line on rosout (so `ros2 topic echo /rosout` sees it) and on stderr, filtered by the
//! node's `log_level`.

use std::sync::Arc;

use ros2_client::log::LogLevel;
use ros2_client::{NodeLoggingHandle, RosoutRaw};

use crate::error::RosError;

/// A log level, lowest first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    Debug,
    Info,
    Warn,
    Error,
}

impl Level {
    /// Reads the `log_level` parameter.
    pub fn parse(text: &str) -> Result<Level, RosError> {
        match text.trim().to_ascii_lowercase().as_str() {
            "debug" => Ok(Level::Debug),
            "info" => Ok(Level::Info),
            "warn" | "warning" => Ok(Level::Warn),
            "error" => Ok(Level::Error),
            _ => Err(RosError::BadLogLevel { value: text.to_string() }),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Level::Debug => "DEBUG",
            Level::Info => "INFO",
            Level::Warn => "WARN",
            Level::Error => "ERROR",
        }
    }

    fn ros(self) -> LogLevel {
        match self {
            Level::Debug => LogLevel::Debug,
            Level::Info => LogLevel::Info,
            Level::Warn => LogLevel::Warn,
            Level::Error => LogLevel::Error,
        }
    }
}

/// A cloneable, thread-safe handle that logs as the node.
#[derive(Clone)]
pub struct Logger {
    rosout: Arc<NodeLoggingHandle>,
    full_name: Arc<str>,
    min_level: Level,
}

impl Logger {
    pub(crate) fn new(rosout: NodeLoggingHandle, full_name: &str, min_level: Level) -> Logger {
        Logger { rosout: Arc::new(rosout), full_name: full_name.into(), min_level }
    }

    pub fn min_level(&self) -> Level {
        self.min_level
    }

    /// Logs `text` when `level` is at least the node's level: to rosout and as
    /// `[LEVEL] [/ns/node] text` on stderr (the launcher prefixes it with the node's name).
    pub fn log(&self, level: Level, text: &str) {
        if level < self.min_level {
            return;
        }
        let stamp = ros2_client::builtin_interfaces::Time::now();
        self.rosout.rosout_raw(stamp, level.ros(), self.rosout.base_name(), text, file!(), "", line!());
        eprintln!("[{}] [{}] {text}", level.name(), self.full_name);
    }

    pub fn debug(&self, text: &str) {
        self.log(Level::Debug, text)
    }
    pub fn info(&self, text: &str) {
        self.log(Level::Info, text)
    }
    pub fn warn(&self, text: &str) {
        self.log(Level::Warn, text)
    }
    pub fn error(&self, text: &str) {
        self.log(Level::Error, text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_parse_and_order() {
        assert_eq!(Level::parse("WARN").ok(), Some(Level::Warn));
        assert_eq!(Level::parse(" debug ").ok(), Some(Level::Debug));
        assert!(Level::Debug < Level::Info && Level::Warn < Level::Error);
        let err = Level::parse("loud").unwrap_err().to_string();
        assert!(err.contains("`loud`") && err.contains("debug, info, warn, error"), "{err}");
    }
}
