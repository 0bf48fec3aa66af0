//! rosbag2 bags in MCAP storage: read and write them without DDS or a ROS installation.
//!
//! A rosbag2 bag is a directory with a `metadata.yaml` and one or more `.mcap` files. In the
//! MCAP file (profile `ros2`) each topic is a channel with message encoding `cdr` and metadata
//! `offered_qos_profiles`, whose schema (encoding `ros2msg`) is the full message definition
//! text; each message is a CDR payload: a 4-byte encapsulation header (`00 01 00 00` = CDR
//! little endian) followed by the CDR body.
//!
//! * [`BagReader`] opens a bag directory or a single `.mcap` file and yields raw messages in
//!   log-time order or decodes a whole topic into a [`RosMessage`] type.
//! * [`BagWriter`] writes a bag directory that `ros2 bag info/play` (Humble) and the Python
//!   `rosbags` library read: `<dir>/<dir name>_0.mcap` and `metadata.yaml` (version 5).
//! * [`info`] gives what `ros2 bag info` prints.
//! * [`cdr_decode`] / [`cdr_encode`] convert between payloads and messages.

mod cdr;
mod info;
mod mcap_records;
mod metadata;
mod qos;
mod reader;
#[cfg(test)]
mod tests;
mod writer;

use std::path::PathBuf;

pub use cdr::{cdr_decode, cdr_encode, CdrError, CDR_LE_HEADER};
pub use info::{info, BagInfo};
pub use qos::QosProfileDesc;
pub use reader::{BagReader, Messages, RawMessage, TopicInfo, Truncated};
pub use writer::{BagWriter, TopicId, WrittenBag};

/// rosbag2 metadata version written by [`BagWriter`] (the newest that Humble reads).
pub const METADATA_VERSION: u32 = 5;

/// Errors of reading and writing bags.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// The bag path does not exist.
    #[error("bag not found: {} does not exist", path.display())]
    NotFound {
        /// The path that was given.
        path: PathBuf,
    },
    /// A file listed in `metadata.yaml` does not exist.
    #[error("{} lists {}, which does not exist", metadata.display(), path.display())]
    MissingFile {
        /// The missing file.
        path: PathBuf,
        /// The metadata file that lists it.
        metadata: PathBuf,
    },
    /// A directory without any `.mcap` file.
    #[error("no .mcap file in bag directory {} (and no metadata.yaml naming one)", dir.display())]
    NoMcapFile {
        /// The directory.
        dir: PathBuf,
    },
    /// An I/O error.
    #[error("cannot access {}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file does not start with the MCAP magic.
    #[error("{} is not an MCAP file (no MCAP magic at its start){hint}", path.display())]
    NotMcap {
        /// The file.
        path: PathBuf,
        /// What it looks like instead, if known.
        hint: String,
    },
    /// The bag uses a storage other than MCAP.
    #[error("bag {} uses storage '{storage}'; only 'mcap' is supported (convert it with `ros2 bag convert`)", path.display())]
    UnsupportedStorage {
        /// The bag.
        path: PathBuf,
        /// Its storage identifier.
        storage: String,
    },
    /// `metadata.yaml` could not be understood.
    #[error("invalid rosbag2 metadata {}: {reason}", path.display())]
    BadMetadata {
        /// The metadata file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A record's length field claims more than the record holds (checked before the MCAP
    /// library parses the file: it would believe the claim).
    #[error("{} is corrupt: {source}", path.display())]
    BadRecord {
        /// The file.
        path: PathBuf,
        #[source]
        source: mcap_records::LengthError,
    },
    /// The MCAP file is damaged (truncated, bad CRC, bad record).
    #[error("{} is corrupt or truncated: {source}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// The MCAP library's diagnosis.
        #[source]
        source: mcap::McapError,
    },
    /// The topic is not in the bag.
    #[error("unknown topic '{topic}'; the bag has: {}", if available.is_empty() { "no topics".to_owned() } else { available.join(", ") })]
    UnknownTopic {
        /// The topic asked for.
        topic: String,
        /// The topics the bag has.
        available: Vec<String>,
    },
    /// The topic has another type than the one asked for.
    #[error("topic '{topic}' has type {found}, not {expected}")]
    TypeMismatch {
        /// The topic.
        topic: String,
        /// The type asked for.
        expected: String,
        /// The type in the bag.
        found: String,
    },
    /// CDR encoding or decoding without topic context.
    #[error(transparent)]
    Cdr(#[from] CdrError),
    /// A message of the bag does not decode.
    #[error(
        "cannot decode the message on '{topic}' ({type_name}) logged at {log_time_ns} ns: {source}"
    )]
    Decode {
        /// The topic.
        topic: String,
        /// Its type.
        type_name: String,
        /// Log time of the message (ns).
        log_time_ns: u64,
        /// What went wrong.
        #[source]
        source: CdrError,
    },
    /// [`BagWriter::create`] on a non-empty directory.
    #[error("cannot create bag {}: it exists and is not an empty directory", dir.display())]
    DirNotEmpty {
        /// The directory.
        dir: PathBuf,
    },
    /// [`BagWriter::add_topic`] twice with the same name.
    #[error("topic '{topic}' was already added to the bag")]
    DuplicateTopic {
        /// The topic.
        topic: String,
    },
    /// A [`TopicId`] of another writer.
    #[error("topic id {id} does not belong to this bag writer ({count} topics)")]
    UnknownTopicId {
        /// The id.
        id: usize,
        /// Number of topics of the writer.
        count: usize,
    },
    /// Writing the MCAP file failed.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The MCAP library's error.
        #[source]
        source: mcap::McapError,
    },
    /// An `offered_qos_profiles` string that is not the rosbag2 YAML.
    #[error("invalid offered_qos_profiles: {reason}")]
    BadQos {
        /// What is wrong.
        reason: String,
    },
}
