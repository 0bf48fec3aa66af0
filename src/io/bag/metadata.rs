//! `metadata.yaml` (rosbag2 bagfile information).

use serde::{Deserialize, Serialize};

#[derive(Serialize, Deserialize)]
pub(super) struct MetadataFile {
    pub(super) rosbag2_bagfile_information: Metadata,
}

#[derive(Serialize, Deserialize)]
pub(super) struct Metadata {
    pub(super) version: u32,
    pub(super) storage_identifier: String,
    pub(super) duration: Nanoseconds,
    pub(super) starting_time: NanosecondsSinceEpoch,
    pub(super) message_count: u64,
    pub(super) topics_with_message_count: Vec<TopicWithCount>,
    pub(super) compression_format: String,
    pub(super) compression_mode: String,
    pub(super) relative_file_paths: Vec<String>,
    pub(super) files: Vec<FileInformation>,
}

#[derive(Serialize, Deserialize)]
pub(super) struct Nanoseconds {
    pub(super) nanoseconds: u64,
}

#[derive(Serialize, Deserialize)]
pub(super) struct NanosecondsSinceEpoch {
    pub(super) nanoseconds_since_epoch: u64,
}

#[derive(Serialize, Deserialize)]
pub(super) struct TopicWithCount {
    pub(super) topic_metadata: TopicMetadata,
    pub(super) message_count: u64,
}

#[derive(Serialize, Deserialize)]
pub(super) struct TopicMetadata {
    pub(super) name: String,
    #[serde(rename = "type")]
    pub(super) type_name: String,
    pub(super) serialization_format: String,
    pub(super) offered_qos_profiles: String,
}

#[derive(Serialize, Deserialize)]
pub(super) struct FileInformation {
    pub(super) path: String,
    pub(super) starting_time: NanosecondsSinceEpoch,
    pub(super) duration: Nanoseconds,
    pub(super) message_count: u64,
}
