//! The executor's monitoring and motion over real DDS with the fake HSR; the test plays the
//! operator (an `ExecuteHandover` goal) and the policy (plans for the goal's task): a killed
//! joint-state stream stops the robot and aborts within the timeout; a cancel on
//! `/handover/cancel` stops it, keeps the object and retreats; a new plan mid-motion
//! changes course without a velocity jump (whole-trajectory and rolling-horizon modes);
//! streaming to a realistic robot (latency, lag, noise, drops, model from
//! `/robot_description`) and the controllers' `follow_joint_trajectory` actions both hand
//! the object over; a plan that needs the base is refused without odometry.

use std::time::Duration;

use hsr_handover::motion::{
    kinematics::{whole_body, HsrKinematics, ARM_JOINTS, DEFAULT_URDF},
    limits,
};
use hsr_handover_msgs::{
    builtin_interfaces::Time,
    control_msgs::{FollowJointTrajectory, FollowJointTrajectoryGoal},
    hsr_handover_msgs::{
        ExecuteHandoverGoal, ExecuteHandoverResult as R, ExecutionStatus, HandoverPlan,
    },
    sensor_msgs::JointState,
    std_msgs::String as StringMsg,
    trajectory_msgs::JointTrajectory,
};
use hsr_handover_nodes::{
    convert::now_secs,
    dmp_executor, fake_hsr,
    ros::{params::NoParams, qos, DdsOptions, RosArgs, RosNode},
};
use hsr_handover_tests::{
    collect, private_domain, result_of, ros_args, straight_plan, wait_for, GoalHandle, Log,
    Operator, RobotLogs,
};
use nalgebra::Vector3;

/// The carry pose the executor retreats to (params/dmp_executor.yaml).
const CARRY: [f64; 5] = [0.05, -0.7, 0.0, -0.87, 0.0];

struct Rig {
    robot: tokio::task::JoinHandle<Result<(), hsr_handover_nodes::NodeError>>,
    exec: tokio::task::JoinHandle<Result<(), hsr_handover_nodes::NodeError>>,
    _node: RosNode,
    operator: Operator,
    plans: ros2_client::Publisher<HandoverPlan>,
    cancel: ros2_client::Publisher<StringMsg>,
    status: Log<ExecutionStatus>,
    states: Log<JointState>,
    arm: Log<JointTrajectory>,
    gripper: Log<JointTrajectory>,
    object: Log<StringMsg>,
}

/// The fake HSR's receiver stands at the training receiver and takes the object unless the
/// robot parameters say otherwise; the executor ignores the receiver context (nobody
/// publishes one here).
async fn rig(dds: DdsOptions, robot_params: &[&str], exec_params: &[&str]) -> Rig {
    let mut rp = vec!["receiver.position:=[1.0, 0.078]"];
    rp.extend_from_slice(robot_params);
    // the test node plays the policy
    let mut ep = vec![
        "context_timeout:=0.0",
        "pull_timeout:=3.0",
        "plan_source:=/executor_test",
    ];
    ep.extend_from_slice(exec_params);
    let robot = tokio::spawn(fake_hsr::run(ros_args(&rp), dds.clone()));
    let exec = tokio::spawn(dmp_executor::run(ros_args(&ep), dds.clone()));
    let (mut t, _): (RosNode, NoParams) =
        RosNode::start("executor_test", &RosArgs::default(), &dds).unwrap();
    let plans = t.publisher("/handover/plan", qos::reliable(10)).unwrap();
    let cancel = t.publisher("/handover/cancel", qos::reliable(10)).unwrap();
    let status = collect(
        t.subscription("/handover/status", qos::reliable(10))
            .unwrap(),
    );
    let RobotLogs {
        states,
        arm,
        gripper,
        object,
    } = RobotLogs::new(&mut t);
    let operator = Operator::new(&mut t);
    // joint states reach the test (and so, after discovery, the executor)
    wait_for(20.0, "joint states", || !states.lock().unwrap().is_empty()).await;
    tokio::time::sleep(Duration::from_millis(1500)).await;
    Rig {
        robot,
        exec,
        _node: t,
        operator,
        plans,
        cancel,
        status,
        states,
        arm,
        gripper,
        object,
    }
}

impl Rig {
    /// Sends a goal and returns it with its task id.
    async fn goal(&self) -> (GoalHandle, String) {
        let h = self.operator.send(ExecuteHandoverGoal::default());
        let id = self.operator.task_id().await;
        (h, id)
    }

    /// Publishes a straight plan to `goal` for task `id`, stamped `sec`.
    fn plan(&self, id: &str, goal: [f64; 3], tau: f64, sec: i32) {
        let mut p = straight_plan(goal, tau, Time { sec, nanosec: 0 });
        p.task_id = id.to_string();
        self.plans.publish(p).unwrap();
    }

    /// Publishes a straight plan stamped `sec` for task `id`, waits until it moves, and
    /// for the goal's end: the receiver takes it or not (nothing else).
    async fn run_to_the_end(&self, h: GoalHandle, id: &str, sec: i32) {
        self.plan(id, [0.45, 0.078, 0.95], 3.0, sec);
        wait_for(10.0, "MOVING", || {
            status_of(&self.status, sec, ExecutionStatus::MOVING).is_some()
        })
        .await;
        let result = result_of(h, 60.0).await;
        assert!(
            [R::HANDED_OVER, R::NOT_TAKEN].contains(&result.outcome),
            "{}",
            result.reason
        );
    }

    fn object_states(&self) -> Vec<String> {
        self.object
            .lock()
            .unwrap()
            .iter()
            .map(|(_, s)| s.data.clone())
            .collect()
    }

    fn stop(self) {
        self.robot.abort();
        self.exec.abort();
    }
}

fn status_of(log: &Log<ExecutionStatus>, sec: i32, state: u8) -> Option<(f64, ExecutionStatus)> {
    log.lock()
        .unwrap()
        .iter()
        .find(|(_, s)| s.plan_stamp.sec == sec && s.state == state)
        .cloned()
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
    let stamps: Vec<(f64, Vector3<f64>)> = states
        .iter()
        .map(|(_, js)| (js.header.stamp.to_secs_f64(), hand(&kin, js)))
        .collect();
    let mut peak: f64 = 0.0;
    for (i, (t0, p0)) in stamps.iter().enumerate() {
        if let Some((t1, p1)) = stamps[i..].iter().find(|(t, _)| t - t0 >= 0.05) {
            peak = peak.max((p1 - p0).norm() / (t1 - t0));
        }
    }
    assert!(peak <= speed, "hand speed {peak:.3} m/s above {speed:.3}");
    (peak, worst_jump)
}

/// The arm ended at the carry pose (within 5 mm / 5 mrad).
fn at_carry(states: &Log<JointState>) {
    let s = states.lock().unwrap();
    let arm = arm_of(&s.last().unwrap().1);
    for (a, c) in arm.iter().zip(CARRY) {
        assert!(
            (a - c).abs() < 5e-3,
            "arm {arm:?} not at the carry pose {CARRY:?}"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn killing_the_joint_state_stream_stops_the_robot_and_aborts_within_the_timeout() {
    let r = rig(private_domain(10), &[], &[]).await;
    let (h, id) = r.goal().await;
    r.plan(&id, [0.45, 0.078, 0.95], 3.0, 2001);
    wait_for(10.0, "MOVING", || {
        status_of(&r.status, 2001, ExecutionStatus::MOVING).is_some()
    })
    .await;
    tokio::time::sleep(Duration::from_millis(800)).await;
    r.robot.abort();
    let result = result_of(h, 10.0).await;
    let t_end = now_secs();
    let t_last = r.states.lock().unwrap().last().unwrap().0;
    println!(
        "ABORTED {:.0} ms after the last joint state: {}",
        (t_end - t_last) * 1e3,
        result.reason
    );
    assert_eq!(result.outcome, R::ABORTED, "{}", result.reason);
    assert!(result.reason.contains("stale"), "{}", result.reason);
    // 200 ms timeout + one 50 ms monitor period + the result's way back, on a loaded machine
    assert!(
        t_end - t_last <= 0.2 + 0.05 + 0.5,
        "{:.3} s",
        t_end - t_last
    );
    // ... and a stop (one point at rest) was commanded
    let arm = r.arm.lock().unwrap();
    let last = &arm.last().unwrap().1;
    assert_eq!(last.points.len(), 1, "a stop is one point");
    assert!(last.points[0].velocities.iter().all(|v| *v == 0.0));
    drop(arm);
    r.exec.abort();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_cancel_on_the_topic_stops_keeps_the_object_and_retreats() {
    let r = rig(private_domain(12), &[], &[]).await;
    let (h, id) = r.goal().await;
    r.plan(&id, [0.45, 0.078, 0.95], 3.0, 2201);
    wait_for(10.0, "MOVING", || {
        status_of(&r.status, 2201, ExecutionStatus::MOVING).is_some()
    })
    .await;
    tokio::time::sleep(Duration::from_millis(800)).await;
    let n_cmds = r.arm.lock().unwrap().len();
    r.cancel
        .publish(StringMsg {
            data: "operator".into(),
        })
        .unwrap();
    let result = result_of(h, 30.0).await;
    assert_eq!(result.outcome, R::CANCELED, "{}", result.reason);
    assert!(
        result.reason.contains("canceled (operator)"),
        "{}",
        result.reason
    );
    {
        let arm = r.arm.lock().unwrap();
        // first a stop (one point at rest); a streamed window of the approach may have been
        // in flight when the log was read: at most one before the stop
        let after: Vec<usize> = arm[n_cmds..].iter().map(|c| c.1.points.len()).collect();
        let stop = after.iter().position(|&k| k == 1);
        assert!(stop.is_some_and(|i| i <= 1), "first a stop: {after:?}");
        assert!(after.len() > stop.unwrap() + 1, "then the retreat");
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    at_carry(&r.states);
    assert!(
        r.gripper.lock().unwrap().is_empty(),
        "the gripper never opened"
    );
    // kept: in the gripper (the simulated person may hold on to it: it was within reach)
    assert!(r
        .object_states()
        .last()
        .is_some_and(|s| s == "in_gripper" || s == "held_by_both"));
    let states = r.states.lock().unwrap().clone();
    check_motion(&states, 0.15, 0.35 * 1.1);
    r.stop();
}

async fn replan_mid_motion(offset: u16, mode: &str, sec: i32) {
    let mode_param = format!("command_mode:={mode}");
    let r = rig(
        private_domain(offset),
        &["receiver.behaviour:=never_pulls"],
        &[&mode_param],
    )
    .await;
    let kin = HsrKinematics::default_model();
    let (h, id) = r.goal().await;
    r.plan(&id, [0.42, 0.078, 1.0], 3.0, sec);
    wait_for(10.0, "MOVING", || {
        status_of(&r.status, sec, ExecutionStatus::MOVING).is_some()
    })
    .await;
    tokio::time::sleep(Duration::from_millis(700)).await;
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
    r.plan(&id, goal, 3.0, sec + 1);
    wait_for(30.0, "the second plan to arrive", || {
        status_of(&r.status, sec + 1, ExecutionStatus::DONE).is_some()
    })
    .await;
    let states = r.states.lock().unwrap().clone();
    let err = (hand(&kin, &states.last().unwrap().1) - Vector3::from(goal)).norm();
    // the first plan never finished: it was replaced
    assert!(status_of(&r.status, sec, ExecutionStatus::DONE).is_none());
    let (peak, jump) = check_motion(&states, 0.15, 0.35 * 1.1);
    println!(
        "{mode}: switched at {speed_at_switch:.3} m/s; hand {:.2} mm from the point, peak hand speed {peak:.3} m/s, largest velocity change per joint state {:.1} % of the limit; {} arm commands",
        err * 1e3,
        jump * 100.0,
        r.arm.lock().unwrap().len()
    );
    assert!(
        err < 0.02,
        "hand {:.1} mm from the hand-over position",
        err * 1e3
    );
    // nobody pulls: presented, then back with the object
    let result = result_of(h, 40.0).await;
    assert_eq!(result.outcome, R::NOT_TAKEN, "{}", result.reason);
    r.stop();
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
async fn streaming_to_a_realistic_robot_hands_the_object_over() {
    let r = rig(
        private_domain(13),
        &[
            "command_latency:=0.02",
            "tracking_lag:=0.03",
            "joint_state_noise:=0.0005",
            "joint_state_drop_rate:=0.05",
        ],
        &["command_mode:=stream", "use_robot_description:=true"],
    )
    .await;
    let (h, id) = r.goal().await;
    r.plan(&id, [0.5, 0.078, 0.7], 3.0, 2301);
    let result = result_of(h, 60.0).await;
    assert_eq!(result.outcome, R::HANDED_OVER, "{}", result.reason);
    let arm = r.arm.lock().unwrap();
    let spans: Vec<f64> = arm
        .iter()
        .filter(|(_, m)| m.points.len() > 1)
        .map(|(_, m)| {
            // up to the horizon, plus one point beyond it (the plan's final point may lie
            // further out)
            let n = m.points.len();
            m.points[n.saturating_sub(2)].time_from_start.to_secs_f64()
                - m.points[0].time_from_start.to_secs_f64()
        })
        .collect();
    println!(
        "stream: {} commands, longest window {:.2} s; approach {:.2} s, release {:.0} ms after the pull",
        arm.len(),
        spans.iter().cloned().fold(0.0, f64::max),
        result.approach_time,
        result.release_delay * 1e3
    );
    assert!(arm.len() > 10, "the horizon was re-sent");
    assert!(
        spans.iter().all(|s| *s <= 0.5 + 0.05),
        "windows reach ~0.5 s ahead"
    );
    assert!(r.object_states().contains(&"taken".to_string()));
    drop(arm);
    r.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn follow_joint_trajectory_actions_execute_a_handover() {
    let dds = private_domain(15);
    let r = rig(dds.clone(), &[], &["command_interface:=action"]).await;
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

    // The executor sends the plan, the gripper and the retreat as goals.
    let (h, id) = r.goal().await;
    r.plan(&id, [0.5, 0.078, 0.7], 3.0, 2501);
    let result = result_of(h, 60.0).await;
    assert_eq!(result.outcome, R::HANDED_OVER, "{}", result.reason);
    assert!(
        r.arm.lock().unwrap().is_empty(),
        "nothing on the arm's joint_trajectory topic"
    );
    assert!(r.gripper.lock().unwrap().is_empty(), "nor on the gripper's");
    assert!(r.object_states().contains(&"taken".to_string()));
    tokio::time::sleep(Duration::from_millis(300)).await;
    at_carry(&r.states);
    let states = r.states.lock().unwrap().clone();
    check_motion(&states, 0.15, 0.35 * 1.1);
    r.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_plan_that_moves_the_base_is_refused_without_odometry() {
    // the executor listens for odometry where nobody publishes it
    let r = rig(
        private_domain(16),
        &[],
        &["-r /omni_base_controller/wheel_odom:=/nowhere/wheel_odom"],
    )
    .await;
    let (h, id) = r.goal().await;
    // lying receiver: 0.7 m out needs the base
    r.plan(&id, [0.7, 0.078, 0.7], 3.0, 2601);
    let result = result_of(h, 20.0).await;
    assert_eq!(result.outcome, R::REFUSED, "{}", result.reason);
    assert!(result.reason.contains("odometry"), "{}", result.reason);
    assert!(r.arm.lock().unwrap().is_empty(), "nothing was commanded");
    // an arm-only hand-over still works
    let (h, id) = r.goal().await;
    r.plan(&id, [0.45, 0.078, 0.9], 3.0, 2602);
    let result = result_of(h, 60.0).await;
    assert_eq!(result.outcome, R::HANDED_OVER, "{}", result.reason);
    r.stop();
}

/// Plans are executed only from `plan_source` (here the test node): another node's plan for
/// the running task moves nothing, the right node's next plan runs.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_plan_from_another_node_is_ignored() {
    let dds = private_domain(17);
    let r = rig(dds.clone(), &[], &[]).await;
    let (mut other, _): (RosNode, NoParams) =
        RosNode::start("intruder", &RosArgs::default(), &dds).unwrap();
    let theirs = other
        .publisher::<HandoverPlan>("/handover/plan", qos::reliable(10))
        .unwrap();
    let (h, id) = r.goal().await;
    // their plan reaches the executor (they have matched it) for the running task
    wait_for(10.0, "the intruder to match the executor", || {
        other.node.subscription_count("/handover/plan") > 0
    })
    .await;
    let mut p = straight_plan(
        [0.45, 0.078, 0.95],
        3.0,
        Time {
            sec: 2401,
            nanosec: 0,
        },
    );
    p.task_id = id.clone();
    for _ in 0..3 {
        theirs.publish(p.clone()).unwrap();
        tokio::time::sleep(Duration::from_millis(500)).await;
    }
    tokio::time::sleep(Duration::from_millis(1000)).await;
    assert!(
        r.arm.lock().unwrap().is_empty(),
        "another node's plan moved the arm"
    );
    assert!(r
        .status
        .lock()
        .unwrap()
        .iter()
        .all(|(_, s)| s.plan_stamp.sec != 2401));
    r.run_to_the_end(h, &id, 2402).await;
    r.stop();
}

/// On simulated time (`use_sim_time` on the fake HSR and the executor, `/clock` from the
/// test at real rate), `/clock` jumps back 5 s mid-motion, as when a bag is played again
/// (or ahead 5 s): the executor stops the arm smoothly where it is and ends the goal
/// ABORTED with the reason; the next goal runs on the new clock.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_clock_jumping_back_stops_the_arm_and_the_next_goal_runs() {
    clock_jump(18, -5_000, "clock jumped back").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_clock_jumping_ahead_stops_the_arm_and_the_next_goal_runs() {
    clock_jump(19, 5_000, "clock jumped ahead").await;
}

async fn clock_jump(offset: u16, jump_ms: i64, says: &str) {
    use hsr_handover_msgs::rosgraph_msgs::Clock;
    use std::sync::{
        atomic::{AtomicI64, Ordering},
        Arc,
    };
    let dds = private_domain(offset);
    // sim time in ms: starts at 1000 s, advances at real rate
    let sim_ms = Arc::new(AtomicI64::new(1_000_000));
    {
        let (mut n, _): (RosNode, NoParams) =
            RosNode::start("clock", &RosArgs::default(), &dds).unwrap();
        let clock = n.publisher::<Clock>("/clock", qos::clock()).unwrap();
        let ms = sim_ms.clone();
        tokio::spawn(async move {
            let _n = n;
            loop {
                let t = ms.fetch_add(5, Ordering::SeqCst) + 5;
                let _ = clock.publish(Clock {
                    clock: Time::from_secs_f64(t as f64 * 1e-3),
                });
                tokio::time::sleep(Duration::from_millis(5)).await;
            }
        });
    }
    let r = rig(dds, &["use_sim_time:=true"], &["use_sim_time:=true"]).await;
    let (h, id) = r.goal().await;
    r.plan(&id, [0.45, 0.078, 0.95], 3.0, 2501);
    wait_for(10.0, "MOVING", || {
        status_of(&r.status, 2501, ExecutionStatus::MOVING).is_some()
    })
    .await;
    tokio::time::sleep(Duration::from_millis(1000)).await;
    sim_ms.fetch_add(jump_ms, Ordering::SeqCst);
    let result = result_of(h, 30.0).await;
    assert_eq!(result.outcome, R::ABORTED, "{}", result.reason);
    assert!(result.reason.contains(says), "{}", result.reason);
    tokio::time::sleep(Duration::from_millis(500)).await;
    {
        // the stop is smooth: joint speeds within the limits, no velocity jumps beyond the
        // stop's deceleration (joint states are stamped on the jumping clock: check the
        // ones after the jump apart)
        let states = r.states.lock().unwrap().clone();
        let jump = states
            .windows(2)
            .position(|w| {
                (w[1].1.header.stamp.to_secs_f64() - w[0].1.header.stamp.to_secs_f64()).abs() > 1.0
            })
            .expect("the joint states' stamps jump");
        check_motion(&states[..=jump], 0.15, 0.35 * 1.1);
        check_motion(&states[jump + 1..], 0.15, 0.35 * 1.1);
    }
    // the next goal runs on the new clock
    let (h, id) = r.goal().await;
    r.run_to_the_end(h, &id, 2502).await;
    r.stop();
}
