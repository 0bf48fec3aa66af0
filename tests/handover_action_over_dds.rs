//! Every outcome of the `ExecuteHandover` action over real DDS: the fake HSR (with its
//! simulated receiver), `dmp_executor` and `handover_policy` as separate participants on a
//! private loopback domain, the test as the operator (an action client built from the
//! `.action` definition) and as perception (it publishes the receiver context). Arm,
//! gripper and object state are checked for each: handed over, no receiver, receiver lost
//! mid-approach, not taken, canceled, an early grab, a bump; a second goal is rejected and
//! nothing moves toward the receiver without a goal.

use std::{
    sync::{
        atomic::{AtomicU8, Ordering},
        Arc,
    },
    time::Duration,
};

use hsr_handover::motion::kinematics::ARM_JOINTS;
use hsr_handover_msgs::{
    geometry_msgs::Point,
    hsr_handover_msgs::{
        ExecuteHandoverFeedback as F, ExecuteHandoverGoal, ExecuteHandoverResult as R,
        ReceiverContext,
    },
    sensor_msgs::JointState,
    std_msgs::{Header, String as StringMsg},
    trajectory_msgs::JointTrajectory,
};
use hsr_handover_nodes::{
    convert::stamp_now,
    dmp_executor, fake_hsr, handover_policy,
    ros::{params::NoParams, qos, DdsOptions, RosArgs, RosNode},
};
use hsr_handover_tests::{private_domain, result_of, ros_args, wait_for, Log, Operator, RobotLogs};

const CARRY: [f64; 5] = [0.05, -0.7, 0.0, -0.87, 0.0];

struct Rig {
    nodes: Vec<tokio::task::JoinHandle<Result<(), hsr_handover_nodes::NodeError>>>,
    _node: RosNode,
    operator: Operator,
    /// The posture perception reports (POSTURE_* constant; 0 = unknown).
    posture: Arc<AtomicU8>,
    states: Log<JointState>,
    arm: Log<JointTrajectory>,
    gripper: Log<JointTrajectory>,
    object: Log<StringMsg>,
}

async fn rig(dds: DdsOptions, behaviour: &str, exec_params: &[&str]) -> Rig {
    let b = format!("receiver.behaviour:={behaviour}");
    let robot = tokio::spawn(fake_hsr::run(
        ros_args(&["receiver.position:=[1.0, 0.078]", &b]),
        dds.clone(),
    ));
    let exec = tokio::spawn(dmp_executor::run(ros_args(exec_params), dds.clone()));
    let policy = tokio::spawn(handover_policy::run(ros_args(&[]), dds.clone()));
    let (mut t, _): (RosNode, NoParams) =
        RosNode::start("handover_test", &RosArgs::default(), &dds).unwrap();
    let contexts = t
        .publisher::<ReceiverContext>("/handover/receiver_context", qos::reliable(10))
        .unwrap();
    let RobotLogs {
        states,
        arm,
        gripper,
        object,
    } = RobotLogs::new(&mut t);
    let operator = Operator::new(&mut t);
    // perception: a receiver at the training position, 10 Hz
    let posture = Arc::new(AtomicU8::new(ReceiverContext::POSTURE_STANDING));
    let p = posture.clone();
    tokio::spawn(async move {
        loop {
            let posture = p.load(Ordering::SeqCst);
            let _ = contexts.publish(ReceiverContext {
                header: Header::new("base_footprint", stamp_now()),
                posture,
                confidence: if posture == 0 { 0.0 } else { 1.0 },
                receiver_position: Point {
                    x: 1.0,
                    y: 0.078,
                    z: 0.9,
                },
                ..Default::default()
            });
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    });
    wait_for(20.0, "joint states", || !states.lock().unwrap().is_empty()).await;
    tokio::time::sleep(Duration::from_millis(1500)).await;
    Rig {
        nodes: vec![robot, exec, policy],
        _node: t,
        operator,
        posture,
        states,
        arm,
        gripper,
        object,
    }
}

impl Rig {
    fn object_states(&self) -> Vec<String> {
        self.object
            .lock()
            .unwrap()
            .iter()
            .map(|(_, s)| s.data.clone())
            .collect()
    }
    fn arm_now(&self) -> [f64; 5] {
        let s = self.states.lock().unwrap();
        let js = &s.last().unwrap().1;
        std::array::from_fn(|i| js.position_of(ARM_JOINTS[i]).unwrap())
    }
    fn at_carry(&self) {
        let arm = self.arm_now();
        for (a, c) in arm.iter().zip(CARRY) {
            assert!(
                (a - c).abs() < 5e-3,
                "arm {arm:?} is not at the carry pose {CARRY:?}"
            );
        }
    }
    /// The gripper was commanded open (to the URDF's 1.24 rad) at most once.
    fn gripper_opened(&self) -> bool {
        let g = self.gripper.lock().unwrap();
        assert!(g.len() <= 1, "one gripper command at most: {}", g.len());
        g.iter().any(|(_, m)| {
            m.points
                .last()
                .is_some_and(|p| (p.positions[0] - 1.24).abs() < 1e-9)
        })
    }
    fn stop(self) {
        for n in self.nodes {
            n.abort();
        }
    }
}

fn goal(receiver_timeout: f64, pull_timeout: f64) -> ExecuteHandoverGoal {
    ExecuteHandoverGoal {
        receiver_timeout,
        pull_timeout,
        ..Default::default()
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_receiver_who_pulls_gets_the_object() {
    let r = rig(private_domain(30), "takes", &[]).await;
    let phases = Arc::new(std::sync::Mutex::new(Vec::<u8>::new()));
    let ph = phases.clone();
    let client = r.operator.client.clone();
    let result = tokio::time::timeout(
        Duration::from_secs(60),
        client.execute(
            goal(0.0, 0.0),
            move |f| {
                let mut p = ph.lock().unwrap();
                if p.last() != Some(&f.phase) {
                    p.push(f.phase);
                }
            },
            Duration::from_secs(20),
            Duration::from_secs(60),
        ),
    )
    .await
    .expect("a result in time")
    .expect("a result");
    println!(
        "{}: approach {:.2} s, pull to release {:.0} ms, total {:.2} s, point ({:.3}, {:.3}, {:.3})",
        R::outcome_name(result.outcome),
        result.approach_time,
        result.release_delay * 1e3,
        result.total_time,
        result.handover_point.x,
        result.handover_point.y,
        result.handover_point.z
    );
    assert_eq!(result.outcome, R::HANDED_OVER, "{}", result.reason);
    assert_eq!(result.posture, ReceiverContext::POSTURE_STANDING);
    assert!(result.approach_time <= 3.5, "{}", result.approach_time);
    assert!(
        (0.0..=0.3).contains(&result.release_delay),
        "{}",
        result.release_delay
    );
    assert!(
        (result.handover_point.z - 1.0).abs() < 0.02,
        "{:?}",
        result.handover_point
    );
    assert_eq!(
        *phases.lock().unwrap(),
        [
            F::WAITING_FOR_RECEIVER,
            F::APPROACHING,
            F::PRESENTING,
            F::RELEASING,
            F::RETRACTING
        ],
        "feedback went through every phase in order"
    );
    assert!(r.gripper_opened());
    let objects = r.object_states();
    assert!(
        objects.contains(&"taken".into()) && !objects.contains(&"fell".into()),
        "{objects:?}"
    );
    tokio::time::sleep(Duration::from_millis(300)).await;
    r.at_carry();
    r.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn nobody_there_means_no_receiver_and_no_motion() {
    let r = rig(private_domain(31), "takes", &[]).await;
    r.posture.store(0, Ordering::SeqCst);
    tokio::time::sleep(Duration::from_millis(300)).await;
    let result = result_of(r.operator.send(goal(2.0, 0.0)), 20.0).await;
    assert_eq!(result.outcome, R::NO_RECEIVER, "{}", result.reason);
    assert!(result.approach_time.is_nan());
    assert!(r.arm.lock().unwrap().is_empty(), "the arm never moved");
    assert!(!r.gripper_opened());
    r.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_receiver_lost_mid_approach_keeps_the_object() {
    let r = rig(private_domain(32), "takes", &[]).await;
    let h = r.operator.send(goal(0.0, 0.0));
    wait_for(20.0, "the approach", || !r.arm.lock().unwrap().is_empty()).await;
    tokio::time::sleep(Duration::from_millis(800)).await;
    r.posture.store(0, Ordering::SeqCst);
    let result = result_of(h, 30.0).await;
    assert_eq!(result.outcome, R::RECEIVER_LOST, "{}", result.reason);
    assert!(!r.gripper_opened());
    // kept: in the gripper (the simulated person, still standing there, may hold on to it)
    assert!(r
        .object_states()
        .last()
        .is_some_and(|s| s == "in_gripper" || s == "held_by_both"));
    tokio::time::sleep(Duration::from_millis(300)).await;
    r.at_carry();
    r.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn presented_but_not_taken_comes_back() {
    let r = rig(private_domain(33), "never_pulls", &[]).await;
    let result = result_of(r.operator.send(goal(0.0, 2.0)), 40.0).await;
    assert_eq!(result.outcome, R::NOT_TAKEN, "{}", result.reason);
    assert!(result.approach_time.is_finite(), "it was presented");
    assert!(!r.gripper_opened());
    assert_eq!(
        r.object_states().last().map(String::as_str),
        Some("in_gripper")
    );
    tokio::time::sleep(Duration::from_millis(300)).await;
    r.at_carry();
    r.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_canceled_goal_stops_keeps_the_object_and_retreats() {
    let r = rig(private_domain(34), "takes", &[]).await;
    let h = r.operator.send(goal(0.0, 0.0));
    wait_for(20.0, "the approach", || !r.arm.lock().unwrap().is_empty()).await;
    tokio::time::sleep(Duration::from_millis(600)).await;
    let n = r.arm.lock().unwrap().len();
    r.operator.client.cancel_all().unwrap();
    let result = result_of(h, 30.0).await;
    assert_eq!(result.outcome, R::CANCELED, "{}", result.reason);
    // a stop first (a streamed window of the approach may have been in flight when the
    // log was read: at most one before the stop)
    let after: Vec<usize> = r.arm.lock().unwrap()[n..]
        .iter()
        .map(|c| c.1.points.len())
        .collect();
    let stop = after.iter().position(|&k| k == 1);
    assert!(stop.is_some_and(|i| i <= 1), "a stop first: {after:?}");
    assert!(!r.gripper_opened());
    assert!(r
        .object_states()
        .last()
        .is_some_and(|s| s == "in_gripper" || s == "held_by_both"));
    tokio::time::sleep(Duration::from_millis(300)).await;
    r.at_carry();
    r.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn an_early_grab_during_the_approach_is_released() {
    let r = rig(private_domain(35), "grabs_early", &[]).await;
    let result = result_of(r.operator.send(goal(0.0, 0.0)), 40.0).await;
    assert_eq!(result.outcome, R::HANDED_OVER, "{}", result.reason);
    assert!(
        result.approach_time.is_nan(),
        "released before the hand-over point: {}",
        result.approach_time
    );
    assert!(
        (0.0..=0.3).contains(&result.release_delay),
        "{}",
        result.release_delay
    );
    let objects = r.object_states();
    assert!(
        objects.contains(&"taken".into()) && !objects.contains(&"fell".into()),
        "{objects:?}"
    );
    r.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_bump_is_not_a_pull() {
    let r = rig(private_domain(36), "bumps", &[]).await;
    let result = result_of(r.operator.send(goal(0.0, 0.0)), 40.0).await;
    assert_eq!(result.outcome, R::HANDED_OVER, "{}", result.reason);
    let objects = r.object_states();
    assert!(
        objects.contains(&"taken".into()) && !objects.contains(&"fell".into()),
        "released only on the pull: {objects:?}"
    );
    r.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn without_a_goal_nothing_moves_and_a_second_goal_is_rejected() {
    let r = rig(private_domain(37), "never_pulls", &[]).await;
    // a receiver is there, but nobody asked for a hand-over
    tokio::time::sleep(Duration::from_millis(2500)).await;
    assert!(
        r.arm.lock().unwrap().is_empty(),
        "the arm moved without a goal"
    );
    let first = r.operator.send(goal(0.0, 2.0));
    wait_for(20.0, "the approach", || !r.arm.lock().unwrap().is_empty()).await;
    let second = r
        .operator
        .client
        .execute(
            goal(0.0, 2.0),
            |_| {},
            Duration::from_secs(10),
            Duration::from_secs(10),
        )
        .await;
    assert!(
        matches!(
            second,
            Err(hsr_handover_nodes::handover_client::ClientError::Rejected)
        ),
        "{second:?}"
    );
    let result = result_of(first, 40.0).await;
    assert_eq!(result.outcome, R::NOT_TAKEN, "{}", result.reason);
    r.stop();
}
