//! Reading a bag directory or a single `.mcap` file.

use std::collections::{BTreeMap, HashMap};
use std::fs;
use std::path::{Path, PathBuf};

use hsr_handover_msgs::RosMessage;
use serde::de::DeserializeOwned;

use super::cdr::*;
use super::metadata::MetadataFile;
use super::*;

/// The MCAP magic at the start (and end) of every MCAP file.
pub(super) const MCAP_MAGIC: &[u8] = mcap::MAGIC;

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
    pub(super) messages: std::vec::IntoIter<RawMessage>,
    pub(super) error: Option<BagError>,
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
pub(super) struct McapFile {
    pub(super) path: PathBuf,
    pub(super) data: Vec<u8>,
    /// Set if the file was cut short (it is read up to its last complete record): bytes
    /// read of the file's.
    pub(super) cut: Option<(usize, usize)>,
}

/// A file of a bag that was cut short (a recording that did not finish): read up to its
/// last complete record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Truncated {
    pub path: PathBuf,
    /// Bytes read (the complete records) and the file's size.
    pub read_bytes: usize,
    pub file_bytes: usize,
}

impl std::fmt::Display for Truncated {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} was cut short (a recording that did not finish): read up to its last complete message, {} of {} bytes ({:.1} %); what came after is lost",
            self.path.display(),
            self.read_bytes,
            self.file_bytes,
            100.0 * self.read_bytes as f64 / self.file_bytes.max(1) as f64
        )
    }
}

/// What `metadata.yaml` says about the topics, used when the MCAP lacks schemas.
#[derive(Debug, Default)]
pub(super) struct MetadataTopics {
    pub(super) types: HashMap<String, (String, String)>,
}

/// Reads a rosbag2 MCAP bag (a directory with `metadata.yaml`, or one `.mcap` file).
///
/// The files are read into memory; summary data (topics, counts, times) come from the MCAP
/// summary section, or from a scan of the file if it has none. [`messages`](Self::messages)
/// and [`read_topic`](Self::read_topic) read the requested messages (checking chunk CRCs) and
/// sort them by log time in memory, so a bag should fit in memory about twice.
#[derive(Debug)]
pub struct BagReader {
    pub(super) path: PathBuf,
    pub(super) files: Vec<McapFile>,
    pub(super) topics: Vec<TopicInfo>,
    pub(super) start_time_ns: u64,
    pub(super) end_time_ns: u64,
    pub(super) message_count: u64,
}

pub(super) fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> BagError + '_ {
    move |source| BagError::Io {
        path: path.to_owned(),
        source,
    }
}

pub(super) fn read_metadata(
    dir: &Path,
) -> Result<Option<(Vec<PathBuf>, MetadataTopics)>, BagError> {
    let meta_path = dir.join("metadata.yaml");
    if !meta_path.is_file() {
        return Ok(None);
    }
    let text = fs::read_to_string(&meta_path).map_err(io_error(&meta_path))?;
    let bad = |reason: String| BagError::BadMetadata {
        path: meta_path.clone(),
        reason,
    };
    let meta: MetadataFile = serde_yaml::from_str(&text).map_err(|e| {
        bad(if text.contains("rosbag2_bagfile_information") {
            e.to_string()
        } else {
            "no rosbag2_bagfile_information".into()
        })
    })?;
    let info = meta.rosbag2_bagfile_information;
    if !info.storage_identifier.is_empty() && info.storage_identifier != "mcap" {
        return Err(BagError::UnsupportedStorage {
            path: dir.to_owned(),
            storage: info.storage_identifier,
        });
    }
    let rel = info
        .relative_file_paths
        .ok_or_else(|| bad("no relative_file_paths list".into()))?;
    let mut files = Vec::new();
    for name in rel {
        // Old rosbag2 versions wrote the paths with the bag directory's name in front.
        let direct = dir.join(&name);
        let path = match dir.parent() {
            Some(parent) if !direct.exists() && parent.join(&name).is_file() => parent.join(&name),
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
    for t in info.topics_with_message_count {
        let m = t.topic_metadata;
        topics
            .types
            .insert(m.name, (m.type_name, m.offered_qos_profiles.text()));
    }
    Ok(Some((files, topics)))
}

pub(super) fn load_mcap(path: &Path) -> Result<McapFile, BagError> {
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
    super::mcap_records::check(&data).map_err(|source| BagError::BadRecord {
        path: path.to_owned(),
        source,
    })?;
    let (data, cut) = match super::mcap_records::recover(&data) {
        Some(r) => (r.data, Some((r.read_bytes, data.len()))),
        None => (data, None),
    };
    Ok(McapFile {
        path: path.to_owned(),
        data,
        cut,
    })
}

/// Per-channel facts of one file.
pub(super) struct ChannelFacts {
    pub(super) topic: String,
    pub(super) type_name: String,
    pub(super) qos: String,
    pub(super) encoding: String,
}

pub(super) fn channel_facts(channel: &mcap::Channel<'_>, meta: &MetadataTopics) -> ChannelFacts {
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
    /// file, and reads its summary. A file cut short is read up to its last complete record
    /// ([`BagReader::truncated`] says so); a damaged one is a [`BagError::Corrupt`].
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

    /// Total size of the MCAP files (bytes; of a file cut short, the part read).
    pub fn size_bytes(&self) -> u64 {
        self.files
            .iter()
            .map(|f| f.cut.map_or(f.data.len(), |(read, _)| read) as u64)
            .sum()
    }

    /// The files that were cut short and how much of them was read: a bag whose recording
    /// did not finish is read up to its last complete record (the caller should say so).
    pub fn truncated(&self) -> Vec<Truncated> {
        self.files
            .iter()
            .filter_map(|f| {
                f.cut.map(|(read_bytes, file_bytes)| Truncated {
                    path: f.path.clone(),
                    read_bytes,
                    file_bytes,
                })
            })
            .collect()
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
