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

use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use hsr_handover_msgs::RosMessage;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

/// Encapsulation header of a little-endian CDR payload (what ROS 2 writes).
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// The MCAP magic at the start (and end) of every MCAP file.
const MCAP_MAGIC: &[u8] = mcap::MAGIC;

/// rosbag2 metadata version written by [`BagWriter`] (the newest that Humble reads).
pub const METADATA_VERSION: u32 = 5;

/// Errors of CDR encoding and decoding.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    /// Fewer than 4 bytes: not even the encapsulation header.
    #[error("CDR payload of {len} bytes is shorter than the 4-byte encapsulation header")]
    TooShort {
        /// Length of the payload.
        len: usize,
    },
    /// An encapsulation other than plain CDR.
    #[error(
        "unsupported CDR encapsulation header {:02x} {:02x} {:02x} {:02x}: only plain CDR \
         (00 00 = big endian, 00 01 = little endian) is supported, not XCDR2 or parameter lists",
        header[0], header[1], header[2], header[3]
    )]
    BadHeader {
        /// The four header bytes.
        header: [u8; 4],
    },
    /// The body does not decode as the requested type.
    #[error("malformed CDR body: {0}")]
    Malformed(String),
    /// The body decoded but more than padding is left: probably the wrong type.
    #[error("{extra} bytes left over after the message (at most 3 zero padding bytes are allowed): is it the right message type?")]
    TrailingBytes {
        /// Unread bytes after the message.
        extra: usize,
    },
    /// Serialization failed (only custom `Serialize` impls can do that).
    #[error("CDR encoding failed: {0}")]
    Encode(String),
}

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

// ---------------------------------------------------------------------------------------------
// CDR

/// Decodes a CDR payload (4-byte encapsulation header + body) as `T`.
///
/// Accepts plain CDR in either byte order (`00 00`, `00 01`); anything else (XCDR2, parameter
/// lists) is a [`CdrError::BadHeader`]. At most 3 zero padding bytes may follow the message.
pub fn cdr_decode<T: DeserializeOwned>(payload: &[u8]) -> Result<T, CdrError> {
    let Some((header, body)) = payload.split_first_chunk::<4>() else {
        return Err(CdrError::TooShort { len: payload.len() });
    };
    let result = match (header[0], header[1]) {
        (0x00, 0x01) => cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(body),
        (0x00, 0x00) => cdr_encoding::from_bytes::<T, byteorder::BigEndian>(body),
        _ => return Err(CdrError::BadHeader { header: *header }),
    };
    let (value, consumed) = result.map_err(|e| CdrError::Malformed(e.to_string()))?;
    let rest = body.get(consumed..).unwrap_or_default();
    if rest.len() > 3 || rest.iter().any(|&b| b != 0) {
        return Err(CdrError::TrailingBytes { extra: rest.len() });
    }
    Ok(value)
}

/// Encodes `value` as a little-endian CDR payload with the `00 01 00 00` header.
pub fn cdr_encode<T: Serialize>(value: &T) -> Result<Vec<u8>, CdrError> {
    let mut out = Vec::with_capacity(64);
    out.extend_from_slice(&CDR_LE_HEADER);
    cdr_encoding::to_writer::<T, byteorder::LittleEndian, _>(&mut out, value)
        .map_err(|e| CdrError::Encode(e.to_string()))?;
    Ok(out)
}

fn check_cdr_header(payload: &[u8]) -> Result<(), CdrError> {
    match payload.first_chunk::<4>() {
        None => Err(CdrError::TooShort { len: payload.len() }),
        Some(h) if h[0] == 0 && h[1] <= 1 => Ok(()),
        Some(h) => Err(CdrError::BadHeader { header: *h }),
    }
}

// ---------------------------------------------------------------------------------------------
// QoS

/// The QoS a topic was offered with, as far as a bag records it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct QosProfileDesc {
    /// Reliable (`true`) or best effort.
    pub reliable: bool,
    /// Transient local (latched, `true`) or volatile.
    pub transient_local: bool,
    /// History depth (keep last); 0 = unknown (as `ros2 bag record` writes it).
    pub depth: u32,
}

impl Default for QosProfileDesc {
    /// rclcpp's default: reliable, volatile, keep last 10.
    fn default() -> Self {
        Self::reliable(10)
    }
}

impl QosProfileDesc {
    /// Reliable, volatile, keep last `depth`.
    pub const fn reliable(depth: u32) -> Self {
        Self {
            reliable: true,
            transient_local: false,
            depth,
        }
    }

    /// Best effort, volatile, keep last `depth` (sensor data).
    pub const fn best_effort(depth: u32) -> Self {
        Self {
            reliable: false,
            transient_local: false,
            depth,
        }
    }

    /// Reliable, transient local, keep last 1 (e.g. `/robot_description`).
    pub const fn latched() -> Self {
        Self {
            reliable: true,
            transient_local: true,
            depth: 1,
        }
    }

    /// The `offered_qos_profiles` string rosbag2 (Humble) writes: a YAML list of one profile
    /// (history 1 = keep last with `depth`, or 3 = unknown if `depth` is 0; reliability
    /// 1 = reliable, 2 = best effort; durability 1 = transient local, 2 = volatile; infinite
    /// deadline, lifespan and lease; liveliness 1 = automatic).
    pub fn to_rosbag2_yaml(&self) -> String {
        const INFINITE: &str = "\n    sec: 2147483647\n    nsec: 4294967295";
        let history = if self.depth == 0 { 3 } else { 1 };
        let reliability = if self.reliable { 1 } else { 2 };
        let durability = if self.transient_local { 1 } else { 2 };
        format!(
            "- history: {history}\n  depth: {}\n  reliability: {reliability}\n  durability: {durability}\n  deadline:{INFINITE}\n  lifespan:{INFINITE}\n  liveliness: 1\n  liveliness_lease_duration:{INFINITE}\n  avoid_ros_namespace_conventions: false",
            self.depth
        )
    }

    /// Parses an `offered_qos_profiles` string (one entry per publisher; empty = none).
    /// Unknown / system-default reliability counts as reliable, durability as volatile.
    pub fn from_rosbag2_yaml(yaml: &str) -> Result<Vec<Self>, BagError> {
        if yaml.trim().is_empty() {
            return Ok(Vec::new());
        }
        let bad = |reason: String| BagError::BadQos { reason };
        let value: serde_yaml::Value =
            serde_yaml::from_str(yaml).map_err(|e| bad(e.to_string()))?;
        let list = value
            .as_sequence()
            .ok_or_else(|| bad("not a YAML list of profiles".into()))?;
        list.iter()
            .map(|p| {
                let int = |key: &str| p.get(key).and_then(serde_yaml::Value::as_u64);
                let reliability = int("reliability")
                    .ok_or_else(|| bad(format!("profile without reliability: {p:?}")))?;
                let durability = int("durability")
                    .ok_or_else(|| bad(format!("profile without durability: {p:?}")))?;
                let depth = int("depth").unwrap_or(0);
                Ok(Self {
                    reliable: reliability != 2,
                    transient_local: durability == 1,
                    depth: u32::try_from(depth)
                        .map_err(|_| bad(format!("depth {depth} out of range")))?,
                })
            })
            .collect()
    }
}

// ---------------------------------------------------------------------------------------------
// Reading

/// A topic of a bag.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TopicInfo {
    /// Topic name, e.g. `/mocap/baton`.
    pub name: String,
    /// ROS type, e.g. `geometry_msgs/msg/PoseStamped`.
    pub type_name: String,
    /// Number of messages.
    pub message_count: u64,
    /// Serialization format (`cdr`).
    pub serialization_format: String,
    /// The `offered_qos_profiles` YAML (may be empty).
    pub offered_qos_profiles: String,
}

/// One message of a bag, undecoded.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RawMessage {
    /// Topic name.
    pub topic: String,
    /// ROS type of the topic.
    pub type_name: String,
    /// Time the message was logged (ns since the epoch).
    pub log_time_ns: u64,
    /// Time the message was published (ns; rosbag2 Humble writes the log time).
    pub publish_time_ns: u64,
    /// Sequence number within its channel (often 0).
    pub sequence: u32,
    /// CDR payload including the 4-byte encapsulation header.
    pub data: Vec<u8>,
}

impl RawMessage {
    /// Decodes the payload as `T` (the topic's type is not checked; see [`BagReader::read_topic`]).
    pub fn decode<T: DeserializeOwned>(&self) -> Result<T, BagError> {
        cdr_decode(&self.data).map_err(|source| BagError::Decode {
            topic: self.topic.clone(),
            type_name: self.type_name.clone(),
            log_time_ns: self.log_time_ns,
            source,
        })
    }
}

/// Iterator over the messages of a bag in log-time order; a read error (corrupt data) comes
/// after the messages that could be read before it, and ends the iteration.
#[derive(Debug)]
pub struct Messages {
    messages: std::vec::IntoIter<RawMessage>,
    error: Option<BagError>,
}

impl Iterator for Messages {
    type Item = Result<RawMessage, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        match self.messages.next() {
            Some(m) => Some(Ok(m)),
            None => self.error.take().map(Err),
        }
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let n = self.messages.len() + usize::from(self.error.is_some());
        (n, Some(n))
    }
}

#[derive(Debug)]
struct McapFile {
    path: PathBuf,
    data: Vec<u8>,
}

/// What `metadata.yaml` says about the topics, used when the MCAP lacks schemas.
#[derive(Debug, Default)]
struct MetadataTopics {
    types: HashMap<String, (String, String)>,
}

/// Reads a rosbag2 MCAP bag (a directory with `metadata.yaml`, or one `.mcap` file).
///
/// The files are read into memory; summary data (topics, counts, times) come from the MCAP
/// summary section, or from a scan of the file if it has none. [`messages`](Self::messages)
/// and [`read_topic`](Self::read_topic) read the requested messages (checking chunk CRCs) and
/// sort them by log time in memory, so a bag should fit in memory about twice.
#[derive(Debug)]
pub struct BagReader {
    path: PathBuf,
    files: Vec<McapFile>,
    topics: Vec<TopicInfo>,
    start_time_ns: u64,
    end_time_ns: u64,
    message_count: u64,
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> BagError + '_ {
    move |source| BagError::Io {
        path: path.to_owned(),
        source,
    }
}

fn read_metadata(dir: &Path) -> Result<Option<(Vec<PathBuf>, MetadataTopics)>, BagError> {
    let meta_path = dir.join("metadata.yaml");
    if !meta_path.is_file() {
        return Ok(None);
    }
    let text = fs::read_to_string(&meta_path).map_err(io_error(&meta_path))?;
    let bad = |reason: String| BagError::BadMetadata {
        path: meta_path.clone(),
        reason,
    };
    let yaml: serde_yaml::Value = serde_yaml::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let info = yaml
        .get("rosbag2_bagfile_information")
        .ok_or_else(|| bad("no rosbag2_bagfile_information".into()))?;
    if let Some(storage) = info
        .get("storage_identifier")
        .and_then(serde_yaml::Value::as_str)
    {
        if storage != "mcap" {
            return Err(BagError::UnsupportedStorage {
                path: dir.to_owned(),
                storage: storage.to_owned(),
            });
        }
    }
    let rel = info
        .get("relative_file_paths")
        .and_then(serde_yaml::Value::as_sequence)
        .ok_or_else(|| bad("no relative_file_paths list".into()))?;
    let mut files = Vec::new();
    for entry in rel {
        let name = entry
            .as_str()
            .ok_or_else(|| bad(format!("relative file path {entry:?} is not a string")))?;
        // Old rosbag2 versions wrote the paths with the bag directory's name in front.
        let direct = dir.join(name);
        let path = match dir.parent() {
            Some(parent) if !direct.exists() && parent.join(name).is_file() => parent.join(name),
            _ => direct,
        };
        if !path.is_file() {
            return Err(BagError::MissingFile {
                path,
                metadata: meta_path.clone(),
            });
        }
        files.push(path);
    }
    let mut topics = MetadataTopics::default();
    if let Some(list) = info
        .get("topics_with_message_count")
        .and_then(serde_yaml::Value::as_sequence)
    {
        for t in list {
            let meta = t.get("topic_metadata");
            let field = |k: &str| {
                meta.and_then(|m| m.get(k))
                    .and_then(serde_yaml::Value::as_str)
                    .unwrap_or_default()
                    .to_owned()
            };
            topics.types.insert(
                field("name"),
                (field("type"), field("offered_qos_profiles")),
            );
        }
    }
    Ok(Some((files, topics)))
}

fn load_mcap(path: &Path) -> Result<McapFile, BagError> {
    let data = fs::read(path).map_err(io_error(path))?;
    if !data.starts_with(MCAP_MAGIC) {
        let hint = if data.starts_with(b"SQLite format 3\0") {
            "; it is an SQLite (sqlite3 storage) bag: convert it with `ros2 bag convert`".to_owned()
        } else if data.len() < MCAP_MAGIC.len() {
            format!("; it has only {} bytes", data.len())
        } else {
            String::new()
        };
        return Err(BagError::NotMcap {
            path: path.to_owned(),
            hint,
        });
    }
    Ok(McapFile {
        path: path.to_owned(),
        data,
    })
}

/// Per-channel facts of one file.
struct ChannelFacts {
    topic: String,
    type_name: String,
    qos: String,
    encoding: String,
}

fn channel_facts(channel: &mcap::Channel<'_>, meta: &MetadataTopics) -> ChannelFacts {
    let from_meta = meta.types.get(&channel.topic);
    let type_name = match &channel.schema {
        Some(s) if !s.name.is_empty() => s.name.clone(),
        _ => from_meta.map(|(t, _)| t.clone()).unwrap_or_default(),
    };
    let qos = channel
        .metadata
        .get("offered_qos_profiles")
        .cloned()
        .or_else(|| from_meta.map(|(_, q)| q.clone()))
        .unwrap_or_default();
    ChannelFacts {
        topic: channel.topic.clone(),
        type_name,
        qos,
        encoding: channel.message_encoding.clone(),
    }
}

impl BagReader {
    /// Opens a bag directory (with `metadata.yaml`, or containing `.mcap` files) or one `.mcap`
    /// file, and reads its summary. A truncated or damaged file is a [`BagError::Corrupt`].
    pub fn open(path: impl AsRef<Path>) -> Result<Self, BagError> {
        let path = path.as_ref();
        if !path.exists() {
            return Err(BagError::NotFound {
                path: path.to_owned(),
            });
        }
        let (file_paths, meta) = if path.is_dir() {
            match read_metadata(path)? {
                Some((files, meta)) if !files.is_empty() => (files, meta),
                _ => {
                    let mut files: Vec<PathBuf> = fs::read_dir(path)
                        .map_err(io_error(path))?
                        .filter_map(|e| e.ok().map(|e| e.path()))
                        .filter(|p| p.extension().is_some_and(|x| x == "mcap") && p.is_file())
                        .collect();
                    files.sort();
                    if files.is_empty() {
                        return Err(BagError::NoMcapFile {
                            dir: path.to_owned(),
                        });
                    }
                    (files, MetadataTopics::default())
                }
            }
        } else {
            (vec![path.to_owned()], MetadataTopics::default())
        };

        let mut reader = Self {
            path: path.to_owned(),
            files: Vec::new(),
            topics: Vec::new(),
            start_time_ns: u64::MAX,
            end_time_ns: 0,
            message_count: 0,
        };
        let mut topic_index: HashMap<String, usize> = HashMap::new();
        for file_path in &file_paths {
            let file = load_mcap(file_path)?;
            let corrupt = |source| BagError::Corrupt {
                path: file_path.clone(),
                source,
            };
            let summary = mcap::Summary::read(&file.data).map_err(corrupt)?;
            // channel id -> (facts, count); times of this file.
            let mut channels: BTreeMap<u16, (ChannelFacts, u64)> = BTreeMap::new();
            let mut times: Option<(u64, u64)> = None;
            // Use the summary if it has statistics for every channel it counts.
            let usable = summary.filter(|s| {
                s.stats.as_ref().is_some_and(|st| {
                    st.channel_message_counts
                        .keys()
                        .all(|id| s.channels.contains_key(id))
                })
            });
            match usable {
                Some(summary) => {
                    for (id, ch) in &summary.channels {
                        channels.insert(*id, (channel_facts(ch, &meta), 0));
                    }
                    if let Some(stats) = &summary.stats {
                        for (id, n) in &stats.channel_message_counts {
                            if let Some(entry) = channels.get_mut(id) {
                                entry.1 = *n;
                            }
                        }
                        if stats.message_count > 0 {
                            times = Some((stats.message_start_time, stats.message_end_time));
                        }
                    }
                }
                _ => {
                    // No summary statistics: scan the whole file.
                    for m in mcap::MessageStream::new(&file.data).map_err(corrupt)? {
                        let m = m.map_err(corrupt)?;
                        let entry = channels
                            .entry(m.channel.id)
                            .or_insert_with(|| (channel_facts(&m.channel, &meta), 0));
                        entry.1 += 1;
                        times = Some(match times {
                            None => (m.log_time, m.log_time),
                            Some((a, b)) => (a.min(m.log_time), b.max(m.log_time)),
                        });
                    }
                }
            }
            for (facts, count) in channels.into_values() {
                match topic_index.get(&facts.topic) {
                    Some(&i) => reader.topics[i].message_count += count,
                    None => {
                        topic_index.insert(facts.topic.clone(), reader.topics.len());
                        reader.topics.push(TopicInfo {
                            name: facts.topic,
                            type_name: facts.type_name,
                            message_count: count,
                            serialization_format: facts.encoding,
                            offered_qos_profiles: facts.qos,
                        });
                    }
                }
                reader.message_count += count;
            }
            if let Some((start, end)) = times {
                reader.start_time_ns = reader.start_time_ns.min(start);
                reader.end_time_ns = reader.end_time_ns.max(end);
            }
            reader.files.push(file);
        }
        if reader.start_time_ns > reader.end_time_ns {
            reader.start_time_ns = 0;
            reader.end_time_ns = 0;
        }
        Ok(reader)
    }

    /// The path that was opened.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The MCAP files of the bag.
    pub fn files(&self) -> Vec<&Path> {
        self.files.iter().map(|f| f.path.as_path()).collect()
    }

    /// Total size of the MCAP files (bytes).
    pub fn size_bytes(&self) -> u64 {
        self.files.iter().map(|f| f.data.len() as u64).sum()
    }

    /// The topics, in the order of their channels.
    pub fn topics(&self) -> Vec<TopicInfo> {
        self.topics.clone()
    }

    /// One topic, or [`BagError::UnknownTopic`] listing the topics that exist.
    pub fn topic(&self, name: &str) -> Result<&TopicInfo, BagError> {
        self.topics
            .iter()
            .find(|t| t.name == name)
            .ok_or_else(|| BagError::UnknownTopic {
                topic: name.to_owned(),
                available: self.topics.iter().map(|t| t.name.clone()).collect(),
            })
    }

    /// Number of messages.
    pub fn message_count(&self) -> u64 {
        self.message_count
    }

    /// Log time of the first message (ns; 0 for an empty bag).
    pub fn start_time_ns(&self) -> u64 {
        self.start_time_ns
    }

    /// Log time of the last message (ns; 0 for an empty bag).
    pub fn end_time_ns(&self) -> u64 {
        self.end_time_ns
    }

    /// Time from the first to the last message.
    pub fn duration(&self) -> std::time::Duration {
        std::time::Duration::from_nanos(self.end_time_ns - self.start_time_ns)
    }

    fn collect(&self, wanted: impl Fn(&str) -> bool) -> Messages {
        let mut messages = Vec::new();
        let mut error = None;
        'files: for file in &self.files {
            let corrupt = |source| BagError::Corrupt {
                path: file.path.clone(),
                source,
            };
            let stream = match mcap::MessageStream::new_with_options(
                &file.data,
                mcap::read::Options::ValidateChunkCrcs.into(),
            ) {
                Ok(s) => s,
                Err(e) => {
                    error = Some(corrupt(e));
                    break;
                }
            };
            for m in stream {
                match m {
                    Ok(m) if wanted(&m.channel.topic) => {
                        let type_name = match &m.channel.schema {
                            Some(s) if !s.name.is_empty() => s.name.clone(),
                            _ => self
                                .topics
                                .iter()
                                .find(|t| t.name == m.channel.topic)
                                .map(|t| t.type_name.clone())
                                .unwrap_or_default(),
                        };
                        messages.push(RawMessage {
                            topic: m.channel.topic.clone(),
                            type_name,
                            log_time_ns: m.log_time,
                            publish_time_ns: m.publish_time,
                            sequence: m.sequence,
                            data: m.data.into_owned(),
                        });
                    }
                    Ok(_) => {}
                    Err(e) => {
                        error = Some(corrupt(e));
                        break 'files;
                    }
                }
            }
        }
        // Stable: messages of equal log time keep their file order.
        messages.sort_by_key(|m| m.log_time_ns);
        Messages {
            messages: messages.into_iter(),
            error,
        }
    }

    /// All messages in log-time order (ties in file order).
    pub fn messages(&self) -> Messages {
        self.collect(|_| true)
    }

    /// The messages of one topic in log-time order ([`BagError::UnknownTopic`] if absent).
    pub fn topic_messages(&self, topic: &str) -> Result<Messages, BagError> {
        self.topic(topic)?;
        Ok(self.collect(|t| t == topic))
    }

    /// Decodes every message of `topic` as `T`: `(log_time_ns, message)` in log-time order.
    ///
    /// Errors if the topic is unknown (listing the topics that exist), if its type is not
    /// `T::TYPE_NAME`, if the file is damaged, or if a message does not decode.
    pub fn read_topic<T: RosMessage>(&self, topic: &str) -> Result<Vec<(u64, T)>, BagError> {
        let info = self.topic(topic)?;
        if info.type_name != T::TYPE_NAME {
            return Err(BagError::TypeMismatch {
                topic: topic.to_owned(),
                expected: T::TYPE_NAME.to_owned(),
                found: info.type_name.clone(),
            });
        }
        self.collect(|t| t == topic)
            .map(|m| {
                let m = m?;
                Ok((m.log_time_ns, m.decode::<T>()?))
            })
            .collect()
    }
}

// ---------------------------------------------------------------------------------------------
// Info

/// What `ros2 bag info` shows about a bag.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BagInfo {
    /// The bag's path.
    pub path: PathBuf,
    /// Names of its MCAP files.
    pub files: Vec<String>,
    /// Total size of the MCAP files (bytes).
    pub size_bytes: u64,
    /// Storage identifier (`mcap`).
    pub storage_identifier: String,
    /// First log time (ns).
    pub start_time_ns: u64,
    /// Last log time (ns).
    pub end_time_ns: u64,
    /// Number of messages.
    pub message_count: u64,
    /// The topics.
    pub topics: Vec<TopicInfo>,
}

impl BagInfo {
    /// `end - start` (ns).
    pub fn duration_ns(&self) -> u64 {
        self.end_time_ns - self.start_time_ns
    }
}

/// Reads the summary of the bag at `path` (see [`BagReader::open`]). Its `Display` is laid out
/// like `ros2 bag info` (times in UTC).
pub fn info(path: impl AsRef<Path>) -> Result<BagInfo, BagError> {
    let reader = BagReader::open(path)?;
    Ok(BagInfo {
        path: reader.path.clone(),
        files: reader
            .files
            .iter()
            .map(|f| {
                f.path
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| f.path.display().to_string())
            })
            .collect(),
        size_bytes: reader.size_bytes(),
        storage_identifier: "mcap".to_owned(),
        start_time_ns: reader.start_time_ns,
        end_time_ns: reader.end_time_ns,
        message_count: reader.message_count,
        topics: reader.topics(),
    })
}

fn format_size(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["B", "KiB", "MiB", "GiB", "TiB"];
    if bytes < 1024 {
        return format!("{bytes} B");
    }
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit < UNITS.len() - 1 {
        value /= 1024.0;
        unit += 1;
    }
    format!("{value:.1} {}", UNITS[unit])
}

/// `Mon dd yyyy HH:MM:SS.mmm (secs.nanos)` in UTC, like `ros2 bag info`.
fn format_time(ns: u64) -> String {
    const MONTHS: [&str; 12] = [
        "Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec",
    ];
    let secs = ns / 1_000_000_000;
    let nanos = ns % 1_000_000_000;
    let days = (secs / 86_400) as i64;
    let tod = secs % 86_400;
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    let month_name = MONTHS
        .get(usize::try_from(month - 1).unwrap_or(0))
        .copied()
        .unwrap_or("???");
    format!(
        "{month_name} {day:>2} {year} {:02}:{:02}:{:02}.{:03} ({secs}.{nanos:09})",
        tod / 3600,
        tod % 3600 / 60,
        tod % 60,
        nanos / 1_000_000
    )
}

impl fmt::Display for BagInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const INDENT: &str = "                   ";
        writeln!(f)?;
        for (i, file) in self.files.iter().enumerate() {
            let label = if i == 0 {
                "Files:             "
            } else {
                INDENT
            };
            writeln!(f, "{label}{file}")?;
        }
        writeln!(f, "Bag size:          {}", format_size(self.size_bytes))?;
        writeln!(f, "Storage id:        {}", self.storage_identifier)?;
        writeln!(
            f,
            "Duration:          {:.3}s",
            self.duration_ns() as f64 * 1e-9
        )?;
        writeln!(f, "Start:             {}", format_time(self.start_time_ns))?;
        writeln!(f, "End:               {}", format_time(self.end_time_ns))?;
        writeln!(f, "Messages:          {}", self.message_count)?;
        if self.topics.is_empty() {
            writeln!(f, "Topic information: ")?;
        }
        let name_width = self.topics.iter().map(|t| t.name.len()).max().unwrap_or(0);
        let type_width = self
            .topics
            .iter()
            .map(|t| t.type_name.len())
            .max()
            .unwrap_or(0);
        let count_width = self
            .topics
            .iter()
            .map(|t| t.message_count.to_string().len())
            .max()
            .unwrap_or(0);
        for (i, t) in self.topics.iter().enumerate() {
            let label = if i == 0 {
                "Topic information: "
            } else {
                INDENT
            };
            writeln!(
                f,
                "{label}Topic: {:<name_width$} | Type: {:<type_width$} | Count: {:<count_width$} | Serialization Format: {}",
                t.name, t.type_name, t.message_count, t.serialization_format
            )?;
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Writing

/// A topic of a [`BagWriter`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TopicId(usize);

#[derive(Debug)]
struct WriterTopic {
    name: String,
    type_name: String,
    qos: String,
    channel_id: u16,
    count: u64,
    sequence: u32,
}

/// What [`BagWriter::finish`] wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WrittenBag {
    /// The bag directory.
    pub dir: PathBuf,
    /// The MCAP file.
    pub mcap_path: PathBuf,
    /// The metadata file.
    pub metadata_path: PathBuf,
    /// Number of messages.
    pub message_count: u64,
}

type McapWriter = mcap::Writer<BufWriter<fs::File>>;

/// Writes a rosbag2 bag directory: `<dir>/<dir name>_0.mcap` and `metadata.yaml`.
///
/// Call [`finish`](Self::finish) to close it and see errors; a writer dropped without it
/// still finishes the bag as well as it can (so that an interrupted recording stays readable).
pub struct BagWriter {
    dir: PathBuf,
    file_name: String,
    mcap_path: PathBuf,
    writer: Option<McapWriter>,
    topics: Vec<WriterTopic>,
    schemas: HashMap<String, u16>,
    times: Option<(u64, u64)>,
    message_count: u64,
}

impl fmt::Debug for BagWriter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("BagWriter")
            .field("dir", &self.dir)
            .field("mcap_path", &self.mcap_path)
            .field("topics", &self.topics)
            .field("message_count", &self.message_count)
            .finish_non_exhaustive()
    }
}

#[derive(Serialize, Deserialize)]
struct MetadataFile {
    rosbag2_bagfile_information: Metadata,
}

#[derive(Serialize, Deserialize)]
struct Metadata {
    version: u32,
    storage_identifier: String,
    duration: Nanoseconds,
    starting_time: NanosecondsSinceEpoch,
    message_count: u64,
    topics_with_message_count: Vec<TopicWithCount>,
    compression_format: String,
    compression_mode: String,
    relative_file_paths: Vec<String>,
    files: Vec<FileInformation>,
}

#[derive(Serialize, Deserialize)]
struct Nanoseconds {
    nanoseconds: u64,
}

#[derive(Serialize, Deserialize)]
struct NanosecondsSinceEpoch {
    nanoseconds_since_epoch: u64,
}

#[derive(Serialize, Deserialize)]
struct TopicWithCount {
    topic_metadata: TopicMetadata,
    message_count: u64,
}

#[derive(Serialize, Deserialize)]
struct TopicMetadata {
    name: String,
    #[serde(rename = "type")]
    type_name: String,
    serialization_format: String,
    offered_qos_profiles: String,
}

#[derive(Serialize, Deserialize)]
struct FileInformation {
    path: String,
    starting_time: NanosecondsSinceEpoch,
    duration: Nanoseconds,
    message_count: u64,
}

impl BagWriter {
    /// Creates the bag directory `dir` (which must not exist or be empty) and its MCAP file.
    pub fn create(dir: impl AsRef<Path>) -> Result<Self, BagError> {
        let dir = dir.as_ref().to_owned();
        if dir.exists() {
            let empty =
                dir.is_dir() && fs::read_dir(&dir).map_err(io_error(&dir))?.next().is_none();
            if !empty {
                return Err(BagError::DirNotEmpty { dir });
            }
        }
        fs::create_dir_all(&dir).map_err(io_error(&dir))?;
        let stem = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| "bag".to_owned());
        let file_name = format!("{stem}_0.mcap");
        let mcap_path = dir.join(&file_name);
        let file = fs::File::create(&mcap_path).map_err(io_error(&mcap_path))?;
        let options = mcap::WriteOptions::new()
            .profile("ros2")
            .library(format!(
                "hsr_handover {} ({})",
                env!("CARGO_PKG_VERSION"),
                mcap::LIBRARY_IDENTIFIER
            ))
            .compression(None);
        let writer =
            mcap::Writer::with_options(BufWriter::new(file), options).map_err(|source| {
                BagError::Write {
                    path: mcap_path.clone(),
                    source,
                }
            })?;
        Ok(Self {
            dir,
            file_name,
            mcap_path,
            writer: Some(writer),
            topics: Vec::new(),
            schemas: HashMap::new(),
            times: None,
            message_count: 0,
        })
    }

    /// The bag directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn mcap_error(&self) -> impl FnOnce(mcap::McapError) -> BagError + '_ {
        |source| BagError::Write {
            path: self.mcap_path.clone(),
            source,
        }
    }

    fn writer_mut(&mut self) -> Result<&mut McapWriter, BagError> {
        match self.writer.as_mut() {
            Some(w) => Ok(w),
            None => Err(BagError::Write {
                path: self.mcap_path.clone(),
                source: mcap::McapError::AttemptedWriteAfterFailure,
            }),
        }
    }

    /// Adds a topic of type `T` (schema `ros2msg` with `T::definition()`, encoding `cdr`,
    /// `offered_qos_profiles` from `qos`).
    pub fn add_topic<T: RosMessage>(
        &mut self,
        name: &str,
        qos: &QosProfileDesc,
    ) -> Result<TopicId, BagError> {
        self.add_topic_raw(name, T::TYPE_NAME, &T::definition(), &qos.to_rosbag2_yaml())
    }

    /// Adds a topic with an explicit type name, definition text and `offered_qos_profiles`
    /// YAML (e.g. to copy a topic from another bag).
    pub fn add_topic_raw(
        &mut self,
        name: &str,
        type_name: &str,
        definition: &str,
        offered_qos_profiles: &str,
    ) -> Result<TopicId, BagError> {
        if self.topics.iter().any(|t| t.name == name) {
            return Err(BagError::DuplicateTopic {
                topic: name.to_owned(),
            });
        }
        let schema_id = match self.schemas.get(type_name) {
            Some(&id) => id,
            None => {
                let result =
                    self.writer_mut()?
                        .add_schema(type_name, "ros2msg", definition.as_bytes());
                let id = result.map_err(self.mcap_error())?;
                self.schemas.insert(type_name.to_owned(), id);
                id
            }
        };
        let metadata = BTreeMap::from([(
            "offered_qos_profiles".to_owned(),
            offered_qos_profiles.to_owned(),
        )]);
        let result = self
            .writer_mut()?
            .add_channel(schema_id, name, "cdr", &metadata);
        let channel_id = result.map_err(self.mcap_error())?;
        self.topics.push(WriterTopic {
            name: name.to_owned(),
            type_name: type_name.to_owned(),
            qos: offered_qos_profiles.to_owned(),
            channel_id,
            count: 0,
            sequence: 0,
        });
        Ok(TopicId(self.topics.len() - 1))
    }

    fn topic_mut(&mut self, id: TopicId) -> Result<&mut WriterTopic, BagError> {
        let count = self.topics.len();
        self.topics
            .get_mut(id.0)
            .ok_or(BagError::UnknownTopicId { id: id.0, count })
    }

    /// Writes `message` (of the topic's type) logged at `log_time_ns`.
    pub fn write<T: RosMessage>(
        &mut self,
        id: TopicId,
        log_time_ns: u64,
        message: &T,
    ) -> Result<(), BagError> {
        let topic = self.topic_mut(id)?;
        if topic.type_name != T::TYPE_NAME {
            return Err(BagError::TypeMismatch {
                topic: topic.name.clone(),
                expected: topic.type_name.clone(),
                found: T::TYPE_NAME.to_owned(),
            });
        }
        let payload = cdr_encode(message)?;
        self.write_raw(id, log_time_ns, &payload)
    }

    /// Writes a CDR payload (with its 4-byte encapsulation header) logged at `log_time_ns`
    /// (the publish time is set to the log time, as rosbag2 Humble does).
    pub fn write_raw(
        &mut self,
        id: TopicId,
        log_time_ns: u64,
        data: &[u8],
    ) -> Result<(), BagError> {
        check_cdr_header(data)?;
        let topic = self.topic_mut(id)?;
        let header = mcap::records::MessageHeader {
            channel_id: topic.channel_id,
            sequence: topic.sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        let result = self.writer_mut()?.write_to_known_channel(&header, data);
        result.map_err(self.mcap_error())?;
        let topic = self.topic_mut(id)?;
        topic.count += 1;
        topic.sequence = topic.sequence.wrapping_add(1);
        self.message_count += 1;
        self.times = Some(match self.times {
            None => (log_time_ns, log_time_ns),
            Some((a, b)) => (a.min(log_time_ns), b.max(log_time_ns)),
        });
        Ok(())
    }

    fn metadata_yaml(&self) -> Result<String, BagError> {
        let (start, end) = self.times.unwrap_or((0, 0));
        let duration = Nanoseconds {
            nanoseconds: end - start,
        };
        let meta = MetadataFile {
            rosbag2_bagfile_information: Metadata {
                version: METADATA_VERSION,
                storage_identifier: "mcap".to_owned(),
                duration: Nanoseconds {
                    nanoseconds: duration.nanoseconds,
                },
                starting_time: NanosecondsSinceEpoch {
                    nanoseconds_since_epoch: start,
                },
                message_count: self.message_count,
                topics_with_message_count: self
                    .topics
                    .iter()
                    .map(|t| TopicWithCount {
                        topic_metadata: TopicMetadata {
                            name: t.name.clone(),
                            type_name: t.type_name.clone(),
                            serialization_format: "cdr".to_owned(),
                            offered_qos_profiles: t.qos.clone(),
                        },
                        message_count: t.count,
                    })
                    .collect(),
                compression_format: String::new(),
                compression_mode: String::new(),
                relative_file_paths: vec![self.file_name.clone()],
                files: vec![FileInformation {
                    path: self.file_name.clone(),
                    starting_time: NanosecondsSinceEpoch {
                        nanoseconds_since_epoch: start,
                    },
                    duration,
                    message_count: self.message_count,
                }],
            },
        };
        serde_yaml::to_string(&meta).map_err(|e| BagError::BadMetadata {
            path: self.dir.join("metadata.yaml"),
            reason: e.to_string(),
        })
    }

    fn finish_inner(&mut self) -> Result<WrittenBag, BagError> {
        let Some(mut writer) = self.writer.take() else {
            return Err(BagError::Write {
                path: self.mcap_path.clone(),
                source: mcap::McapError::AttemptedWriteAfterFailure,
            });
        };
        writer.finish().map_err(self.mcap_error())?;
        let file = writer.into_inner().into_inner().map_err(|e| BagError::Io {
            path: self.mcap_path.clone(),
            source: e.into_error(),
        })?;
        file.sync_all().map_err(io_error(&self.mcap_path))?;
        let metadata_path = self.dir.join("metadata.yaml");
        let yaml = self.metadata_yaml()?;
        fs::write(&metadata_path, yaml).map_err(io_error(&metadata_path))?;
        Ok(WrittenBag {
            dir: self.dir.clone(),
            mcap_path: self.mcap_path.clone(),
            metadata_path,
            message_count: self.message_count,
        })
    }

    /// Closes the MCAP file (summary, footer) and writes `metadata.yaml`.
    pub fn finish(mut self) -> Result<WrittenBag, BagError> {
        self.finish_inner()
    }
}

impl Drop for BagWriter {
    fn drop(&mut self) {
        if self.writer.is_some() {
            // Best effort: errors cannot be reported from drop.
            let _ = self.finish_inner();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hsr_handover_msgs::builtin_interfaces::Time;
    use hsr_handover_msgs::control_msgs::JointTrajectoryControllerState;
    use hsr_handover_msgs::geometry_msgs::{Point, PoseStamped, Quaternion, WrenchStamped};
    use hsr_handover_msgs::hsr_handover_msgs::{ExecutionStatus, HandoverPlan, ReceiverContext};
    use hsr_handover_msgs::sensor_msgs::JointState;
    use hsr_handover_msgs::std_msgs::{self, Header};
    use hsr_handover_msgs::trajectory_msgs::JointTrajectoryPoint;
    use hsr_handover_msgs::vision_msgs::Detection2DArray;
    use hsr_handover_msgs::visualization_msgs::{Marker, MarkerArray};

    const KTH: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/bags/kth_handover_demo"
    );
    const POSTURE: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/bags/posture_detections_sample"
    );

    fn shared(path: &str) -> &str {
        assert!(
            Path::new(path).exists(),
            "test data {path} is missing: these tests need the shared data directory ../shared \
             next to the repository"
        );
        path
    }

    /// A fresh, unique directory under the system temp dir, removed on drop.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(name: &str) -> Self {
            let nanos = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_nanos())
                .unwrap_or(0);
            let dir =
                std::env::temp_dir().join(format!("hsr_bag_{name}_{}_{nanos}", std::process::id()));
            fs::create_dir_all(&dir).expect("create temp dir");
            Self(dir)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    fn joint_state(i: u32) -> JointState {
        JointState {
            header: Header::new("base_link", Time::new(100 + i as i32, i * 1000)),
            name: vec!["arm_lift_joint".into(), "arm_flex_joint".into()],
            position: vec![0.01 * f64::from(i), -0.5],
            velocity: vec![],
            effort: vec![1.0, 2.0],
        }
    }

    fn plan() -> HandoverPlan {
        HandoverPlan {
            header: Header::new("base_footprint", Time::new(7, 8)),
            context: ReceiverContext {
                header: Header::new("base_footprint", Time::new(7, 0)),
                posture: ReceiverContext::POSTURE_LYING,
                confidence: 0.75,
                receiver_position: Point::new(1.0, 0.0, 0.5),
                fragility: 1.0,
                counter_present: true,
                context: vec![0.0, 0.7, 0.0],
                context_labels: vec!["seated".into(), "lying".into(), "standing".into()],
            },
            start: Point::new(0.158, 0.078, 0.8255),
            goal: Point::new(0.7, 0.078, 0.7),
            goal_orientation: Quaternion::new(0.0, 0.0, 1.0, 0.0),
            tau: 4.0,
            num_dims: 3,
            num_basis: 2,
            weights: vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
            alpha_z: 25.0,
            beta_z: 6.25,
            alpha_x: 4.6,
            basis_overlap: 0.5,
            alpha_g: 0.0,
        }
    }

    fn marker_array() -> MarkerArray {
        MarkerArray {
            markers: vec![Marker {
                header: Header::new("base_footprint", Time::new(1, 2)),
                ns: "dmp".into(),
                id: 1,
                r#type: Marker::LINE_STRIP,
                action: Marker::ADD,
                scale: hsr_handover_msgs::geometry_msgs::Vector3::new(0.01, 0.0, 0.0),
                color: std_msgs::ColorRGBA::new(0.0, 1.0, 0.0, 1.0),
                points: vec![Point::new(0.1, 0.2, 0.3), Point::new(0.4, 0.5, 0.6)],
                text: "plan".into(),
                ..Default::default()
            }],
        }
    }

    fn jtc_state() -> JointTrajectoryControllerState {
        let p = JointTrajectoryPoint {
            positions: vec![0.1, 0.2],
            velocities: vec![0.0, 0.1],
            ..Default::default()
        };
        JointTrajectoryControllerState {
            header: Header::new("", Time::new(3, 4)),
            joint_names: vec!["arm_lift_joint".into(), "arm_flex_joint".into()],
            reference: p.clone(),
            feedback: p.clone(),
            desired: p.clone(),
            actual: p,
            ..Default::default()
        }
    }

    /// Writes a bag with several types; returns the expected per-topic counts.
    fn write_sample_bag(dir: &Path) -> Vec<(&'static str, u64)> {
        let mut w = BagWriter::create(dir).expect("create");
        let js = w
            .add_topic::<JointState>("/joint_states", &QosProfileDesc::reliable(10))
            .expect("topic");
        let pl = w
            .add_topic::<HandoverPlan>("/handover/plan", &QosProfileDesc::latched())
            .expect("topic");
        let st = w
            .add_topic::<ExecutionStatus>("/handover/status", &QosProfileDesc::default())
            .expect("topic");
        let mk = w
            .add_topic::<MarkerArray>("/handover/markers", &QosProfileDesc::best_effort(5))
            .expect("topic");
        let jtc = w
            .add_topic::<JointTrajectoryControllerState>(
                "/arm_trajectory_controller/state",
                &QosProfileDesc::best_effort(1),
            )
            .expect("topic");
        let desc = w
            .add_topic::<std_msgs::String>("/robot_description", &QosProfileDesc::latched())
            .expect("topic");
        let t0 = 1_700_000_000_000_000_000u64;
        w.write(desc, t0, &std_msgs::String::new("<robot name=\"hsrb\"/>"))
            .expect("write");
        for i in 0..20u32 {
            let t = t0 + u64::from(i) * 10_000_000;
            w.write(js, t, &joint_state(i)).expect("write");
            if i % 5 == 0 {
                let status = ExecutionStatus {
                    header: Header::new("base_footprint", Time::from_nanos(t as i64)),
                    state: ExecutionStatus::MOVING,
                    reason: String::new(),
                    plan_stamp: Time::new(7, 8),
                    target: Point::new(0.7, 0.078, 0.7),
                    hand: Point::new(0.3, 0.078, 0.8),
                    position_error: 0.01,
                    progress: f64::from(i) / 20.0,
                };
                w.write(st, t + 1, &status).expect("write");
                w.write(jtc, t + 2, &jtc_state()).expect("write");
            }
        }
        // Out of order on purpose: the reader sorts by log time.
        w.write(pl, t0 + 5, &plan()).expect("write");
        w.write(mk, t0 + 6, &marker_array()).expect("write");
        let written = w.finish().expect("finish");
        assert_eq!(written.message_count, 1 + 20 + 4 + 4 + 1 + 1);
        vec![
            ("/joint_states", 20),
            ("/handover/plan", 1),
            ("/handover/status", 4),
            ("/handover/markers", 1),
            ("/arm_trajectory_controller/state", 4),
            ("/robot_description", 1),
        ]
    }

    /// A bag with one default message of every type of `hsr_handover_msgs` (for the Python
    /// cross-check of the definitions against the ROS 2 Humble type store).
    fn write_all_types_bag(dir: &Path) -> Vec<(String, u64)> {
        use hsr_handover_msgs::{
            builtin_interfaces as bi, control_msgs as cm, geometry_msgs as gm,
            hsr_handover_msgs as hm, nav_msgs as nm, sensor_msgs as sm, trajectory_msgs as tm,
            vision_msgs as vm, visualization_msgs as vz,
        };
        let mut w = BagWriter::create(dir).expect("create");
        let mut topics = Vec::new();
        macro_rules! one {
            ($($t:ty),* $(,)?) => {$({
                let name = format!("/all/{}", <$t as RosMessage>::TYPE_NAME.replace('/', "_"));
                let id = w.add_topic::<$t>(&name, &QosProfileDesc::default()).expect("topic");
                w.write(id, 1_000 + topics.len() as u64, &<$t>::default()).expect("write");
                topics.push((name, 1));
            })*};
        }
        one!(
            bi::Time,
            bi::Duration,
            std_msgs::Header,
            std_msgs::String,
            std_msgs::ColorRGBA,
            gm::Point,
            gm::Point32,
            gm::Quaternion,
            gm::Pose,
            gm::PoseStamped,
            gm::Vector3,
            gm::Wrench,
            gm::WrenchStamped,
            gm::Twist,
            gm::Transform,
            gm::PoseWithCovariance,
            gm::TwistWithCovariance,
            sm::JointState,
            sm::CompressedImage,
            tm::JointTrajectoryPoint,
            tm::JointTrajectory,
            tm::MultiDOFJointTrajectoryPoint,
            tm::MultiDOFJointTrajectory,
            vm::Point2D,
            vm::Pose2D,
            vm::BoundingBox2D,
            vm::BoundingBox3D,
            vm::ObjectHypothesis,
            vm::ObjectHypothesisWithPose,
            vm::Detection2D,
            vm::Detection2DArray,
            vm::Detection3D,
            vm::Detection3DArray,
            cm::JointTolerance,
            cm::JointComponentTolerance,
            cm::FollowJointTrajectoryGoal,
            cm::FollowJointTrajectoryResult,
            cm::FollowJointTrajectoryFeedback,
            cm::JointTrajectoryControllerState,
            vz::UVCoordinate,
            vz::MeshFile,
            vz::Marker,
            vz::MarkerArray,
            nm::Odometry,
            hm::ReceiverContext,
            hm::HandoverPlan,
            hm::ExecutionStatus,
        );
        w.finish().expect("finish");
        topics
    }

    #[test]
    fn cdr_header_checks() {
        let p = cdr_encode(&Time::new(1, 2)).expect("encode");
        assert_eq!(p, [0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0]);
        assert_eq!(cdr_decode::<Time>(&p).expect("decode"), Time::new(1, 2));
        // Big endian.
        let be = [0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 2];
        assert_eq!(cdr_decode::<Time>(&be).expect("decode"), Time::new(1, 2));
        // XCDR2 and garbage headers are refused with the header in the message.
        let e = cdr_decode::<Time>(&[0, 7, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0]).unwrap_err();
        assert!(matches!(e, CdrError::BadHeader { .. }));
        assert!(e.to_string().contains("00 07 00 00"), "{e}");
        assert!(matches!(
            cdr_decode::<Time>(&[0, 1]).unwrap_err(),
            CdrError::TooShort { len: 2 }
        ));
        assert!(matches!(
            cdr_decode::<Time>(&[0, 1, 0, 0, 1, 0]).unwrap_err(),
            CdrError::Malformed(_)
        ));
        // Padding is fine, more is not.
        let mut padded = p.clone();
        padded.extend_from_slice(&[0, 0]);
        assert!(cdr_decode::<Time>(&padded).is_ok());
        padded.extend_from_slice(&[0, 0, 0, 0]);
        assert!(matches!(
            cdr_decode::<Time>(&padded).unwrap_err(),
            CdrError::TrailingBytes { extra: 6 }
        ));
    }

    #[test]
    fn qos_yaml() {
        let yaml = QosProfileDesc::latched().to_rosbag2_yaml();
        assert!(yaml.starts_with("- history: 1\n  depth: 1\n  reliability: 1\n  durability: 1\n"));
        assert!(yaml.contains("  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n"));
        assert!(yaml.ends_with("avoid_ros_namespace_conventions: false"));
        let v: serde_yaml::Value = serde_yaml::from_str(&yaml).expect("valid YAML");
        assert_eq!(
            v[0]["liveliness_lease_duration"]["nsec"].as_u64(),
            Some(4294967295)
        );
        assert_eq!(v[0]["liveliness"].as_u64(), Some(1));
        for q in [
            QosProfileDesc::latched(),
            QosProfileDesc::best_effort(5),
            QosProfileDesc::reliable(10),
            QosProfileDesc::best_effort(0),
        ] {
            assert_eq!(
                QosProfileDesc::from_rosbag2_yaml(&q.to_rosbag2_yaml()).expect("parse"),
                vec![q]
            );
        }
        assert!(QosProfileDesc::best_effort(0)
            .to_rosbag2_yaml()
            .starts_with("- history: 3\n  depth: 0\n  reliability: 2\n  durability: 2"));
        assert_eq!(
            QosProfileDesc::from_rosbag2_yaml("").expect("empty"),
            vec![]
        );
        assert!(QosProfileDesc::from_rosbag2_yaml("a: b").is_err());
    }

    #[test]
    fn write_then_read_back_identical() {
        let tmp = TempDir::new("roundtrip");
        let dir = tmp.0.join("sample_bag");
        let expected = write_sample_bag(&dir);
        let mcap_file = dir.join("sample_bag_0.mcap");
        assert!(mcap_file.is_file());

        for path in [dir.clone(), mcap_file] {
            let r = BagReader::open(&path).expect("open");
            assert_eq!(r.message_count(), 31);
            let topics = r.topics();
            let counts: Vec<(&str, u64)> = topics
                .iter()
                .map(|t| (t.name.as_str(), t.message_count))
                .collect();
            assert_eq!(counts, expected);
            assert_eq!(topics[0].type_name, "sensor_msgs/msg/JointState");
            assert_eq!(topics[0].serialization_format, "cdr");
            assert_eq!(
                topics[1].offered_qos_profiles,
                QosProfileDesc::latched().to_rosbag2_yaml()
            );
            let t0 = 1_700_000_000_000_000_000u64;
            assert_eq!(r.start_time_ns(), t0);
            assert_eq!(r.end_time_ns(), t0 + 190_000_000);
            assert_eq!(r.duration(), std::time::Duration::from_millis(190));

            let js = r.read_topic::<JointState>("/joint_states").expect("read");
            let want: Vec<(u64, JointState)> = (0..20)
                .map(|i| (t0 + u64::from(i) * 10_000_000, joint_state(i)))
                .collect();
            assert_eq!(js, want);
            assert_eq!(
                r.read_topic::<HandoverPlan>("/handover/plan")
                    .expect("read"),
                vec![(t0 + 5, plan())]
            );
            assert_eq!(
                r.read_topic::<MarkerArray>("/handover/markers")
                    .expect("read"),
                vec![(t0 + 6, marker_array())]
            );
            let jtc = r
                .read_topic::<JointTrajectoryControllerState>("/arm_trajectory_controller/state")
                .expect("read");
            assert_eq!(jtc.len(), 4);
            assert!(jtc.iter().all(|(_, s)| *s == jtc_state()));
            let st = r
                .read_topic::<ExecutionStatus>("/handover/status")
                .expect("read");
            assert_eq!(st.len(), 4);
            assert_eq!(st[3].1.progress, 0.75);

            // All messages, in log-time order, with payloads that decode.
            let all: Vec<RawMessage> = r.messages().collect::<Result<_, _>>().expect("read");
            assert_eq!(all.len(), 31);
            assert!(all.windows(2).all(|w| w[0].log_time_ns <= w[1].log_time_ns));
            let first: Vec<&str> = all[..6].iter().map(|m| m.topic.as_str()).collect();
            assert_eq!(
                first,
                [
                    "/robot_description",
                    "/joint_states",
                    "/handover/status",
                    "/arm_trajectory_controller/state",
                    "/handover/plan",
                    "/handover/markers"
                ]
            );
            assert!(all.iter().all(|m| m.data.starts_with(&CDR_LE_HEADER)));
            assert!(all.iter().all(|m| m.publish_time_ns == m.log_time_ns));
            let desc: std_msgs::String = all[0].decode().expect("decode");
            assert_eq!(desc.data, "<robot name=\"hsrb\"/>");
        }
    }

    #[test]
    fn metadata_yaml_is_valid_with_right_counts() {
        let tmp = TempDir::new("metadata");
        let dir = tmp.0.join("meta_bag");
        let expected = write_sample_bag(&dir);
        let text = fs::read_to_string(dir.join("metadata.yaml")).expect("metadata.yaml");
        let v: serde_yaml::Value = serde_yaml::from_str(&text).expect("valid YAML");
        let info = &v["rosbag2_bagfile_information"];
        assert_eq!(info["version"].as_u64(), Some(5));
        assert_eq!(info["storage_identifier"].as_str(), Some("mcap"));
        assert_eq!(info["message_count"].as_u64(), Some(31));
        assert_eq!(info["duration"]["nanoseconds"].as_u64(), Some(190_000_000));
        assert_eq!(
            info["starting_time"]["nanoseconds_since_epoch"].as_u64(),
            Some(1_700_000_000_000_000_000)
        );
        assert_eq!(
            info["relative_file_paths"][0].as_str(),
            Some("meta_bag_0.mcap")
        );
        assert_eq!(info["files"][0]["path"].as_str(), Some("meta_bag_0.mcap"));
        assert_eq!(info["files"][0]["message_count"].as_u64(), Some(31));
        let topics = info["topics_with_message_count"]
            .as_sequence()
            .expect("topic list");
        assert_eq!(topics.len(), expected.len());
        for (t, (name, count)) in topics.iter().zip(&expected) {
            assert_eq!(t["topic_metadata"]["name"].as_str(), Some(*name));
            assert_eq!(t["message_count"].as_u64(), Some(*count));
            assert_eq!(
                t["topic_metadata"]["serialization_format"].as_str(),
                Some("cdr")
            );
            let qos = t["topic_metadata"]["offered_qos_profiles"]
                .as_str()
                .expect("qos string");
            assert_eq!(
                QosProfileDesc::from_rosbag2_yaml(qos).expect("qos").len(),
                1
            );
        }
        assert_eq!(
            topics[1]["topic_metadata"]["type"].as_str(),
            Some("hsr_handover_msgs/msg/HandoverPlan")
        );
        // The schema written is the full definition text.
        let data = fs::read(dir.join("meta_bag_0.mcap")).expect("mcap");
        let summary = mcap::Summary::read(&data)
            .expect("summary")
            .expect("present");
        let schema = summary
            .schemas
            .values()
            .find(|s| s.name == "hsr_handover_msgs/msg/HandoverPlan")
            .expect("schema");
        assert_eq!(schema.encoding, "ros2msg");
        assert_eq!(schema.data.as_ref(), HandoverPlan::definition().as_bytes());
        let header = mcap::read::LinearReader::new(&data)
            .expect("reader")
            .next()
            .expect("a record")
            .expect("valid");
        match header {
            mcap::records::Record::Header(h) => {
                assert_eq!(h.profile, "ros2");
                assert!(h.library.starts_with("hsr_handover"));
            }
            other => panic!("first record is {other:?}"),
        }
    }

    #[test]
    fn writer_errors() {
        let tmp = TempDir::new("writer_errors");
        fs::write(tmp.0.join("x"), b"x").expect("write");
        assert!(matches!(
            BagWriter::create(&tmp.0).unwrap_err(),
            BagError::DirNotEmpty { .. }
        ));
        let mut w = BagWriter::create(tmp.0.join("b")).expect("create");
        let id = w
            .add_topic::<JointState>("/j", &QosProfileDesc::default())
            .expect("topic");
        assert!(matches!(
            w.add_topic::<JointState>("/j", &QosProfileDesc::default())
                .unwrap_err(),
            BagError::DuplicateTopic { .. }
        ));
        let e = w.write(id, 1, &Time::new(1, 2)).unwrap_err();
        assert!(matches!(e, BagError::TypeMismatch { .. }), "{e}");
        assert!(matches!(
            w.write_raw(id, 1, &[1, 2, 3, 4, 5]).unwrap_err(),
            BagError::Cdr(CdrError::BadHeader { .. })
        ));
        assert!(matches!(
            w.write_raw(TopicId(9), 1, &CDR_LE_HEADER).unwrap_err(),
            BagError::UnknownTopicId { id: 9, count: 1 }
        ));
        // Dropping without finish() still leaves a readable bag.
        w.write(id, 5, &joint_state(1)).expect("write");
        drop(w);
        let r = BagReader::open(tmp.0.join("b")).expect("open");
        assert_eq!(r.message_count(), 1);
    }

    #[test]
    fn real_bags_topics_and_counts() {
        let r = BagReader::open(shared(KTH)).expect("open kth bag");
        assert_eq!(r.message_count(), 24030);
        let topics = r.topics();
        assert_eq!(topics.len(), 30);
        let baton = r.topic("/mocap/baton").expect("baton");
        assert_eq!(baton.message_count, 801);
        assert_eq!(baton.type_name, "geometry_msgs/msg/PoseStamped");
        assert_eq!(
            r.topic("/wrench/interaction").expect("wrench").type_name,
            "geometry_msgs/msg/WrenchStamped"
        );
        assert_eq!(
            topics
                .iter()
                .filter(|t| t.name.starts_with("/mocap/giver/"))
                .count(),
            13
        );
        assert_eq!(r.start_time_ns(), 1_700_000_000_000_000_000);
        assert_eq!(r.duration().as_nanos(), 6_666_666_746);
        let baton = r.read_topic::<PoseStamped>("/mocap/baton").expect("read");
        assert_eq!(baton.len(), 801);
        assert!(baton.windows(2).all(|w| w[0].0 < w[1].0));
        assert!(baton
            .iter()
            .all(|(_, p)| (p.pose.orientation.norm() - 1.0).abs() < 1e-3));
        assert_eq!(
            r.read_topic::<WrenchStamped>("/wrench/taker")
                .expect("read")
                .len(),
            801
        );

        let r = BagReader::open(shared(POSTURE)).expect("open posture bag");
        let counts: Vec<(String, String, u64)> = r
            .topics()
            .into_iter()
            .map(|t| (t.name, t.type_name, t.message_count))
            .collect();
        assert_eq!(
            counts,
            [
                (
                    "/person_detections".to_owned(),
                    "vision_msgs/msg/Detection2DArray".to_owned(),
                    600
                ),
                (
                    "/person_detections_3d".to_owned(),
                    "vision_msgs/msg/Detection3DArray".to_owned(),
                    600
                )
            ]
        );
        let d = r
            .read_topic::<Detection2DArray>("/person_detections")
            .expect("read");
        assert_eq!(d.len(), 600);
    }

    #[test]
    fn unknown_topic_and_type_mismatch() {
        let r = BagReader::open(shared(POSTURE)).expect("open");
        let e = r.read_topic::<PoseStamped>("/nope").unwrap_err();
        let text = e.to_string();
        assert!(matches!(e, BagError::UnknownTopic { .. }));
        assert!(
            text.contains("/nope")
                && text.contains("/person_detections")
                && text.contains("/person_detections_3d"),
            "{text}"
        );
        let e = r
            .read_topic::<PoseStamped>("/person_detections")
            .unwrap_err();
        assert!(
            matches!(&e, BagError::TypeMismatch { found, .. } if found == "vision_msgs/msg/Detection2DArray"),
            "{e}"
        );
        assert!(r.topic_messages("/nope").is_err());
    }

    #[test]
    fn truncated_and_damaged_files_give_errors() {
        let data = fs::read(Path::new(shared(KTH)).join("kth_handover_demo.mcap")).expect("read");
        let tmp = TempDir::new("truncated");
        for (i, len) in [
            0usize,
            5,
            8,
            100,
            data.len() / 2,
            data.len() - 30,
            data.len() - 1,
        ]
        .into_iter()
        .enumerate()
        {
            let path = tmp.0.join(format!("cut{i}.mcap"));
            fs::write(&path, &data[..len]).expect("write");
            let e = BagReader::open(&path).unwrap_err();
            assert!(
                matches!(e, BagError::Corrupt { .. } | BagError::NotMcap { .. }),
                "{len} bytes: {e}"
            );
        }
        // A truncated file in a bag directory.
        let dir = tmp.0.join("bag");
        fs::create_dir(&dir).expect("mkdir");
        fs::copy(
            Path::new(KTH).join("metadata.yaml"),
            dir.join("metadata.yaml"),
        )
        .expect("copy");
        fs::write(dir.join("kth_handover_demo.mcap"), &data[..data.len() / 3]).expect("write");
        let e = BagReader::open(&dir).unwrap_err();
        assert!(matches!(e, BagError::Corrupt { .. }), "{e}");
        assert!(e.to_string().contains("corrupt or truncated"), "{e}");
        // Damage inside the data section (summary intact): errors, never a panic.
        let mut damaged = data.clone();
        for i in (200..data.len() / 2).step_by(997) {
            damaged[i] ^= 0x5a;
        }
        let path = tmp.0.join("damaged.mcap");
        fs::write(&path, &damaged).expect("write");
        if let Ok(r) = BagReader::open(&path) {
            let results: Vec<_> = r.messages().collect();
            assert!(results.iter().any(Result::is_err), "damage went unnoticed");
            let _ = r.read_topic::<PoseStamped>("/mocap/baton");
        }
        // Not an MCAP file at all / missing.
        let path = tmp.0.join("text.mcap");
        fs::write(&path, b"SQLite format 3\0 and then some").expect("write");
        let e = BagReader::open(&path).unwrap_err();
        assert!(e.to_string().contains("SQLite"), "{e}");
        assert!(matches!(
            BagReader::open(tmp.0.join("absent")).unwrap_err(),
            BagError::NotFound { .. }
        ));
        let empty = tmp.0.join("empty_dir");
        fs::create_dir(&empty).expect("mkdir");
        assert!(matches!(
            BagReader::open(&empty).unwrap_err(),
            BagError::NoMcapFile { .. }
        ));
    }

    #[test]
    fn metadata_problems() {
        let tmp = TempDir::new("metadata_problems");
        let sqlite = tmp.0.join("sq");
        fs::create_dir(&sqlite).expect("mkdir");
        fs::write(
            sqlite.join("metadata.yaml"),
            "rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n  relative_file_paths: [sq_0.db3]\n",
        )
        .expect("write");
        assert!(matches!(
            BagReader::open(&sqlite).unwrap_err(),
            BagError::UnsupportedStorage { .. }
        ));
        let missing = tmp.0.join("missing");
        fs::create_dir(&missing).expect("mkdir");
        fs::write(
            missing.join("metadata.yaml"),
            "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  relative_file_paths: [gone.mcap]\n",
        )
        .expect("write");
        let e = BagReader::open(&missing).unwrap_err();
        assert!(matches!(e, BagError::MissingFile { .. }), "{e}");
        fs::write(missing.join("metadata.yaml"), ": : :").expect("write");
        assert!(matches!(
            BagReader::open(&missing).unwrap_err(),
            BagError::BadMetadata { .. }
        ));
    }

    #[test]
    fn info_display() {
        let i = info(shared(KTH)).expect("info");
        assert_eq!(i.files, ["kth_handover_demo.mcap"]);
        assert_eq!(i.message_count, 24030);
        let text = i.to_string();
        assert!(
            text.contains("Files:             kth_handover_demo.mcap\n"),
            "{text}"
        );
        assert!(text.contains("Bag size:          3.0 MiB\n"), "{text}");
        assert!(text.contains("Storage id:        mcap\n"), "{text}");
        assert!(text.contains("Duration:          6.667s\n"), "{text}");
        assert!(
            text.contains("Start:             Nov 14 2023 22:13:20.000 (1700000000.000000000)"),
            "{text}"
        );
        assert!(text.contains("Messages:          24030\n"), "{text}");
        assert!(text.contains("Topic information: Topic: "), "{text}");
        assert!(
            text.contains(
                "| Type: geometry_msgs/msg/PoseStamped   | Count: 801 | Serialization Format: cdr"
            ),
            "{text}"
        );
        assert_eq!(text.lines().filter(|l| l.contains("Topic: ")).count(), 30);
        assert_eq!(format_size(512), "512 B");
        assert_eq!(format_time(0), "Jan  1 1970 00:00:00.000 (0.000000000)");
        assert_eq!(
            format_time(951_782_400_123_000_000),
            "Feb 29 2000 00:00:00.123 (951782400.123000000)"
        );
    }

    #[test]
    fn python_rosbags_reads_our_bag() {
        let import = std::process::Command::new("python3")
            .args(["-c", "import rosbags"])
            .output();
        match import {
            Ok(out) if out.status.success() => {}
            Ok(out) => panic!(
                "Python `rosbags` is not importable ({}): run scripts/test.sh to \
                 install the test dependencies",
                String::from_utf8_lossy(&out.stderr).trim()
            ),
            Err(e) => panic!(
                "python3 cannot be run ({e}): run scripts/test.sh to install the test \
                 dependencies"
            ),
        }
        let tmp = TempDir::new("python");
        let sample_dir = tmp.0.join("py_bag");
        let sample: Vec<(String, u64)> = write_sample_bag(&sample_dir)
            .into_iter()
            .map(|(t, n)| (t.to_owned(), n))
            .collect();
        let all_dir = tmp.0.join("all_types");
        let all = write_all_types_bag(&all_dir);
        assert_eq!(all.len(), 47);
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python/check_bag.py");
        for (dir, expected) in [(&sample_dir, &sample), (&all_dir, &all)] {
            let mut cmd = std::process::Command::new("python3");
            cmd.arg(script).arg(dir);
            for (topic, count) in expected {
                cmd.arg("--expect").arg(format!("{topic}={count}"));
            }
            let out = cmd.output().expect("run check_bag.py");
            let stdout = String::from_utf8_lossy(&out.stdout);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(
                out.status.success(),
                "check_bag.py failed on {}:\n{stdout}\n{stderr}",
                dir.display()
            );
            for (topic, count) in expected {
                assert!(
                    stdout.lines().any(|l| l.starts_with(&format!("{topic} "))
                        && l.ends_with(&format!(" {count}"))),
                    "{topic}: {stdout}"
                );
            }
            assert!(stdout.contains("decoded by rosbags"), "{stdout}");
        }
    }
}
