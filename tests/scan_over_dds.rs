//! The fake HSR's base laser over DDS: `/scan` (sensor QoS) in `base_range_sensor_link`
//! with the HSR's 721 beams over ±2.1 rad, ray-cast in the world file it was given, reads
//! as REP 117 says, and a bad world file stops the node with the obstacle's name.

use std::pin::pin;

use futures::StreamExt;
use hsr_handover::perception::laser::{Reading, Scan};
use hsr_handover_msgs::sensor_msgs::LaserScan;
use hsr_handover_nodes::{
    fake_hsr,
    ros::{params::NoParams, qos, RosArgs, RosNode},
};
use hsr_handover_tests::{private_domain, ros_args, within};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_fake_laser_sees_the_world_file() {
    let dir = std::env::temp_dir().join(format!("hsr_scan_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let world = dir.join("room.yaml");
    std::fs::write(
        &world,
        "obstacles:\n  - name: bed\n    box: {center: [2.0, 0.0], size: [1.0, 2.0], z: [0.0, 0.55]}\n  - name: wall\n    box: {center: [0.1675, 1.0], size: [6.0, 0.1], z: [0.0, 2.5]}\n  - name: table top\n    box: {center: [0.1675, -1.0], size: [0.8, 0.8], z: [0.7, 0.74]}\n",
    )
    .unwrap();
    let dds = private_domain(56);
    let wf = format!("world_file:={}", world.display());
    let robot = tokio::spawn(fake_hsr::run(ros_args(&[wf.as_str()]), dds.clone()));
    let (mut t, _): (RosNode, NoParams) =
        RosNode::start("scan_test", &RosArgs::default(), &dds).unwrap();
    let sub = t.subscription::<LaserScan>("/scan", qos::sensor()).unwrap();
    let mut stream = pin!(sub.async_stream());
    let msg = within(20.0, "a /scan from fake_hsr", stream.next())
        .await
        .unwrap()
        .unwrap()
        .0;
    assert_eq!(msg.header.frame_id, "base_range_sensor_link");
    let scan = Scan::read(&msg, Some(721)).unwrap();
    let at = |angle: f64| {
        scan.beams
            .iter()
            .min_by(|a, b| (a.0 - angle).abs().total_cmp(&(b.0 - angle).abs()))
            .unwrap()
            .1
    };
    // the bed's near face at x = 1.5, the laser at x = 0.1675; the wall's at y = 0.95; the
    // table top is above the laser (nothing to the right)
    match (at(0.0), at(std::f64::consts::FRAC_PI_2)) {
        (Reading::Return(bed), Reading::Return(wall)) => {
            assert!((bed - 1.3325).abs() < 1e-3, "bed at {bed}");
            assert!((wall - 0.95).abs() < 2e-3, "wall at {wall}");
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(at(-std::f64::consts::FRAC_PI_2), Reading::NoReturn);
    robot.abort();

    // a bad world stops the node, naming the obstacle
    std::fs::write(
        &world,
        "obstacles: [{name: flat bed, box: {center: [2, 0], size: [0, 1], z: [0, 1]}}]\n",
    )
    .unwrap();
    let dds = private_domain(57);
    let err = within(20.0, "fake_hsr to refuse the world", async {
        fake_hsr::run(ros_args(&[wf.as_str()]), dds).await
    })
    .await
    .unwrap_err();
    assert!(err.to_string().contains("flat bed"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Scans the executor cannot trust never move the base: a zero or negative angle increment,
/// a beam count that does not match the angles or the HSR's laser, and a scan of NaN
/// readings (REP 117: not measured) are each refused (or count as none), and a plan that
/// needs the base is refused naming `/scan`, with no base command; a valid scan of empty
/// space (every beam +inf: nothing within range) lets the same plan move the base.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn scans_that_cannot_be_trusted_never_move_the_base() {
    use hsr_handover_msgs::{
        hsr_handover_msgs::{ExecuteHandoverGoal, ExecuteHandoverResult as R, HandoverPlan},
        trajectory_msgs::JointTrajectory,
    };
    use hsr_handover_nodes::{convert, dmp_executor};
    use hsr_handover_tests::{collect, result_of, straight_plan, Operator};
    let dds = private_domain(61);
    // the fake's own laser off: the test is the laser
    let robot = tokio::spawn(fake_hsr::run(ros_args(&["scan_rate_hz:=0.0"]), dds.clone()));
    let exec = tokio::spawn(dmp_executor::run(
        ros_args(&["context_timeout:=0.0", "plan_source:=/bad_scan_test"]),
        dds.clone(),
    ));
    let (mut t, _): (RosNode, NoParams) =
        RosNode::start("bad_scan_test", &RosArgs::default(), &dds).unwrap();
    let plans = t
        .publisher::<HandoverPlan>("/handover/plan", qos::reliable(10))
        .unwrap();
    let scans = std::sync::Arc::new(t.publisher::<LaserScan>("/scan", qos::sensor()).unwrap());
    let base = collect(
        t.subscription::<JointTrajectory>(
            "/omni_base_controller/joint_trajectory",
            qos::reliable(10),
        )
        .unwrap(),
    );
    let operator = Operator::new(&mut t);
    tokio::time::sleep(std::time::Duration::from_millis(2000)).await;
    let good = || LaserScan {
        header: hsr_handover_msgs::std_msgs::Header::new(
            "base_range_sensor_link",
            convert::stamp_now(),
        ),
        angle_min: -2.1,
        angle_max: 2.1,
        angle_increment: 4.2 / 720.0,
        range_min: 0.05,
        range_max: 60.0,
        ranges: vec![f32::INFINITY; 721],
        ..Default::default()
    };
    let bad: Vec<(&str, LaserScan)> = vec![
        (
            "zero increment",
            LaserScan {
                angle_increment: 0.0,
                ..good()
            },
        ),
        (
            "negative increment",
            LaserScan {
                angle_increment: -4.2 / 720.0,
                ..good()
            },
        ),
        (
            "600 beams",
            LaserScan {
                ranges: vec![f32::INFINITY; 600],
                ..good()
            },
        ),
        (
            "another laser's 1081 beams",
            LaserScan {
                angle_increment: 4.2 / 1080.0,
                ranges: vec![f32::INFINITY; 1081],
                ..good()
            },
        ),
        (
            "NaN everywhere",
            LaserScan {
                ranges: vec![f32::NAN; 721],
                ..good()
            },
        ),
    ];
    // a hand-over point 0.9 m ahead: the base must move (for a receiver 1.4 m away: the
    // arm keeps clear of their body)
    let mut plan = straight_plan([0.9, 0.078, 0.7], 2.0, convert::stamp_now());
    plan.context.receiver_position.x = 1.4;
    let mut cases: Vec<(&str, Option<LaserScan>)> =
        bad.into_iter().map(|(w, s)| (w, Some(s))).collect();
    cases.push(("no scan at all", None));
    for (what, scan) in cases {
        let feeding = scan.clone().map(|s| feed(&scans, s));
        tokio::time::sleep(std::time::Duration::from_millis(300)).await;
        let goal = operator.send(ExecuteHandoverGoal {
            receiver_timeout: 2.0,
            ..Default::default()
        });
        let mut p = plan.clone();
        p.task_id = operator.task_id().await;
        plans.publish(p).unwrap();
        let result = result_of(goal, 20.0).await;
        assert_eq!(result.outcome, R::REFUSED, "{what}: {}", result.reason);
        assert!(
            result.reason.contains("no laser scan on /scan"),
            "{what}: {}",
            result.reason
        );
        assert!(
            base.lock().unwrap().is_empty(),
            "{what}: the base was commanded"
        );
        if let Some(f) = feeding {
            f.abort();
        }
    }
    // valid and empty: the base moves
    let feeding = feed(&scans, good());
    tokio::time::sleep(std::time::Duration::from_millis(300)).await;
    let goal = operator.send(ExecuteHandoverGoal {
        receiver_timeout: 2.0,
        pull_timeout: 1.0,
        ..Default::default()
    });
    let mut p = plan.clone();
    p.task_id = operator.task_id().await;
    plans.publish(p).unwrap();
    let result = result_of(goal, 40.0).await;
    assert!(!base.lock().unwrap().is_empty(), "{}", result.reason);
    feeding.abort();
    robot.abort();
    exec.abort();
}

/// Publishes `scan` at the laser's 20 Hz, stamped now, until aborted.
fn feed(
    scans: &std::sync::Arc<ros2_client::Publisher<LaserScan>>,
    scan: LaserScan,
) -> tokio::task::JoinHandle<()> {
    let scans = scans.clone();
    tokio::spawn(async move {
        loop {
            let mut m = scan.clone();
            m.header.stamp = hsr_handover_nodes::convert::stamp_now();
            let _ = scans.publish(m);
            tokio::time::sleep(std::time::Duration::from_millis(50)).await;
        }
    })
}
