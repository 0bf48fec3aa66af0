use std::fs;
use std::path::{Path, PathBuf};

use super::*;
use super::{cdr::*, info::*, qos::*, reader::*, writer::*};
use hsr_handover_msgs::builtin_interfaces::Time;
use hsr_handover_msgs::control_msgs::JointTrajectoryControllerState;
use hsr_handover_msgs::geometry_msgs::{Point, PoseStamped, Quaternion, WrenchStamped};
use hsr_handover_msgs::hsr_handover_msgs::{ExecutionStatus, HandoverPlan, ReceiverContext};
use hsr_handover_msgs::sensor_msgs::JointState;
use hsr_handover_msgs::std_msgs::{self, Header};
use hsr_handover_msgs::trajectory_msgs::JointTrajectoryPoint;
use hsr_handover_msgs::vision_msgs::Detection2DArray;
use hsr_handover_msgs::visualization_msgs::{Marker, MarkerArray};
use hsr_handover_msgs::RosMessage;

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
        task_id: "3f2a".into(),
        policy_version: "5e1d2c3b4a09".into(),
        omega_labels: vec!["goal_x".into(), "tau".into()],
        omega: vec![0.7, 4.0],
        exploration: vec![0.01, 0.0],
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
        builtin_interfaces as bi, control_msgs as cm, geometry_msgs as gm, hsr_handover_msgs as hm,
        nav_msgs as nm, sensor_msgs as sm, trajectory_msgs as tm, vision_msgs as vm,
        visualization_msgs as vz,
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

/// Found by nodes/tests/fuzz_decoders.rs: one corrupt length byte in a channel record made the
/// MCAP library reserve 1.9 GB for a 170 kB bag. Such a bag is now refused, with where.
#[test]
fn a_length_field_claiming_too_much_is_refused_before_parsing() {
    let data = fs::read(Path::new(shared(KTH)).join("kth_handover_demo.mcap")).expect("read");
    // the first channel record (opcode 0x04) after the magic; its topic length after the
    // channel and schema ids
    let mut at = MCAP_MAGIC.len();
    while data[at] != 0x04 {
        let len = u64::from_le_bytes(data[at + 1..at + 9].try_into().unwrap()) as usize;
        at += 9 + len;
    }
    let mut bad = data.clone();
    bad[at + 13..at + 17].copy_from_slice(&0x7000_0000u32.to_le_bytes());
    let tmp = TempDir::new("bad_record");
    let path = tmp.0.join("bad.mcap");
    fs::write(&path, &bad).expect("write");
    let e = BagReader::open(&path).unwrap_err();
    assert!(matches!(e, BagError::BadRecord { .. }), "{e}");
    assert!(
        e.to_string().contains("the topic claims 1879048192 bytes"),
        "{e}"
    );
}

/// A recording cut short (the robot lost power, the disk filled) is read up to its last
/// complete record, and says so; what it yields is what the whole file has before the cut.
#[test]
fn a_file_cut_short_is_read_up_to_its_last_complete_record() {
    let data = fs::read(Path::new(shared(KTH)).join("kth_handover_demo.mcap")).expect("read");
    let tmp = TempDir::new("truncated");
    let whole_path = tmp.0.join("whole.mcap");
    fs::write(&whole_path, &data).expect("write");
    let whole = BagReader::open(&whole_path).expect("opens");
    assert!(whole.truncated().is_empty());
    let all: Vec<RawMessage> = whole.messages().map(|m| m.unwrap()).collect();
    for (i, len) in [0usize, 5].into_iter().enumerate() {
        let path = tmp.0.join(format!("tiny{i}.mcap"));
        fs::write(&path, &data[..len]).expect("write");
        let e = BagReader::open(&path).unwrap_err();
        assert!(matches!(e, BagError::NotMcap { .. }), "{len} bytes: {e}");
    }
    for (i, len) in [8usize, 100, data.len() / 2, data.len() - 30, data.len() - 1]
        .into_iter()
        .enumerate()
    {
        let path = tmp.0.join(format!("cut{i}.mcap"));
        fs::write(&path, &data[..len]).expect("write");
        let r = BagReader::open(&path).unwrap_or_else(|e| panic!("{len} bytes: {e}"));
        let t = r.truncated();
        assert_eq!(t.len(), 1, "{len} bytes: says it was cut");
        assert!(t[0].read_bytes <= len && t[0].file_bytes == len);
        assert!(t[0].to_string().contains("cut short"), "{}", t[0]);
        let got: Vec<RawMessage> = r
            .messages()
            .map(|m| m.unwrap_or_else(|e| panic!("{len} bytes: {e}")))
            .collect();
        assert_eq!(r.message_count(), got.len() as u64, "{len} bytes");
        // what it yields, the whole file has: the same messages
        for m in &got {
            assert!(
                all.contains(m),
                "{len} bytes: a message the whole file lacks"
            );
        }
        if len == data.len() / 2 {
            // the messages before the cut, those of the cut chunk included
            assert!(
                got.len() * 100 >= all.len() * 45,
                "half the file yields {} of {} messages",
                got.len(),
                all.len()
            );
            assert!(info(&path).unwrap().to_string().contains("Cut short:"));
        }
        if len >= data.len() - 30 {
            // only the summary was cut: every message is there
            assert_eq!(got.len(), all.len(), "{len} bytes");
        }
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
    let r = BagReader::open(&dir).expect("opens");
    assert_eq!(r.truncated().len(), 1);
    assert!(r
        .read_topic::<PoseStamped>("/mocap/baton")
        .is_ok_and(|v| !v.is_empty()));
}

#[test]
fn damaged_files_give_errors() {
    let data = fs::read(Path::new(shared(KTH)).join("kth_handover_demo.mcap")).expect("read");
    let tmp = TempDir::new("damaged");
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
                stdout
                    .lines()
                    .any(|l| l.starts_with(&format!("{topic} "))
                        && l.ends_with(&format!(" {count}"))),
                "{topic}: {stdout}"
            );
        }
        assert!(stdout.contains("decoded by rosbags"), "{stdout}");
    }
}
