//! Receiver context → arm command latency over loopback DDS, through the real nodes: a
//! `handover_policy`, a `dmp_executor` (whole-trajectory mode) and a `fake_hsr` run
//! in-process on a private domain. The harness publishes a `ReceiverContext` that alternates
//! between a standing and a sitting receiver who stands still in the world (reported in
//! the moving robot's `base_footprint`, from odometry), so each one calls for a new plan,
//! and measures
//! from publishing it to receiving (a) the `/handover/plan` that carries it and (b) the
//! arm's `JointTrajectory` that executes it (policy mean → DMP roll-out → IK at every point →
//! limits → command, the robot moving, so every plan after the first replaces a running
//! motion). It all runs inside one `ExecuteHandover` goal (the policy plans only for an
//! active hand-over task) whose receiver never pulls and whose timeouts outlast the run.
//! Prints median and p99 of both; criterion reports the mean of (b). The fake HSR stands in
//! a furnished room (`ROOM`): the executor checks every base-moving plan against the laser's
//! full scan of it, and every plan's arm against the robot itself, the room (its
//! `arm.scene_file`) and the receiver's body (the collision model).
//! Run: `cargo bench -p hsr_handover_benches --bench context_to_command`.

use std::{
    sync::{Arc, Mutex},
    time::{Duration, Instant},
};

use criterion::{criterion_group, criterion_main, Criterion};
use futures::StreamExt;
use hsr_handover_msgs::{
    builtin_interfaces::Time,
    geometry_msgs::Point,
    hsr_handover_msgs::{ExecuteHandoverGoal, HandoverPlan, ReceiverContext},
    nav_msgs::Odometry,
    std_msgs::Header,
    trajectory_msgs::JointTrajectory,
};
use hsr_handover_nodes::{
    convert, dmp_executor, fake_hsr, handover_policy,
    ros::{params::NoParams, qos, RosArgs, RosNode},
};
use hsr_handover_tests::{collect, median_and_p99, private_domain, Operator};

fn args(params: &[(&str, &str)]) -> RosArgs {
    let mut a = RosArgs::default();
    for (k, v) in params {
        a.params.push((k.to_string(), v.to_string()));
    }
    a
}

/// The receiver stands still in the world at the training position: perception reports
/// them in `base_footprint` of the robot's current base pose (`odom`: x, y, yaw).
const RECEIVER_ODOM: [f64; 2] = [1.0, 0.078];

fn context(posture: u8, stamp_ns: i64, base: [f64; 3]) -> ReceiverContext {
    let (dx, dy) = (RECEIVER_ODOM[0] - base[0], RECEIVER_ODOM[1] - base[1]);
    let (s, c) = base[2].sin_cos();
    ReceiverContext {
        header: Header::new("base_footprint", Time::from_nanos(stamp_ns)),
        posture,
        confidence: 1.0,
        receiver_position: Point {
            x: c * dx + s * dy,
            y: -s * dx + c * dy,
            z: 0.0,
        },
        ..Default::default()
    }
}

/// What one context produced: (context → plan, context → arm command).
type Sample = (Duration, Duration);

/// The room: a wall behind and on both sides, a cabinet, a bin, chair legs beside the way.
const ROOM: &str = include_str!("room.yaml");

fn bench(c: &mut Criterion) {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(4)
        .enable_all()
        .build()
        .unwrap();
    let dds = private_domain(41);
    let _guard = rt.enter();
    // a furnished room the base laser sees (returns on every side, none in the way), so the
    // executor's base clearance checks its plans against a full scan
    let room = std::env::temp_dir().join(format!(
        "context_to_command_room_{}.yaml",
        std::process::id()
    ));
    std::fs::write(&room, ROOM).unwrap();
    let room_arg = room.display().to_string();
    let robot = rt.spawn(fake_hsr::run(
        args(&[
            ("receiver.behaviour", "never_pulls"),
            ("world_file", &room_arg),
        ]),
        dds.clone(),
    ));
    // The contexts come only on a change here, not at the estimator's rate: no staleness hold.
    let exec = rt.spawn(dmp_executor::run(
        args(&[
            ("context_timeout", "0.0"),
            ("command_mode", "trajectory"),
            ("arm.scene_file", &room_arg),
        ]),
        dds.clone(),
    ));
    let policy = rt.spawn(handover_policy::run(RosArgs::default(), dds.clone()));
    let (mut harness, _): (RosNode, NoParams) =
        RosNode::start("context_to_command_bench", &RosArgs::default(), &dds).unwrap();
    let contexts = harness
        .publisher::<ReceiverContext>("/handover/receiver_context", qos::reliable(10))
        .unwrap();
    let plans = harness
        .subscription::<HandoverPlan>("/handover/plan", qos::reliable(10))
        .unwrap();
    let arm = harness
        .subscription::<JointTrajectory>(
            "/arm_trajectory_controller/joint_trajectory",
            qos::reliable(10),
        )
        .unwrap();
    let odom = collect::<Odometry>(
        harness
            .subscription("/omni_base_controller/wheel_odom", qos::reliable(10))
            .unwrap(),
    );
    let base_now = move || -> [f64; 3] {
        let o = odom.lock().unwrap();
        o.last().map_or([0.0; 3], |(_, m)| {
            let p = &m.pose.pose;
            [
                p.position.x,
                p.position.y,
                convert::yaw_of(&p.orientation).unwrap_or(0.0),
            ]
        })
    };
    let operator = Operator::new(&mut harness);
    let plans = Arc::new(tokio::sync::Mutex::new(Box::pin(plans.async_stream())));
    let arm = Arc::new(tokio::sync::Mutex::new(Box::pin(arm.async_stream())));
    let samples: Arc<Mutex<Vec<Sample>>> = Arc::default();
    let mut stamp_ns: i64 = 1_000_000_000;
    let mut posture = ReceiverContext::POSTURE_STANDING;

    // One context change: publish it, wait for its plan and then for the arm command.
    let mut change = |rt: &tokio::runtime::Runtime| -> Option<Sample> {
        posture = if posture == ReceiverContext::POSTURE_STANDING {
            ReceiverContext::POSTURE_SITTING
        } else {
            ReceiverContext::POSTURE_STANDING
        };
        stamp_ns += 500_000_000;
        let msg = context(posture, stamp_ns, base_now());
        let stamp = msg.header.stamp;
        let out = rt.block_on(async {
            let (mut plans, mut arm) = (plans.lock().await, arm.lock().await);
            // anything the previous iteration left (e.g. a stop) is not this context's
            while let Some(Some(_)) = futures::FutureExt::now_or_never(arm.next()) {}
            let sent = Instant::now();
            contexts.publish(msg).ok()?;
            let to_plan = tokio::time::timeout(Duration::from_secs(5), async {
                while let Some(m) = plans.next().await {
                    if matches!(m, Ok((ref p, _)) if p.context.header.stamp == stamp) {
                        return Some(sent.elapsed());
                    }
                }
                None
            })
            .await
            .ok()??;
            let to_command = tokio::time::timeout(Duration::from_secs(5), async {
                while let Some(m) = arm.next().await {
                    if matches!(m, Ok((ref t, _)) if t.points.len() > 1) {
                        return Some(sent.elapsed());
                    }
                }
                None
            })
            .await
            .ok()??;
            Some((to_plan, to_command))
        });
        // the robot moves a while before the next change replaces the motion
        std::thread::sleep(Duration::from_millis(150));
        if let Some(s) = out {
            samples.lock().unwrap().push(s);
        }
        out
    };
    // Discovery, one hand-over goal for the whole run, and the first plans.
    std::thread::sleep(Duration::from_secs(3));
    let goal = operator.send(ExecuteHandoverGoal {
        receiver_timeout: 600.0,
        pull_timeout: 600.0,
        ..Default::default()
    });
    rt.block_on(operator.task_id());
    for _ in 0..3 {
        change(&rt).expect("a context becomes an arm command (are the nodes up?)");
    }
    samples.lock().unwrap().clear();
    let mut g = c.benchmark_group("handover_over_dds");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(20));
    g.bench_function("context_to_arm_command", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                total += change(&rt).expect("every context change is executed").1;
            }
            total
        })
    });
    g.finish();
    let v = samples.lock().unwrap().clone();
    let (plan_med, plan_p99) = median_and_p99(v.iter().map(|s| s.0.as_secs_f64()).collect());
    let (cmd_med, cmd_p99) = median_and_p99(v.iter().map(|s| s.1.as_secs_f64()).collect());
    println!(
        "context -> plan over loopback DDS, {} changes: median {:.3} ms, p99 {:.3} ms",
        v.len(),
        plan_med * 1e3,
        plan_p99 * 1e3
    );
    println!(
        "context -> arm command over loopback DDS, {} changes: median {:.3} ms, p99 {:.3} ms",
        v.len(),
        cmd_med * 1e3,
        cmd_p99 * 1e3
    );
    goal.abort();
    for t in [robot, exec, policy] {
        t.abort();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
