//! Bad input over DDS changes nothing: a malformed plan for a running hand-over goal ends
//! it REFUSED with a reason that names the problem (and a FAILED status), a plan out of
//! reach is reported the same way while the goal waits for the receiver to come closer
//! (NO_RECEIVER at its timeout), and no arm command is sent; a malformed goal is refused the same way; a trajectory with an unknown joint is
//! rejected by the fake HSR, which keeps its pose.

use std::pin::pin;

use futures::StreamExt;
use hsr_handover_msgs::hsr_handover_msgs::{ExecuteHandoverGoal, ExecuteHandoverResult as R};
use hsr_handover_msgs::{
    hsr_handover_msgs::{ExecutionStatus, HandoverPlan, ReceiverContext},
    sensor_msgs::JointState,
    trajectory_msgs::JointTrajectory,
};
use hsr_handover_nodes::{
    convert, dmp_executor, fake_hsr,
    ros::{params::NoParams, qos, RosArgs, RosNode},
};
use hsr_handover_tests::{private_domain, result_of, ros_args, straight_plan, within, Operator};

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn malformed_plans_are_refused_and_nothing_is_commanded() {
    let dds = private_domain(2);
    let robot = tokio::spawn(fake_hsr::run(RosArgs::default(), dds.clone()));
    let exec = tokio::spawn(dmp_executor::run(
        ros_args(&["context_timeout:=0.0", "plan_source:=/bad_input_test"]),
        dds.clone(),
    ));
    let (mut t, _): (RosNode, NoParams) =
        RosNode::start("bad_input_test", &RosArgs::default(), &dds).unwrap();
    let plans = t
        .publisher::<HandoverPlan>("/handover/plan", qos::reliable(10))
        .unwrap();
    let status = t
        .subscription::<ExecutionStatus>("/handover/status", qos::reliable(10))
        .unwrap();
    let arm = t
        .subscription::<JointTrajectory>(
            "/arm_trajectory_controller/joint_trajectory",
            qos::reliable(10),
        )
        .unwrap();
    let js = t
        .subscription::<JointState>("/joint_states", qos::reliable(10))
        .unwrap();
    let traj = t
        .publisher::<JointTrajectory>(
            "/arm_trajectory_controller/joint_trajectory",
            qos::reliable(10),
        )
        .unwrap();
    let operator = Operator::new(&mut t);
    let mut js_stream = pin!(js.async_stream());
    let first = within(20.0, "joint states from fake_hsr", js_stream.next())
        .await
        .unwrap()
        .unwrap()
        .0;
    let lift0 = first.position_of("arm_lift_joint").unwrap();
    // The executor must also see the joint states before a plan can be judged on its content.
    tokio::time::sleep(std::time::Duration::from_millis(1000)).await;

    let good = straight_plan([0.4, 0.078, 1.0], 2.0, convert::stamp_now());
    // (plan, a word the reason must contain, the goal's outcome): a plan out of reach is
    // reported and the goal keeps waiting for the receiver to come closer (until its
    // receiver_timeout); a malformed one ends the goal at once.
    let cases: Vec<(HandoverPlan, &str, u8)> = vec![
        (
            HandoverPlan {
                goal: hsr_handover_msgs::geometry_msgs::Point {
                    x: f64::NAN,
                    y: 0.0,
                    z: 1.0,
                },
                ..good.clone()
            },
            "finite",
            R::REFUSED,
        ),
        (
            HandoverPlan {
                weights: vec![0.0; 5],
                ..good.clone()
            },
            "weights",
            R::REFUSED,
        ),
        (
            HandoverPlan {
                goal: hsr_handover_msgs::geometry_msgs::Point {
                    x: 0.4,
                    y: 0.0,
                    z: 3.0,
                },
                ..good.clone()
            },
            "workspace",
            R::NO_RECEIVER,
        ),
        (
            HandoverPlan {
                context: ReceiverContext::default(),
                ..good.clone()
            },
            "unknown",
            R::REFUSED,
        ),
        (
            HandoverPlan {
                tau: -1.0,
                ..good.clone()
            },
            "tau",
            R::REFUSED,
        ),
    ];
    let mut st = pin!(status.async_stream());
    let mut arm_stream = pin!(arm.async_stream());
    for (i, (mut plan, word, outcome)) in cases.into_iter().enumerate() {
        plan.header.stamp = hsr_handover_msgs::builtin_interfaces::Time {
            sec: 1000 + i as i32,
            nanosec: 0,
        };
        let goal = operator.send(ExecuteHandoverGoal {
            receiver_timeout: 2.0,
            ..Default::default()
        });
        plan.task_id = operator.task_id().await;
        plans.publish(plan).unwrap();
        let result = result_of(goal, 20.0).await;
        assert_eq!(result.outcome, outcome, "case {i}: {}", result.reason);
        assert!(
            result.reason.to_lowercase().contains(word),
            "case {i}: result {:?} should mention {word:?}",
            result.reason
        );
        let failed = within(10.0, "a FAILED status", async {
            loop {
                let (s, _) = st.next().await.unwrap().unwrap();
                if s.plan_stamp.sec == 1000 + i as i32 && s.state == ExecutionStatus::FAILED {
                    return s;
                }
            }
        })
        .await;
        assert!(
            failed.reason.to_lowercase().contains(word),
            "case {i}: reason {:?} should mention {word:?}",
            failed.reason
        );
    }
    // A goal out of range is refused with the reason.
    let result = result_of(
        operator.send(ExecuteHandoverGoal {
            fragility: 1.5,
            ..Default::default()
        }),
        20.0,
    )
    .await;
    assert_eq!(result.outcome, R::REFUSED);
    assert!(result.reason.contains("fragility"), "{}", result.reason);
    // No arm command was sent for any of them.
    let sent = tokio::time::timeout(std::time::Duration::from_millis(500), arm_stream.next()).await;
    assert!(
        sent.is_err(),
        "an arm command was sent for a refused plan: {sent:?}"
    );

    // A trajectory naming an unknown joint is rejected by the fake robot: it keeps its pose.
    let mut bad = JointTrajectory {
        joint_names: vec!["elbow_joint".into()],
        ..Default::default()
    };
    bad.points.push(convert::point_msg(0.5, vec![0.3], vec![]));
    traj.publish(bad).unwrap();
    tokio::time::sleep(std::time::Duration::from_millis(800)).await;
    let later = within(5.0, "joint states", async {
        loop {
            let (m, _) = js_stream.next().await.unwrap().unwrap();
            if m.header.stamp.to_nanos() > first.header.stamp.to_nanos() + 1_000_000_000 {
                return m;
            }
        }
    })
    .await;
    assert!((later.position_of("arm_lift_joint").unwrap() - lift0).abs() < 1e-9);
    robot.abort();
    exec.abort();
}
