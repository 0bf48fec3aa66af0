//! `handover bag` as an operator uses it, over loopback DDS on a private domain: record
//! `--all` picks up a topic it has never heard of (a remapped replay) with the QoS its
//! publisher offers; play honours `--rate`, `--clock`, `--topics` and `-r` and reports the achieved
//! speed; bad input is refused with a clear message and leaves nothing behind.

use std::process::Command;

use hsr_handover::io::bag::{BagReader, QosProfileDesc};

const DOMAIN: &str = "167";

fn handover() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_handover"));
    c.env("ROS_DOMAIN_ID", DOMAIN)
        .env("ROS_LOCALHOST_ONLY", "1");
    c
}

fn repo(p: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(p)
}

#[test]
fn record_all_gets_a_remapped_replay_with_its_offered_qos() {
    let out = std::env::temp_dir().join(format!("hsr_bag_cli_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let rec = handover()
        .args(["bag", "record", "--all", "--duration", "6", "-o"])
        .arg(&out)
        .spawn()
        .expect("handover bag record starts");
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let play = handover()
        .args(["bag", "play"])
        .arg(repo("bags/receiver_standing"))
        .args([
            "--rate",
            "4",
            "--clock",
            "50",
            "--topics",
            "/person_detections_3d",
        ])
        .args(["-r", "/person_detections_3d:=/camera/people_3d"])
        .output()
        .expect("handover bag play runs");
    let log = String::from_utf8_lossy(&play.stderr);
    assert!(play.status.success(), "{log}");
    assert!(log.contains("x real time"), "{log}");
    let rec = rec
        .wait_with_output()
        .expect("the recorder stops by itself");
    assert!(rec.status.success());

    let bag = BagReader::open(&out).expect("the recording opens");
    let t = bag
        .topic("/camera/people_3d")
        .expect("the discovered topic was recorded");
    assert_eq!(t.type_name, "vision_msgs/msg/Detection3DArray");
    assert!(t.message_count > 50, "{} messages", t.message_count);
    // The player offers detections best-effort, keep-last 5: recorded as offered.
    let q = QosProfileDesc::from_rosbag2_yaml(&t.offered_qos_profiles).unwrap();
    assert!(
        !q[0].reliable && !q[0].transient_local && q[0].depth == 5,
        "{q:?}"
    );
    // --topics: the 2-D detections were not played.
    assert_eq!(bag.topic("/person_detections").unwrap().message_count, 0);
    // --clock: the bag's own time on /clock, as rosgraph_msgs/msg/Clock, never going back.
    let source = BagReader::open(repo("bags/receiver_standing")).unwrap();
    let (start, end) = (
        source.start_time_ns() as i64,
        source.start_time_ns() as i64 + source.duration().as_nanos() as i64,
    );
    let clock: Vec<i64> = bag
        .read_topic::<hsr_handover_msgs::rosgraph_msgs::Clock>("/clock")
        .expect("/clock recorded")
        .into_iter()
        .map(|(_, c)| c.clock.to_nanos())
        .collect();
    assert!(clock.len() > 20, "{} /clock messages", clock.len());
    assert!(
        clock
            .iter()
            .all(|t| (start..=end + 100_000_000).contains(t)),
        "/clock outside the bag's time [{start}, {end}]: {:?}",
        &clock[..3]
    );
    assert!(clock.windows(2).all(|w| w[1] >= w[0]), "/clock went back");
    assert!(
        clock.last().unwrap() - clock[0] > (end - start) / 4,
        "/clock covers the bag"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_bag_commands_are_refused_clearly() {
    let missing = handover()
        .args(["bag", "play", "/nonexistent/bag"])
        .output()
        .unwrap();
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/bag"));

    let out = std::env::temp_dir().join(format!("hsr_bag_cli_bad_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let unknown = handover()
        .args(["bag", "record", "--topics", "/no_such_topic", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!unknown.status.success());
    assert!(String::from_utf8_lossy(&unknown.stderr).contains("/no_such_topic"));
    assert!(!out.exists(), "a refused recording leaves no bag behind");

    let synth = handover()
        .args(["bag", "synth", "--scenario", "nope", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!synth.status.success());
    assert!(String::from_utf8_lossy(&synth.stderr).contains("receiver_lost"));
    assert!(!out.exists());
}
