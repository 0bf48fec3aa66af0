//! Decoding real CDR written by the independent Python `rosbags` library (the bags in
//! ../shared/bags), and checking that our definition text equals the schema stored there.

use std::collections::BTreeMap;

use crate::common::shared_file;
use hsr_handover_msgs::geometry_msgs::{PoseStamped, WrenchStamped};
use hsr_handover_msgs::msgdef::normalize_definition;
use hsr_handover_msgs::vision_msgs::{Detection2DArray, Detection3DArray};
use hsr_handover_msgs::RosMessage;

struct Msg {
    topic: String,
    schema_name: String,
    schema_text: String,
    log_time: u64,
    data: Vec<u8>,
}

fn read_all(relative: &str) -> Vec<Msg> {
    let bytes = shared_file(relative);
    mcap::MessageStream::new(&bytes)
        .expect("an MCAP file")
        .map(|m| {
            let m = m.expect("a valid MCAP message");
            let schema = m.channel.schema.as_ref().expect("channel has a schema");
            assert_eq!(schema.encoding, "ros2msg");
            assert_eq!(m.channel.message_encoding, "cdr");
            Msg {
                topic: m.channel.topic.clone(),
                schema_name: schema.name.clone(),
                schema_text: String::from_utf8(schema.data.to_vec()).expect("UTF-8 schema"),
                log_time: m.log_time,
                data: m.data.to_vec(),
            }
        })
        .collect()
}

/// Decodes a payload and checks that nothing is left over but the padding its header announces.
fn decode_exact<T: RosMessage>(m: &Msg) -> T {
    assert_eq!(&m.data[..2], &[0x00, 0x01], "{}: CDR_LE header", m.topic);
    let (value, rest) = crate::common::decode::<T>(&m.data);
    let padding = usize::from(m.data[3] & 0x03);
    assert_eq!(
        rest, padding,
        "{} @ {}: {rest} bytes left over",
        m.topic, m.log_time
    );
    value
}

fn check_schema<T: RosMessage>(m: &Msg) {
    assert_eq!(m.schema_name, T::TYPE_NAME, "{}", m.topic);
    assert_eq!(
        normalize_definition(&m.schema_text),
        normalize_definition(&T::definition()),
        "{}: our definition differs from the bag's schema",
        T::TYPE_NAME
    );
}

fn stamp_ns(h: &hsr_handover_msgs::std_msgs::Header) -> i64 {
    h.stamp.to_nanos()
}

#[test]
fn kth_mocap_and_wrench_decode() {
    let msgs = read_all("bags/kth_handover_demo/kth_handover_demo.mcap");
    assert_eq!(msgs.len(), 24030);
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    let mut last_stamp: BTreeMap<&str, i64> = BTreeMap::new();
    let mut schemas_checked = (false, false);
    for m in &msgs {
        *counts.entry(&m.topic).or_default() += 1;
        let stamp = match m.schema_name.as_str() {
            "geometry_msgs/msg/PoseStamped" => {
                if !schemas_checked.0 {
                    check_schema::<PoseStamped>(m);
                    schemas_checked.0 = true;
                }
                let p: PoseStamped = decode_exact(m);
                assert!(!p.header.frame_id.is_empty(), "{}", m.topic);
                let n = p.pose.orientation.norm();
                assert!((n - 1.0).abs() < 1e-3, "{}: |q| = {n}", m.topic);
                let pos = p.pose.position;
                for v in [pos.x, pos.y, pos.z] {
                    assert!(
                        v.is_finite() && v.abs() < 10.0,
                        "{}: position {v} m",
                        m.topic
                    );
                }
                stamp_ns(&p.header)
            }
            "geometry_msgs/msg/WrenchStamped" => {
                if !schemas_checked.1 {
                    check_schema::<WrenchStamped>(m);
                    schemas_checked.1 = true;
                }
                let w: WrenchStamped = decode_exact(m);
                assert!(!w.header.frame_id.is_empty(), "{}", m.topic);
                let f = w.wrench.force;
                assert!(
                    f.norm().is_finite() && f.norm() < 1000.0,
                    "{}: {f:?}",
                    m.topic
                );
                stamp_ns(&w.header)
            }
            other => panic!("unexpected type {other} on {}", m.topic),
        };
        assert!(
            stamp > 1_600_000_000_000_000_000,
            "{}: stamp {stamp}",
            m.topic
        );
        if let Some(prev) = last_stamp.insert(&m.topic, stamp) {
            assert!(stamp > prev, "{}: stamps not increasing", m.topic);
        }
    }
    assert!(schemas_checked.0 && schemas_checked.1);
    assert_eq!(counts.get("/mocap/baton"), Some(&801));
    for t in ["/wrench/giver", "/wrench/taker", "/wrench/interaction"] {
        assert_eq!(counts.get(t), Some(&801), "{t}");
    }
    assert_eq!(counts.len(), 30, "{counts:?}");
}

#[test]
fn posture_detections_decode() {
    let msgs = read_all("bags/posture_detections_sample/posture_detections_sample.mcap");
    let (mut n2, mut n3) = (0, 0);
    let mut classes: BTreeMap<String, usize> = BTreeMap::new();
    for m in &msgs {
        match m.topic.as_str() {
            "/person_detections" => {
                if n2 == 0 {
                    check_schema::<Detection2DArray>(m);
                }
                n2 += 1;
                let a: Detection2DArray = decode_exact(m);
                assert!(!a.header.frame_id.is_empty());
                for d in &a.detections {
                    assert!(!d.results.is_empty());
                    for r in &d.results {
                        let class = &r.hypothesis.class_id;
                        assert!(
                            !class.is_empty() && class.chars().all(|c| c.is_ascii_lowercase()),
                            "class id {class:?}"
                        );
                        *classes.entry(class.clone()).or_default() += 1;
                        assert!((0.0..=1.0).contains(&r.hypothesis.score));
                    }
                    let b = d.bbox;
                    assert!(b.size_x > 0.0 && b.size_x <= 640.0, "{b:?}");
                    assert!(b.size_y > 0.0 && b.size_y <= 480.0, "{b:?}");
                    assert!((0.0..=640.0).contains(&b.center.position.x), "{b:?}");
                    assert!((0.0..=480.0).contains(&b.center.position.y), "{b:?}");
                    assert!(b.center.theta.is_finite());
                }
            }
            "/person_detections_3d" => {
                if n3 == 0 {
                    check_schema::<Detection3DArray>(m);
                }
                n3 += 1;
                let a: Detection3DArray = decode_exact(m);
                assert_eq!(a.header.frame_id, "base_footprint");
                for d in &a.detections {
                    assert!(!d.results.is_empty());
                    assert!(d.results.iter().all(|r| r.hypothesis.class_id == "person"));
                    let s = d.bbox.size;
                    for v in [s.x, s.y, s.z] {
                        assert!(v > 0.0 && v < 3.0, "{s:?}");
                    }
                    let c = d.bbox.center.position;
                    assert!(c.x.hypot(c.y) < 10.0 && (0.0..3.0).contains(&c.z), "{c:?}");
                    assert!((d.bbox.center.orientation.norm() - 1.0).abs() < 1e-6);
                }
            }
            other => panic!("unexpected topic {other}"),
        }
    }
    assert_eq!((n2, n3), (600, 600));
    // Mostly persons, a few distractors.
    let persons = classes.get("person").copied().unwrap_or(0);
    assert!(persons > 500, "{classes:?}");
    assert!(
        classes.values().sum::<usize>() - persons < persons / 5,
        "{classes:?}"
    );
}
