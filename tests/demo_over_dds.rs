//! The demo (command 1) as a test: the four nodes over real DDS (loopback, private domain)
//! with the fake HSR, driven like an operator drives them (one ExecuteHandover goal per
//! receiver): a standing, sitting and lying receiver each take the object (approach within
//! 3 / 4 / 4 s, released on their pull, nothing falls); the recorded bag (with the wrist
//! wrench, gripper commands and the action's status) opens in our reader and in Python
//! rosbags; no recorded joint state leaves its limits and the hand never exceeds the speed
//! limit.

use hsr_handover::handover::report;
use hsr_handover::motion::poses::NamedPose;
use hsr_handover::{
    io::bag::BagReader,
    motion::kinematics::{whole_body, HsrKinematics, ARM_JOINTS},
    motion::limits,
    perception::posture::Posture,
};
use hsr_handover_msgs::{
    hsr_handover_msgs::ExecuteHandoverResult, nav_msgs::Odometry, sensor_msgs::JointState,
};
use hsr_handover_nodes::demo::{self, DemoOptions};
use hsr_handover_tests::{private_domain, repo};

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn standing_sitting_lying_receivers_each_get_a_handover() {
    let out = std::env::temp_dir().join(format!("hsr_demo_test_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let input = repo("bags/receiver_stand_sit_lie");
    let opts = DemoOptions {
        out: out.clone(),
        input: input.clone(),
        domain: private_domain(1).domain_id,
        settle: 25.0,
        verbose: false,
        receiver: "takes".into(),
        start_pose: NamedPose::Carry,
        receivers: None,
        receiver_name: String::new(),
        world: None,
    };
    let report = demo::run_demo(&opts).await.expect("demo runs");
    for o in &report.outcomes {
        println!("{o}");
    }
    let expected = demo::expected_postures(&input);
    assert_eq!(
        expected,
        vec![Posture::Standing, Posture::Sitting, Posture::Lying]
    );
    assert!(
        demo::all_handed_over(&report, &expected),
        "every posture gets one hand-over that ends HANDED_OVER, nothing falls: {:#?} {:?}",
        report.outcomes,
        report.object_states
    );
    for o in &report.outcomes {
        // the original's 1 s hand-over is the yardstick: standing 3 s, sitting and lying 4 s
        let limit = if o.posture == Posture::Standing {
            3.0
        } else {
            4.0
        };
        assert!(
            o.result.approach_time <= limit + 0.5,
            "{}: approach {:.2} s",
            o.posture,
            o.result.approach_time
        );
        assert!(
            o.result.release_delay <= 0.3,
            "{}: pull to release {:.3} s",
            o.posture,
            o.result.release_delay
        );
    }

    // The bag: our reader...
    let bag = BagReader::open(&out).expect("the recorded bag opens");
    let names: Vec<String> = bag.topics().iter().map(|t| t.name.clone()).collect();
    for t in [
        "/joint_states",
        "/handover/plan",
        "/handover/status",
        "/handover/receiver_context",
        "/arm_trajectory_controller/joint_trajectory",
        "/person_detections_3d",
        "/wrist_wrench/raw",
        "/gripper_controller/joint_trajectory",
        "/handover/execute/_action/status",
        "/handover/task",
    ] {
        let info = bag
            .topic(t)
            .unwrap_or_else(|_| panic!("{t} recorded; have {names:?}"));
        assert!(info.message_count > 0, "{t} has messages");
    }
    // ...and an independent implementation (Python rosbags).
    let py = std::process::Command::new("python3")
        .arg(repo("tests/python/check_bag.py"))
        .arg(&out)
        .output()
        .expect("python3 runs");
    assert!(
        py.status.success(),
        "rosbags reads the bag (run scripts/test.sh to install it):\n{}\n{}",
        String::from_utf8_lossy(&py.stdout),
        String::from_utf8_lossy(&py.stderr)
    );

    limits_held(&bag);
    report_shows_each_handover(&bag, report.outcomes.len());
    foxglove_layout_shows_what_the_bag_holds(&bag);
    tf_draws_the_robot_where_it_is(&bag);
    let _ = std::fs::remove_dir_all(&out);
}

/// The bag's `/tf_static` and `/tf` (what Foxglove's 3-D panel draws the URDF with) put the
/// hand where the recorded joint states and odometry of the same tick put it.
fn tf_draws_the_robot_where_it_is(bag: &BagReader) {
    use hsr_handover::perception::tf_buffer::TfBuffer;
    use hsr_handover_msgs::tf2_msgs::TFMessage;
    let fixed = bag.read_topic::<TFMessage>("/tf_static").unwrap();
    assert_eq!(fixed.len(), 1, "one latched /tf_static message");
    let mut buffer = TfBuffer::default();
    assert_eq!(buffer.insert(&fixed[0].1, true), Vec::<String>::new());
    let states: std::collections::HashMap<i64, JointState> = bag
        .read_topic::<JointState>("/joint_states")
        .unwrap()
        .into_iter()
        .map(|(_, js)| (js.header.stamp.to_nanos(), js))
        .collect();
    let kin = HsrKinematics::default_model();
    let tf = bag.read_topic::<TFMessage>("/tf").unwrap();
    assert!(tf.len() > 100, "{} /tf messages", tf.len());
    let mut compared = 0;
    for (_, m) in &tf {
        let Some(stamp) = m.transforms.first().map(|t| t.header.stamp.to_nanos()) else {
            panic!("an empty /tf message")
        };
        let Some(js) = states.get(&stamp) else {
            continue;
        };
        // each message holds every moving edge: it replaces the last one's
        assert_eq!(buffer.insert(m, false), Vec::<String>::new());
        let at = |frame: &str| buffer.lookup("odom", frame).map(|l| l.pose);
        let hand = at("hand_palm_link").expect("odom → hand in /tf");
        let base = at("base_footprint").unwrap();
        let arm = ARM_JOINTS.map(|n| js.position[js.name.iter().position(|x| x == n).unwrap()]);
        let fk = base * kin.hand_pose_in_base(&arm);
        let err = (hand.translation.vector - fk.translation.vector).norm();
        assert!(
            err < 1e-6,
            "/tf puts the hand {err} m from the joint states' FK"
        );
        assert!(at("head_tilt_link").is_some(), "the head is drawn");
        compared += 1;
    }
    assert!(
        compared * 2 > tf.len(),
        "{compared} of {} /tf messages paired",
        tf.len()
    );
}

/// `handover report`'s page of the demo's bag: one section per goal with its outcome, the
/// detector's firing where the feedback says RELEASING, and the gripper opening command
/// (read from its own topic) following it within 0.3 s.
fn report_shows_each_handover(bag: &BagReader, goals: usize) {
    let kin = HsrKinematics::default_model();
    let speed = hsr_handover::motion::limiters::SpeedSeparation::default();
    let (traces, skipped) = report::traces(bag, &kin, &speed).expect("the demo bag has a report");
    assert_eq!(skipped, 0, "every message of the report's topics decodes");
    assert_eq!(traces.len(), goals, "one trace per goal");
    for t in &traces {
        let e = t.episode.as_ref().expect("each goal has its episode");
        assert_eq!(
            e.outcome,
            ExecuteHandoverResult::HANDED_OVER,
            "{}",
            e.reason
        );
        let fired = t.fired_at.expect("the detector fired");
        assert!(
            fired > 0.0 && fired < t.duration,
            "fired at {fired} of {}",
            t.duration
        );
        let open = t
            .gripper_commands
            .iter()
            .find(|(at, g)| *at >= fired - 0.05 && *g > 0.5)
            .unwrap_or_else(|| {
                panic!(
                    "a gripper open command after {fired}: {:?}",
                    t.gripper_commands
                )
            });
        assert!(
            open.0 - fired < 0.3,
            "opened {:.3} s after firing",
            open.0 - fired
        );
        assert!(
            !t.hand_speed.is_empty() && !t.separation.is_empty() && !t.distance_to_point.is_empty()
        );
    }
    let page = report::html("demo", &traces, skipped).expect("the page renders");
    assert_eq!(page.matches("<section class=\"handover\"").count(), goals);
    assert_eq!(page.matches("data-outcome=\"HANDED_OVER\"").count(), goals);
    for label in [
        "time since the goal (s)",
        "allowed (speed and separation)",
        "release detector",
        "m/s",
    ] {
        assert!(page.contains(label), "the page shows {label:?}");
    }
}

/// Limits on everything the fake robot did in a recorded demo: every joint within its URDF
/// position and velocity limits, the hand never faster than 0.35 m/s (the fastest the
/// executor allows, far from the receiver) over 50 ms of measurement time.
fn limits_held(bag: &BagReader) {
    let limits = limits::from_urdf(hsr_handover::motion::kinematics::DEFAULT_URDF).unwrap();
    let states = bag.read_topic::<JointState>("/joint_states").unwrap();
    let odom = bag
        .read_topic::<Odometry>("/omni_base_controller/wheel_odom")
        .unwrap();
    let kin = HsrKinematics::default_model();
    // fake_hsr stamps /joint_states and the odometry of one control tick alike: pair them by stamp.
    let odom_at: std::collections::HashMap<i64, [f64; 3]> = odom
        .iter()
        .map(|(_, o)| {
            let p = &o.pose.pose;
            (
                o.header.stamp.to_nanos(),
                [
                    p.position.x,
                    p.position.y,
                    2.0 * p.orientation.z.atan2(p.orientation.w),
                ],
            )
        })
        .collect();
    let mut hand = Vec::new();
    for (_, js) in &states {
        for (i, n) in js.name.iter().enumerate() {
            if let Some(l) = limits.get(n) {
                let (p, v) = (js.position[i], js.velocity[i]);
                assert!(
                    p >= l.lower - 1e-9 && p <= l.upper + 1e-9,
                    "{n} = {p} outside [{}, {}]",
                    l.lower,
                    l.upper
                );
                assert!(
                    v.abs() <= l.velocity + 1e-6,
                    "{n} velocity {v} above {}",
                    l.velocity
                );
            }
        }
        let Some(base) = odom_at.get(&js.header.stamp.to_nanos()) else {
            continue;
        };
        let arm: Vec<f64> = ARM_JOINTS
            .iter()
            .map(|n| js.position_of(n).unwrap())
            .collect();
        let q = whole_body(*base, [arm[0], arm[1], arm[2], arm[3], arm[4]]);
        hand.push((
            0.0,
            js.header.stamp.to_nanos() as f64 * 1e-9,
            kin.hand_pose(&q).translation.vector,
        ));
    }
    assert!(
        hand.len() > states.len() / 2,
        "joint states and odometry pair up by stamp"
    );
    // Hand speed over 50 ms windows of measurement time, against the fastest the executor
    // allows (0.35 m/s far from the receiver).
    let mut peak: f64 = 0.0;
    for w in hand.windows(5) {
        let dt = w[4].1 - w[0].1;
        if dt > 0.02 {
            peak = peak.max((w[4].2 - w[0].2).norm() / dt);
        }
    }
    println!("peak measured hand speed {peak:.3} m/s (limit 0.35 m/s)");
    assert!(peak <= 0.35 * 1.1, "hand speed peaked at {peak:.3} m/s");
}

/// From hsrb_interface's poses (`move_to_go`, `move_to_neutral`), where an HSR program has
/// the arm when it has grasped the object, every posture gets its hand-over: the operator
/// puts the arm back in the pose after each one. The approach includes the arm's
/// reconfiguration: at most 2 s longer than from the carry pose (3 s standing, 4 s sitting
/// and lying, above). On simulated time at 2x: the executor skips a wrench older than 0.1 s
/// of its clock, which at 5x is 20 ms of wall time, and on a loaded 2-core machine a pull
/// went unseen in one of several runs of the whole binary (at 2x: 50 ms).
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn from_go_every_posture_gets_a_handover() {
    from_start_pose(NamedPose::Go, 3).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn from_neutral_every_posture_gets_a_handover() {
    from_start_pose(NamedPose::Neutral, 4).await;
}

async fn from_start_pose(start_pose: NamedPose, offset: u16) {
    let out = std::env::temp_dir().join(format!("hsr_demo_{start_pose}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let input = repo("bags/receiver_stand_sit_lie");
    let opts = DemoOptions {
        out: out.clone(),
        input: input.clone(),
        domain: private_domain(offset).domain_id,
        settle: 25.0,
        verbose: false,
        receiver: "takes".into(),
        start_pose,
        receivers: None,
        receiver_name: String::new(),
        world: None,
    };
    let report = demo::run_demo_at(&opts, demo::Replay::sim_time(2.0))
        .await
        .expect("demo runs");
    for o in &report.outcomes {
        println!("from {start_pose}: {o}");
    }
    let expected = demo::expected_postures(&input);
    assert!(
        demo::all_handed_over(&report, &expected),
        "from {start_pose} every posture gets one hand-over that ends HANDED_OVER, nothing falls: {:#?} {:?}",
        report.outcomes,
        report.object_states
    );
    for o in &report.outcomes {
        let from_carry = if o.posture == Posture::Standing {
            3.0
        } else {
            4.0
        };
        assert!(
            o.result.approach_time <= from_carry + 2.0 + 0.5,
            "from {start_pose}, {}: approach {:.2} s",
            o.posture,
            o.result.approach_time
        );
    }
    let bag = BagReader::open(&out).expect("the recorded bag opens");
    // the arm was in the start pose when each goal was sent: the first joint state says so
    let states = bag.read_topic::<JointState>("/joint_states").unwrap();
    let first = &states.first().expect("joint states recorded").1;
    for (name, want) in ARM_JOINTS.iter().zip(start_pose.arm()) {
        let got = first.position_of(name).unwrap();
        assert!(
            (got - want).abs() < 1e-6,
            "{name} starts at {got}, not {start_pose}'s {want}"
        );
    }
    limits_held(&bag);
    report_shows_each_handover(&bag, report.outcomes.len());
    let _ = std::fs::remove_dir_all(&out);
}

/// The messages of `topic` as JSON (field names as ROS names them; NaN is null), for the
/// types the Foxglove layout plots.
fn as_json(bag: &BagReader, topic: &str) -> Vec<serde_json::Value> {
    use hsr_handover_msgs::{
        geometry_msgs::WrenchStamped, hsr_handover_msgs::ExecuteHandoverFeedbackMessage,
        trajectory_msgs::JointTrajectory,
    };
    let json = |m: hsr_handover::io::bag::RawMessage| {
        match m.type_name.as_str() {
            "hsr_handover_msgs/action/ExecuteHandover_FeedbackMessage" => {
                serde_json::to_value(m.decode::<ExecuteHandoverFeedbackMessage>().unwrap())
            }
            "geometry_msgs/msg/WrenchStamped" => {
                serde_json::to_value(m.decode::<WrenchStamped>().unwrap())
            }
            "sensor_msgs/msg/JointState" => serde_json::to_value(m.decode::<JointState>().unwrap()),
            "trajectory_msgs/msg/JointTrajectory" => {
                serde_json::to_value(m.decode::<JointTrajectory>().unwrap())
            }
            other => {
                panic!("the layout plots {topic} of type {other}, which this test does not decode")
            }
        }
        .expect("to JSON")
    };
    bag.topic_messages(topic)
        .expect("the topic is in the bag")
        .map(|m| json(m.expect("it reads")))
        .collect()
}

/// `params/foxglove/handover_layout.json` (docs/foxglove.md): every topic it names is in the
/// demo's bag with messages, every plotted message path resolves to a number in that topic's
/// first message, and a `/joint_states.position[i]` series is labelled with joint i's name.
fn foxglove_layout_shows_what_the_bag_holds(bag: &BagReader) {
    let text = std::fs::read_to_string(repo("params/foxglove/handover_layout.json")).unwrap();
    let layout: serde_json::Value = serde_json::from_str(&text).expect("the layout is JSON");
    let panels = layout["configById"].as_object().expect("configById");
    let topics: Vec<String> = bag.topics().iter().map(|t| t.name.clone()).collect();
    let mut plotted = 0;
    for (id, config) in panels {
        // the 3-D panel's topics (URDF, markers), and its fixed frame in the bag's /tf
        for t in config["topics"]
            .as_object()
            .into_iter()
            .flat_map(|o| o.keys())
        {
            assert!(
                bag.topic(t).is_ok_and(|i| i.message_count > 0),
                "{id}: {t} is not in the bag: {topics:?}"
            );
        }
        if let Some(frame) = config["followTf"].as_str() {
            let tf = bag
                .read_topic::<hsr_handover_msgs::tf2_msgs::TFMessage>("/tf")
                .unwrap();
            assert!(
                tf.iter()
                    .any(|(_, m)| m.transforms.iter().any(|t| t.header.frame_id == frame)),
                "{id}: no /tf transform from {frame}"
            );
        }
        if let Some(t) = config["topicPath"].as_str() {
            assert!(
                bag.topic(t).is_ok_and(|i| i.message_count > 0),
                "{id}: {t} is not in the bag: {topics:?}"
            );
        }
        for path in config["paths"].as_array().into_iter().flatten() {
            let value = path["value"].as_str().expect("a path's value");
            let topic = topics
                .iter()
                .filter(|t| value.starts_with(&format!("{t}.")))
                .max_by_key(|t| t.len())
                .unwrap_or_else(|| panic!("{id}: {value} names no topic of the bag: {topics:?}"));
            let messages = as_json(bag, topic);
            let resolve = |json: &serde_json::Value| {
                let mut v = json.clone();
                for field in value[topic.len() + 1..].split('.') {
                    let (name, index) = match field.split_once('[') {
                        Some((n, i)) => {
                            (n, Some(i.trim_end_matches(']').parse::<usize>().unwrap()))
                        }
                        None => (field, None),
                    };
                    v = v[name].clone();
                    if let Some(i) = index {
                        v = v[i].clone();
                    }
                }
                v
            };
            assert!(
                messages.iter().any(|m| resolve(m).is_number()),
                "{id}: {value} is never a number in {topic} (first: {})",
                resolve(&messages[0])
            );
            if let Some(i) = value.strip_prefix("/joint_states.position[") {
                let i: usize = i.trim_end_matches(']').parse().unwrap();
                assert_eq!(
                    messages[0]["name"][i].as_str(),
                    path["label"].as_str(),
                    "{id}: {value}"
                );
            }
            plotted += 1;
        }
    }
    assert!(plotted >= 10, "the layout plots {plotted} series");
}
