//! The executor's monitoring and mid-motion behaviour over real DDS with the fake HSR:
//! a killed joint-state stream makes it hold and report within the timeout; a cancel stops
//! the robot; a new plan mid-motion changes course without a velocity jump (whole-trajectory
//! and rolling-horizon modes); streaming with a realistic robot (latency, lag, noise, drops,
//! model from `/robot_description`) still ends within 1 cm of the hand-over position, and so
//! does a hand-over sent as `follow_joint_trajectory` action goals.

use std::{
    pin::pin,
    sync::{Arc, Mutex},
    time::Duration,
};

use futures::StreamExt;
use hsr_handover::{
    motion::kinematics::{whole_body, HsrKinematics, ARM_JOINTS, DEFAULT_URDF},
    motion::limits,
};
use hsr_handover_msgs::{
    builtin_interfaces::Time,
    control_msgs::{FollowJointTrajectory, FollowJointTrajectoryGoal},
    hsr_handover_msgs::{ExecutionStatus, HandoverPlan},
    sensor_msgs::JointState,
    std_msgs::String as StringMsg,
    trajectory_msgs::JointTrajectory,
};
use hsr_handover_nodes::{
    convert::now_secs,
    dmp_executor, fake_hsr,
    ros::{params::NoParams, qos, DdsOptions, RosArgs, RosNode},
};
use hsr_handover_tests::{private_domain, straight_plan};
use nalgebra::Vector3;

type Log<T> = Arc<Mutex<Vec<(f64, T)>>>;

/// Everything received on a subscription, with the wall time of arrival.
fn collect<T>(sub: ros2_client::Subscription<T>) -> Log<T>
where
    T: serde::de::DeserializeOwned + Send + Sync + 'static,
{
    let log: Log<T> = Arc::new(Mutex::new(Vec::new()));
    let out = log.clone();
    tokio::spawn(async move {
        let mut s = pin!(sub.async_stream());
        while let Some(m) = s.next().await {
            if let Ok((m, _)) = m {
                out.lock().unwrap().push((now_secs(), m));
            }
        }
    });
    log
}

/// `name:=value` parameters, and `-r from:=to` for items starting with `-r `.
fn ros_args(params: &[&str]) -> RosArgs {
    let mut a = vec!["--ros-args".to_string()];
    for p in params {
        match p.strip_prefix("-r ") {
            Some(_) => a.push("-r".into()),
            None => a.push("-p".into()),
        }
        a.push(p.trim_start_matches("-r ").to_string());
    }
    RosArgs::parse(a).expect("test ros args parse")
}

/// A plan for a standing receiver to `goal` (base_footprint) with a straight-line DMP.
fn plan(goal: [f64; 3], tau: f64, stamp_sec: i32) -> HandoverPlan {
    straight_plan(
        goal,
        tau,
        Time {
            sec: stamp_sec,
            nanosec: 0,
        },
    )
}

struct Rig {
    robot: tokio::task::JoinHandle<Result<(), hsr_handover_nodes::NodeError>>,
    exec: tokio::task::JoinHandle<Result<(), hsr_handover_nodes::NodeError>>,
    _node: RosNode,
    plans: ros2_client::Publisher<HandoverPlan>,
    cancel: ros2_client::Publisher<StringMsg>,
    status: Log<ExecutionStatus>,
    states: Log<JointState>,
    arm: Log<JointTrajectory>,
}

async fn rig(dds: DdsOptions, robot_params: &[&str], exec_params: &[&str]) -> Rig {
    let robot = tokio::spawn(fake_hsr::run(ros_args(robot_params), dds));
    let exec = tokio::spawn(dmp_executor::run(ros_args(exec_params), dds));
    let (mut t, _): (RosNode, NoParams) =
        RosNode::start("executor_test", &RosArgs::default(), &dds).unwrap();
    let plans = t.publisher("/handover/plan", qos::reliable(10)).unwrap();
    let cancel = t.publisher("/handover/cancel", qos::reliable(10)).unwrap();
    let status = collect(
        t.subscription("/handover/status", qos::reliable(10))
            .unwrap(),
    );
    let states = collect(t.subscription("/joint_states", qos::reliable(10)).unwrap());
    let arm = collect(
        t.subscription(
            "/arm_trajectory_controller/joint_trajectory",
            qos::reliable(10),
        )
        .unwrap(),
    );
    // joint states reach the test (and so, after discovery, the executor)
    wait_for(20.0, "joint states", || !states.lock().unwrap().is_empty()).await;
    tokio::time::sleep(Duration::from_millis(1000)).await;
    Rig {
        robot,
        exec,
        _node: t,
        plans,
        cancel,
        status,
        states,
        arm,
    }
}

async fn wait_for(secs: f64, what: &str, mut f: impl FnMut() -> bool) {
    let t0 = now_secs();
    while !f() {
        assert!(
            now_secs() - t0 < secs,
            "timed out after {secs} s waiting for {what}"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

/// First status of plan `sec` in `state` (arrival time, status).
fn status_of(log: &Log<ExecutionStatus>, sec: i32, state: u8) -> Option<(f64, ExecutionStatus)> {
    log.lock()
        .unwrap()
        .iter()
        .find(|(_, s)| s.plan_stamp.sec == sec && s.state == state)
        .cloned()
}

fn failed_or_done(log: &Log<ExecutionStatus>, sec: i32) -> Option<ExecutionStatus> {
    log.lock()
        .unwrap()
        .iter()
        .find(|(_, s)| {
            s.plan_stamp.sec == sec
                && (s.state == ExecutionStatus::FAILED || s.state == ExecutionStatus::DONE)
        })
        .map(|(_, s)| s.clone())
}

fn arm_of(js: &JointState) -> [f64; 5] {
    std::array::from_fn(|i| js.position_of(ARM_JOINTS[i]).unwrap())
}

fn hand(kin: &HsrKinematics, js: &JointState) -> Vector3<f64> {
    kin.hand_pose(&whole_body([0.0; 3], arm_of(js)))
        .translation
        .vector
}

/// Checks the recorded joint states: positions and velocities within the URDF limits, no
/// velocity change between consecutive states larger than `max_jump` × the joint's limit, and
/// the hand (FK, base still) no faster than `speed` over 50 ms windows. Returns the peak hand
/// speed and the largest relative velocity change.
fn check_motion(states: &[(f64, JointState)], max_jump: f64, speed: f64) -> (f64, f64) {
    let limits = limits::from_urdf(DEFAULT_URDF).unwrap();
    let kin = HsrKinematics::default_model();
    let mut worst_jump: f64 = 0.0;
    for w in states.windows(2) {
        let (a, b) = (&w[0].1, &w[1].1);
        for n in ARM_JOINTS {
            let l = &limits[n];
            let i = b.name.iter().position(|x| x == n).unwrap();
            let (p, v) = (b.position[i], b.velocity[i]);
            assert!(p >= l.lower - 1e-9 && p <= l.upper + 1e-9, "{n} = {p}");
            assert!(
                v.abs() <= l.velocity + 1e-6,
                "{n} velocity {v} above {}",
                l.velocity
            );
            let j = a.name.iter().position(|x| x == n).unwrap();
            let jump = (v - a.velocity[j]).abs() / l.velocity;
            worst_jump = worst_jump.max(jump);
            assert!(
                jump <= max_jump,
                "{n} velocity jumps {} -> {v} between consecutive joint states at {:.3} (first at {:.3})",
                a.velocity[j],
                b.header.stamp.to_secs_f64(),
                states[0].1.header.stamp.to_secs_f64()
            );
        }
    }
    let mut peak: f64 = 0.0;
    let stamps: Vec<(f64, Vector3<f64>)> = states
        .iter()
        .map(|(_, js)| (js.header.stamp.to_secs_f64(), hand(&kin, js)))
        .collect();
    for w in stamps.windows(5) {
        let dt = w[4].0 - w[0].0;
        if dt > 0.02 {
            peak = peak.max((w[4].1 - w[0].1).norm() / dt);
        }
    }
    assert!(peak <= speed, "hand speed peaked at {peak:.3} m/s");
    (peak, worst_jump)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn killing_the_joint_state_stream_makes_the_executor_hold_within_the_timeout() {
    let r = rig(private_domain(10), &[], &["context_timeout:=0.0"]).await;
    r.plans
        .publish(plan([0.45, 0.078, 0.95], 3.0, 2001))
        .unwrap();
    wait_for(10.0, "MOVING", || {
        status_of(&r.status, 2001, ExecutionStatus::MOVING).is_some()
    })
    .await;
    tokio::time::sleep(Duration::from_millis(1500)).await;
    assert!(failed_or_done(&r.status, 2001).is_none(), "still moving");
    r.robot.abort();
    wait_for(5.0, "HOLDING", || {
        status_of(&r.status, 2001, ExecutionStatus::HOLDING).is_some()
    })
    .await;
    let (t_hold, s) = status_of(&r.status, 2001, ExecutionStatus::HOLDING).unwrap();
    let t_last = r.states.lock().unwrap().last().unwrap().0;
    println!(
        "HOLDING {:.0} ms after the last joint state: {}",
        (t_hold - t_last) * 1e3,
        s.reason
    );
    assert!(s.reason.contains("stale"), "{}", s.reason);
    // 200 ms timeout + one 50 ms monitor period + delivery slack on a loaded machine
    assert!(
        t_hold - t_last <= 0.2 + 0.05 + 0.25,
        "{:.3} s",
        t_hold - t_last
    );
    // ... and a stop (one point at rest) was commanded.
    tokio::time::sleep(Duration::from_millis(300)).await;
    let arm = r.arm.lock().unwrap();
    let last = &arm.last().unwrap().1;
    assert_eq!(last.points.len(), 1, "a stop is one point");
    assert!(last.points[0].velocities.iter().all(|v| *v == 0.0));
    r.exec.abort();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn cancel_stops_the_robot() {
    let r = rig(private_domain(12), &[], &["context_timeout:=0.0"]).await;
    r.plans
        .publish(plan([0.45, 0.078, 0.95], 3.0, 2201))
        .unwrap();
    wait_for(10.0, "MOVING", || {
        status_of(&r.status, 2201, ExecutionStatus::MOVING).is_some()
    })
    .await;
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let n_cmds = r.arm.lock().unwrap().len();
    let t_cancel = now_secs();
    r.cancel
        .publish(StringMsg {
            data: "operator".into(),
        })
        .unwrap();
    wait_for(5.0, "HOLDING after cancel", || {
        status_of(&r.status, 2201, ExecutionStatus::HOLDING).is_some()
    })
    .await;
    let (t_hold, s) = status_of(&r.status, 2201, ExecutionStatus::HOLDING).unwrap();
    assert!(s.reason.contains("cancelled (operator)"), "{}", s.reason);
    println!(
        "stopped {:.0} ms after the cancel was sent",
        (t_hold - t_cancel) * 1e3
    );
    {
        let arm = r.arm.lock().unwrap();
        assert_eq!(
            arm.len(),
            n_cmds + 1,
            "exactly one stop command after the cancel"
        );
        assert_eq!(arm.last().unwrap().1.points.len(), 1);
    }
    // stop_time 0.2 s: after it the robot is at rest and stays there
    tokio::time::sleep(Duration::from_millis(500)).await;
    let t0 = now_secs();
    tokio::time::sleep(Duration::from_millis(500)).await;
    let states = r.states.lock().unwrap();
    let still: Vec<&JointState> = states
        .iter()
        .filter(|(t, _)| *t >= t0)
        .map(|(_, s)| s)
        .collect();
    assert!(still.len() > 10);
    for js in &still {
        assert!(
            js.velocity.iter().all(|v| v.abs() < 1e-9),
            "{:?}",
            js.velocity
        );
        assert_eq!(arm_of(js), arm_of(still[0]));
    }
    let moving: Vec<(f64, JointState)> = states.iter().cloned().collect();
    check_motion(&moving, 0.1, 0.15 * 1.1);
    drop(states);
    r.robot.abort();
    r.exec.abort();
}

async fn replan_mid_motion(offset: u16, mode: &str, sec: i32) {
    let mode_param = format!("command_mode:={mode}");
    let r = rig(
        private_domain(offset),
        &[],
        &["context_timeout:=0.0", &mode_param],
    )
    .await;
    let kin = HsrKinematics::default_model();
    r.plans.publish(plan([0.42, 0.078, 1.0], 3.0, sec)).unwrap();
    wait_for(10.0, "MOVING", || {
        status_of(&r.status, sec, ExecutionStatus::MOVING).is_some()
    })
    .await;
    println!("{mode}: first plan moving at {:.3}", now_secs());
    tokio::time::sleep(Duration::from_millis(2000)).await;
    // moving fast when the new plan (a seated receiver, lower) arrives
    let speed_at_switch = {
        let s = r.states.lock().unwrap();
        let n = s.len();
        (hand(&kin, &s[n - 1].1) - hand(&kin, &s[n - 6].1)).norm()
            / (s[n - 1].1.header.stamp.to_secs_f64() - s[n - 6].1.header.stamp.to_secs_f64())
    };
    assert!(
        speed_at_switch > 0.03,
        "hand moving at the switch: {speed_at_switch:.3} m/s"
    );
    let goal = [0.5, 0.078, 0.7];
    println!("{mode}: new plan sent at {:.3}", now_secs());
    r.plans.publish(plan(goal, 3.0, sec + 1)).unwrap();
    wait_for(60.0, "the second plan to end", || {
        failed_or_done(&r.status, sec + 1).is_some()
    })
    .await;
    let end = failed_or_done(&r.status, sec + 1).unwrap();
    assert_eq!(end.state, ExecutionStatus::DONE, "{}", end.reason);
    tokio::time::sleep(Duration::from_millis(300)).await;
    let states = r.states.lock().unwrap().clone();
    let err = (hand(&kin, &states.last().unwrap().1) - Vector3::from(goal)).norm();
    // the first plan never finished: it was replaced
    assert!(failed_or_done(&r.status, sec).is_none());
    let (peak, jump) = check_motion(&states, 0.1, 0.15 * 1.1);
    println!(
        "{mode}: switched at {speed_at_switch:.3} m/s; final hand error {:.2} mm, peak hand speed {peak:.3} m/s, largest velocity change per joint state {:.1} % of the limit; {} arm commands",
        err * 1e3,
        jump * 100.0,
        r.arm.lock().unwrap().len()
    );
    assert!(
        err < 0.01,
        "hand {:.1} mm from the hand-over position",
        err * 1e3
    );
    r.robot.abort();
    r.exec.abort();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_new_plan_mid_motion_changes_course_smoothly() {
    replan_mid_motion(11, "trajectory", 2101).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_new_plan_mid_motion_changes_course_smoothly_when_streaming() {
    replan_mid_motion(14, "stream", 2401).await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn streaming_to_a_realistic_robot_reaches_the_handover_point() {
    let r = rig(
        private_domain(13),
        &[
            "command_latency:=0.02",
            "tracking_lag:=0.03",
            "joint_state_noise:=0.0005",
            "joint_state_drop_rate:=0.05",
        ],
        &[
            "context_timeout:=0.0",
            "command_mode:=stream",
            "use_robot_description:=true",
        ],
    )
    .await;
    let kin = HsrKinematics::default_model();
    let goal = [0.5, 0.078, 0.7];
    r.plans.publish(plan(goal, 3.0, 2301)).unwrap();
    wait_for(60.0, "the plan to end", || {
        failed_or_done(&r.status, 2301).is_some()
    })
    .await;
    let end = failed_or_done(&r.status, 2301).unwrap();
    assert_eq!(end.state, ExecutionStatus::DONE, "{}", end.reason);
    tokio::time::sleep(Duration::from_millis(500)).await;
    let states = r.states.lock().unwrap().clone();
    // the noise is 0.5 mrad: average the last 20 states
    let tail = &states[states.len() - 20..];
    let mean = tail
        .iter()
        .map(|(_, js)| hand(&kin, js))
        .sum::<Vector3<f64>>()
        / tail.len() as f64;
    let err = (mean - Vector3::from(goal)).norm();
    let arm = r.arm.lock().unwrap();
    let spans: Vec<f64> = arm
        .iter()
        .map(|(_, m)| {
            // up to the horizon, plus one point beyond it (the plan's final point may lie
            // further out)
            let n = m.points.len();
            m.points[n.saturating_sub(2)].time_from_start.to_secs_f64()
                - m.points[0].time_from_start.to_secs_f64()
        })
        .collect();
    println!(
        "stream: {} commands, longest {:.2} s; final hand error {:.2} mm",
        arm.len(),
        spans.iter().cloned().fold(0.0, f64::max),
        err * 1e3
    );
    assert!(arm.len() > 10, "the horizon was re-sent");
    assert!(
        spans.iter().all(|s| *s <= 0.5 + 0.05),
        "windows reach ~0.5 s ahead"
    );
    assert!(
        err < 0.01,
        "hand {:.1} mm from the hand-over position",
        err * 1e3
    );
    drop(arm);
    r.robot.abort();
    r.exec.abort();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn follow_joint_trajectory_actions_execute_a_handover() {
    let dds = private_domain(15);
    let r = rig(
        dds,
        &[],
        &["context_timeout:=0.0", "command_interface:=action"],
    )
    .await;
    // The fake HSR's action server rejects a goal naming an unknown joint.
    let (mut t, _): (RosNode, NoParams) =
        RosNode::start("action_test", &RosArgs::default(), &dds).unwrap();
    let client = t
        .action_client::<FollowJointTrajectory>(
            "/arm_trajectory_controller/follow_joint_trajectory",
            ros2_client::ServiceMapping::Enhanced,
        )
        .unwrap();
    // (a request sent before discovery matched the server would be lost)
    tokio::time::sleep(Duration::from_millis(2000)).await;
    let mut bad = JointTrajectory {
        joint_names: vec!["elbow_joint".into()],
        ..Default::default()
    };
    bad.points.push(hsr_handover_nodes::convert::point_msg(
        0.5,
        vec![0.3],
        vec![],
    ));
    let (_, resp) = tokio::time::timeout(
        Duration::from_secs(20),
        client.async_send_goal(FollowJointTrajectoryGoal {
            trajectory: bad,
            ..Default::default()
        }),
    )
    .await
    .expect("goal response")
    .expect("goal sent");
    assert!(!resp.accepted, "a goal with an unknown joint is rejected");
    // ... and executes a valid one, with feedback and a SUCCESSFUL result
    let small = JointTrajectory {
        joint_names: ARM_JOINTS.iter().map(|s| s.to_string()).collect(),
        points: vec![hsr_handover_nodes::convert::point_msg(
            0.5,
            vec![0.06, -0.7, 0.0, -0.87, 0.0],
            vec![0.0; 5],
        )],
        ..Default::default()
    };
    let (goal_id, resp) = client
        .async_send_goal(FollowJointTrajectoryGoal {
            trajectory: small,
            ..Default::default()
        })
        .await
        .expect("goal sent");
    assert!(resp.accepted);
    let feedback = tokio::time::timeout(
        Duration::from_secs(5),
        pin!(client.feedback_stream(goal_id)).next(),
    )
    .await
    .expect("feedback while the goal runs")
    .expect("a feedback message")
    .expect("decodes");
    assert_eq!(feedback.joint_names.len(), 5);
    let (status, result) = tokio::time::timeout(
        Duration::from_secs(10),
        client.async_request_result(goal_id),
    )
    .await
    .expect("a result")
    .expect("result received");
    assert_eq!(status, ros2_client::action::GoalStatusEnum::Succeeded);
    assert!(result.is_success(), "{result:?}");
    tokio::time::sleep(Duration::from_millis(500)).await;

    // The executor sends its plan as a goal; the hand ends at the hand-over position.
    let kin = HsrKinematics::default_model();
    let goal = [0.5, 0.078, 0.7];
    r.plans.publish(plan(goal, 3.0, 2501)).unwrap();
    wait_for(60.0, "the plan to end", || {
        failed_or_done(&r.status, 2501).is_some()
    })
    .await;
    let end = failed_or_done(&r.status, 2501).unwrap();
    assert_eq!(end.state, ExecutionStatus::DONE, "{}", end.reason);
    tokio::time::sleep(Duration::from_millis(300)).await;
    let states = r.states.lock().unwrap().clone();
    let err = (hand(&kin, &states.last().unwrap().1) - Vector3::from(goal)).norm();
    println!("action: final hand error {:.2} mm", err * 1e3);
    assert!(
        err < 0.01,
        "hand {:.1} mm from the hand-over position",
        err * 1e3
    );
    assert!(
        r.arm.lock().unwrap().is_empty(),
        "nothing was sent on the joint_trajectory topic"
    );
    check_motion(&states, 0.1, 0.15 * 1.1);
    r.robot.abort();
    r.exec.abort();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_plan_that_moves_the_base_is_refused_without_odometry() {
    // the executor listens for odometry where nobody publishes it
    let r = rig(
        private_domain(16),
        &[],
        &[
            "context_timeout:=0.0",
            "-r /omni_base_controller/wheel_odom:=/nowhere/wheel_odom",
        ],
    )
    .await;
    // lying receiver: 0.7 m out needs the base
    r.plans.publish(plan([0.7, 0.078, 0.7], 3.0, 2601)).unwrap();
    wait_for(20.0, "a refusal", || {
        failed_or_done(&r.status, 2601).is_some()
    })
    .await;
    let end = failed_or_done(&r.status, 2601).unwrap();
    assert_eq!(end.state, ExecutionStatus::FAILED);
    assert!(end.reason.contains("odometry"), "{}", end.reason);
    assert!(r.arm.lock().unwrap().is_empty(), "nothing was commanded");
    // an arm-only hand-over still works
    r.plans
        .publish(plan([0.45, 0.078, 0.9], 3.0, 2602))
        .unwrap();
    wait_for(60.0, "the arm-only plan to end", || {
        failed_or_done(&r.status, 2602).is_some()
    })
    .await;
    let end = failed_or_done(&r.status, 2602).unwrap();
    assert_eq!(end.state, ExecutionStatus::DONE, "{}", end.reason);
    r.robot.abort();
    r.exec.abort();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_plan_right_after_a_cancel_starts_from_the_stopping_motion() {
    let r = rig(private_domain(17), &[], &["context_timeout:=0.0"]).await;
    let kin = HsrKinematics::default_model();
    r.plans
        .publish(plan([0.42, 0.078, 1.0], 3.0, 2701))
        .unwrap();
    wait_for(10.0, "MOVING", || {
        status_of(&r.status, 2701, ExecutionStatus::MOVING).is_some()
    })
    .await;
    tokio::time::sleep(Duration::from_millis(2000)).await;
    r.cancel
        .publish(StringMsg {
            data: "test".into(),
        })
        .unwrap();
    // while the arm still decelerates
    tokio::time::sleep(Duration::from_millis(60)).await;
    let goal = [0.5, 0.078, 0.7];
    r.plans.publish(plan(goal, 3.0, 2702)).unwrap();
    wait_for(60.0, "the new plan to end", || {
        failed_or_done(&r.status, 2702).is_some()
    })
    .await;
    let end = failed_or_done(&r.status, 2702).unwrap();
    assert_eq!(end.state, ExecutionStatus::DONE, "{}", end.reason);
    assert!(status_of(&r.status, 2701, ExecutionStatus::HOLDING).is_some());
    tokio::time::sleep(Duration::from_millis(300)).await;
    let states = r.states.lock().unwrap().clone();
    let (_, jump) = check_motion(&states, 0.1, 0.15 * 1.1);
    let err = (hand(&kin, &states.last().unwrap().1) - Vector3::from(goal)).norm();
    println!(
        "cancel then replan: largest velocity change per joint state {:.1} % of the limit, final error {:.2} mm",
        jump * 100.0,
        err * 1e3
    );
    assert!(err < 0.01);
    r.robot.abort();
    r.exec.abort();
}
