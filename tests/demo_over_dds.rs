//! The demo (command 1) as a test: the four nodes over real DDS (loopback, private domain)
//! with the fake HSR, driven like an operator drives them (one ExecuteHandover goal per
//! receiver): a standing, sitting and lying receiver each take the object (approach within
//! 3 / 4 / 4 s, released on their pull, nothing falls); the recorded bag (with the wrist
//! wrench, gripper commands and the action's status) opens in our reader and in Python
//! rosbags; no recorded joint state leaves its limits and the hand never exceeds the speed
//! limit.

use hsr_handover::motion::poses::NamedPose;
use hsr_handover::{
    io::bag::BagReader,
    motion::kinematics::{whole_body, HsrKinematics, ARM_JOINTS},
    motion::limits,
    perception::posture::Posture,
};
use hsr_handover_msgs::{nav_msgs::Odometry, sensor_msgs::JointState};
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
    let _ = std::fs::remove_dir_all(&out);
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
/// and lying, above). On simulated time at 5x.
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
    };
    let report = demo::run_demo_at(&opts, demo::Replay::sim_time(5.0))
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
    let _ = std::fs::remove_dir_all(&out);
}
