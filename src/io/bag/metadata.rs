//! `metadata.yaml` (rosbag2 bagfile information): one typed layout, written by the
//! [`BagWriter`](super::BagWriter) and read by the [`BagReader`](super::BagReader).
//!
//! Reading is lenient where rosbag2 versions differ: fields a version does not write default
//! to empty, fields it adds (`ros_distro`, `custom_data`, …) are ignored, and
//! `offered_qos_profiles` may be the YAML string Humble writes or the list newer versions
//! write.

use serde::{Deserialize, Serialize};

#[derive(Serialize, Deserialize)]
pub(super) struct MetadataFile {
    pub(super) rosbag2_bagfile_information: Metadata,
}

#[derive(Serialize, Deserialize, Default)]
#[serde(default)]
pub(super) struct Metadata {
    pub(super) version: u32,
    pub(super) storage_identifier: String,
    pub(super) duration: Nanoseconds,
    pub(super) starting_time: NanosecondsSinceEpoch,
    pub(super) message_count: u64,
    pub(super) topics_with_message_count: Vec<TopicWithCount>,
    pub(super) compression_format: String,
    pub(super) compression_mode: String,
    /// Required when reading (the bag's files).
    #[serde(default = "no_paths")]
    pub(super) relative_file_paths: Option<Vec<String>>,
    pub(super) files: Vec<FileInformation>,
}

fn no_paths() -> Option<Vec<String>> {
    None
}

#[derive(Serialize, Deserialize, Default)]
#[serde(default)]
pub(super) struct Nanoseconds {
    pub(super) nanoseconds: u64,
}

#[derive(Serialize, Deserialize, Default)]
#[serde(default)]
pub(super) struct NanosecondsSinceEpoch {
    pub(super) nanoseconds_since_epoch: u64,
}

#[derive(Serialize, Deserialize, Default)]
#[serde(default)]
pub(super) struct TopicWithCount {
    pub(super) topic_metadata: TopicMetadata,
    pub(super) message_count: u64,
}

#[derive(Serialize, Deserialize, Default)]
#[serde(default)]
pub(super) struct TopicMetadata {
    pub(super) name: String,
    #[serde(rename = "type")]
    pub(super) type_name: String,
    pub(super) serialization_format: String,
    pub(super) offered_qos_profiles: OfferedQos,
}

/// `offered_qos_profiles`: the YAML text (rosbag2 up to Iron, what the writer writes) or
/// the structured list of later versions, kept as its YAML text.
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
pub(super) enum OfferedQos {
    Text(String),
    Structured(serde_yaml::Value),
}

impl Default for OfferedQos {
    fn default() -> Self {
        OfferedQos::Text(String::new())
    }
}

impl OfferedQos {
    /// The profiles as rosbag2's YAML text.
    pub(super) fn text(&self) -> String {
        match self {
            OfferedQos::Text(s) => s.clone(),
            OfferedQos::Structured(serde_yaml::Value::Null) => String::new(),
            OfferedQos::Structured(v) => serde_yaml::to_string(v).unwrap_or_default(),
        }
    }
}

#[derive(Serialize, Deserialize, Default)]
#[serde(default)]
pub(super) struct FileInformation {
    pub(super) path: String,
    pub(super) starting_time: NanosecondsSinceEpoch,
    pub(super) duration: Nanoseconds,
    pub(super) message_count: u64,
}
