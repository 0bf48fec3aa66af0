//! Writing a bag directory that `ros2 bag` and `rosbags` read.

use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::fs;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use hsr_handover_msgs::RosMessage;

use super::*;
use super::{cdr::*, metadata::*, qos::*, reader::*};

/// A topic of a [`BagWriter`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TopicId(pub(super) usize);

#[derive(Debug)]
pub(super) struct WriterTopic {
    pub(super) name: String,
    pub(super) type_name: String,
    pub(super) qos: String,
    pub(super) channel_id: u16,
    pub(super) count: u64,
    pub(super) sequence: u32,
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

pub(super) type McapWriter = mcap::Writer<BufWriter<fs::File>>;

/// Writes a rosbag2 bag directory: `<dir>/<dir name>_0.mcap` and `metadata.yaml`.
///
/// Call [`finish`](Self::finish) to close it and see errors; a writer dropped without it
/// still finishes the bag as well as it can (so that an interrupted recording stays readable).
pub struct BagWriter {
    pub(super) dir: PathBuf,
    pub(super) file_name: String,
    pub(super) mcap_path: PathBuf,
    pub(super) writer: Option<McapWriter>,
    pub(super) topics: Vec<WriterTopic>,
    pub(super) schemas: HashMap<String, u16>,
    pub(super) times: Option<(u64, u64)>,
    pub(super) message_count: u64,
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
                            offered_qos_profiles: OfferedQos::Text(t.qos.clone()),
                        },
                        message_count: t.count,
                    })
                    .collect(),
                compression_format: String::new(),
                compression_mode: String::new(),
                relative_file_paths: Some(vec![self.file_name.clone()]),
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
