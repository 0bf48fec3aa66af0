//! Pull onset → gripper command over loopback DDS, through the real nodes: `fake_hsr` (its
//! simulated receiver grasps and pulls 5 N once the object is presented within reach),
//! `dmp_executor` (the release detector on `wrist_wrench/raw`, 100 Hz, σ = 0.5 N) and
//! `handover_policy` on a private domain; the harness is the operator (one `ExecuteHandover`
//! goal per hand-over) and perception (a standing receiver at the training position).
//!
//! Pull onset is when the fake HSR's receiver starts to pull: it publishes
//! `/fake_hsr/object_state` = `held_by_both` on that tick. The release is the
//! `/gripper_controller/joint_trajectory` the executor sends. Both are timed on arrival at
//! the harness, so the figure is the detector's decision time plus two DDS hops (one for
//! each message, which cancel to first order) plus the wrench's hop to the executor.
//! Each hand-over is a whole one (approach, present, pull, release, retract, reload: about
//! 8 s), so this is not a criterion bench; it prints median and p99 over
//! `HANDOVER_BENCH_RUNS` hand-overs (default 25).
//! Run: `cargo bench -p hsr_handover_benches --bench pull_to_release`.

use std::time::Duration;

use hsr_handover_msgs::{
    hsr_handover_msgs::{ExecuteHandoverGoal, ExecuteHandoverResult as R},
    std_msgs::{Header, String as StringMsg},
    trajectory_msgs::JointTrajectory,
};
use hsr_handover_nodes::{
    convert, dmp_executor, fake_hsr, handover_policy,
    ros::{params::NoParams, qos, RosArgs, RosNode},
};
use hsr_handover_tests::{
    collect, median_and_p99, perceive_training_receiver, private_domain, result_of, ros_args,
    Operator,
};

fn main() {
    let runs: usize = std::env::var("HANDOVER_BENCH_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(25);
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(4)
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async move {
        let dds = private_domain(43);
        let nodes = [
            tokio::spawn(fake_hsr::run(
                ros_args(&["receiver.position:=[1.0, 0.078]", "receiver.behaviour:=takes"]),
                dds.clone(),
            )),
            tokio::spawn(dmp_executor::run(ros_args(&[]), dds.clone())),
            tokio::spawn(handover_policy::run(ros_args(&[]), dds.clone())),
        ];
        let (mut h, _): (RosNode, NoParams) =
            RosNode::start("pull_to_release_bench", &RosArgs::default(), &dds).unwrap();
        let gripper_pub = h
            .publisher::<JointTrajectory>("/gripper_controller/joint_trajectory", qos::reliable(10))
            .unwrap();
        let object = collect::<StringMsg>(
            h.subscription("/fake_hsr/object_state", qos::latched())
                .unwrap(),
        );
        let gripper = collect::<JointTrajectory>(
            h.subscription("/gripper_controller/joint_trajectory", qos::reliable(10))
                .unwrap(),
        );
        let operator = Operator::new(&mut h);
        let _perception = perceive_training_receiver(&mut h);
        tokio::time::sleep(Duration::from_secs(3)).await;
        let mut delays = vec![];
        for run in 0..runs {
            let (o0, g0) = (object.lock().unwrap().len(), gripper.lock().unwrap().len());
            let result = result_of(operator.send(ExecuteHandoverGoal::default()), 60.0).await;
            let onset = object.lock().unwrap()[o0..]
                .iter()
                .find(|(_, s)| s.data == "held_by_both")
                .map(|(t, _)| *t);
            // the harness's own reload command is not the executor's release
            let open = gripper.lock().unwrap()[g0..]
                .iter()
                .find(|(_, m)| m.points.last().is_some_and(|p| p.positions[0] > 0.5))
                .map(|(t, _)| *t);
            match (result.outcome, onset, open) {
                (R::HANDED_OVER, Some(a), Some(b)) if b >= a => {
                    let d = b - a;
                    eprintln!("hand-over {}/{runs}: pull onset -> gripper command {:.1} ms", run + 1, d * 1e3);
                    delays.push(d);
                }
                (o, a, b) => eprintln!(
                    "hand-over {}/{runs}: {} ({}), onset {a:?}, gripper {b:?}: not counted",
                    run + 1,
                    R::outcome_name(o),
                    result.reason
                ),
            }
            // the next object (closing the empty gripper loads it)
            let _ = gripper_pub.publish(JointTrajectory {
                header: Header::default(),
                joint_names: vec![hsr_handover::handover::task::GRIPPER_JOINT.into()],
                points: vec![convert::point_msg(1.3, vec![0.0], vec![0.0])],
            });
            tokio::time::sleep(Duration::from_millis(1500)).await;
        }
        for n in nodes {
            n.abort();
        }
        assert!(!delays.is_empty(), "no hand-over completed");
        let n = delays.len();
        let (med, p99) = median_and_p99(delays);
        println!(
            "pull onset -> gripper command over loopback DDS, {n}/{runs} hand-overs: median {:.1} ms, p99 {:.1} ms",
            med * 1e3,
            p99 * 1e3
        );
    });
}
