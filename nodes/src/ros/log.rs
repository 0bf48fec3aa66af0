//! Node logging: every line goes to stderr (rcutils format) and to `/rosout`.

use ros2_client::{log::LogLevel, rosout::RosoutRaw, Node, NodeLoggingHandle};

/// Severity, ordered like rcutils.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    Debug,
    Info,
    Warn,
    Error,
}

impl Level {
    fn parse(s: &str) -> Level {
        match s.to_ascii_lowercase().as_str() {
            "debug" => Level::Debug,
            "warn" | "warning" => Level::Warn,
            "error" | "fatal" => Level::Error,
            _ => Level::Info,
        }
    }
    fn tag(self) -> &'static str {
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

/// A cloneable logger bound to one node.
#[derive(Clone)]
pub struct Logger {
    handle: std::sync::Arc<NodeLoggingHandle>,
    name: String,
    min: Level,
}

impl Logger {
    pub(crate) fn new(node: &Node, fq_name: &str, level: Option<&str>) -> Logger {
        Logger {
            handle: std::sync::Arc::new(node.logging_handle()),
            name: fq_name.trim_start_matches('/').replace('/', "."),
            min: level.map(Level::parse).unwrap_or(Level::Info),
        }
    }

    pub fn log(&self, level: Level, msg: &str) {
        if level < self.min {
            return;
        }
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        eprintln!(
            "[{}] [{}.{:09}] [{}]: {}",
            level.tag(),
            now.as_secs(),
            now.subsec_nanos(),
            self.name,
            msg
        );
        self.handle.rosout_raw(
            ros2_client::builtin_interfaces::Time::now(),
            level.ros(),
            &self.name,
            msg,
            file!(),
            "",
            line!(),
        );
    }
    pub fn debug(&self, msg: impl AsRef<str>) {
        self.log(Level::Debug, msg.as_ref())
    }
    pub fn info(&self, msg: impl AsRef<str>) {
        self.log(Level::Info, msg.as_ref())
    }
    pub fn warn(&self, msg: impl AsRef<str>) {
        self.log(Level::Warn, msg.as_ref())
    }
    pub fn error(&self, msg: impl AsRef<str>) {
        self.log(Level::Error, msg.as_ref())
    }
}
