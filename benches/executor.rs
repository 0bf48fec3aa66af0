//! Planning latency of the executor: a hand-over plan (the learned DMP of
//! `params/models/handover_dmp.yaml`, integrated at 100 Hz, every point through IK, limits and
//! time scaling) from rest, a replan from the running command mid-motion, and a plan from
//! hsrb_interface's `go` pose that reconfigures the arm first; and the arm's collision check
//! of a plan. This is the executor's share of the context → command latency.
//!
//! `cargo bench -p hsr_handover_benches --bench executor`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use hsr_handover::{
    motion::collision::{receiver_body, ArmClearance, ArmConfig},
    motion::executor::{
        horizon, plan, plan_from, plan_from_any_start, ExecutorConfig, MotionStart,
    },
    motion::kinematics::{whole_body, HsrKinematics},
    motion::poses::NamedPose,
    perception::posture::Posture,
    policy::{context::HandoverContext, upper_level::LinearPolicy},
    skill::dmp::CartesianDmp,
};
use nalgebra::{Vector2, Vector3};

fn bench(c: &mut Criterion) {
    let kin = HsrKinematics::default_model();
    let cfg = ExecutorConfig::default();
    let (dmp, _) = CartesianDmp::load_yaml(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../params/models/handover_dmp.yaml"
    ))
    .expect("params/models/handover_dmp.yaml loads");
    let dmp = dmp.position().clone();
    let carry = whole_body([0.0; 3], [0.05, -0.7, 0.0, -0.87, 0.0]);
    let standing = Vector3::new(0.4, 0.078, 1.0);
    let sitting = Vector3::new(0.5, 0.078, 0.7);
    let lying = Vector3::new(0.7, 0.078, 0.7);
    // the training receiver (spec §2)
    let receiver = Vector3::new(1.0, 0.078, 0.0);
    let r = Some(&receiver);
    // besides hand-over points near the robot, what the context → command bench plans
    // (benches/context_to_command.rs): the learned policy's DMP for the training
    // receiver (1.0 m ahead), standing and sitting
    let policy = LinearPolicy::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../params/models/handover_policy.yaml"
    )))
    .expect("params/models/handover_policy.yaml loads");
    let mut cases = vec![
        ("from rest, standing".to_string(), standing, dmp.clone()),
        ("from rest, sitting".to_string(), sitting, dmp.clone()),
        ("from rest, lying".to_string(), lying, dmp.clone()),
    ];
    for (name, posture) in [
        ("standing", Posture::Standing),
        ("sitting", Posture::Sitting),
    ] {
        let ctx = HandoverContext {
            posture,
            receiver: Vector2::new(receiver.x, receiver.y),
            fragility: 0.0,
            counter: false,
            body: Default::default(),
        };
        let learned = policy.plan(&dmp, &ctx).expect("the policy plans").dmp;
        let name = format!("policy's plan from rest, {name} at 1 m");
        cases.push((name, learned.goal(), learned));
    }
    let mut g = c.benchmark_group("executor plan");
    for (name, goal, dmp) in &cases {
        let p = plan(&kin, &cfg, &carry, goal, r, dmp).expect("plans");
        eprintln!(
            "{name}: {} points ({} rolled out), {:.2} s, time scale {:.2} ({}), base {}",
            p.t.len(),
            cfg.rollout_steps(dmp.tau()) + 1,
            p.duration(),
            p.time_scale,
            p.limiting,
            p.uses_base
        );
        g.bench_function(name.as_str(), |b| {
            b.iter(|| black_box(plan(&kin, &cfg, &carry, black_box(goal), r, dmp).is_ok()))
        });
    }
    // replan: standing → sitting at the fastest point of the standing motion
    let first = plan(&kin, &cfg, &carry, &standing, r, &dmp).expect("plans");
    let k = (1..first.t.len())
        .max_by(|&a, &b| {
            let v = |k: usize| {
                (first.hand[k] - first.hand[k - 1]).norm() / (first.t[k] - first.t[k - 1])
            };
            v(a).total_cmp(&v(b))
        })
        .unwrap_or(1);
    let (q, qd) = horizon::sample(&first, first.t[k]);
    let start = MotionStart {
        q,
        qd,
        goal_from: Some(first.goal_odom),
    };
    g.bench_function("replan mid-motion, standing -> sitting", |b| {
        b.iter(|| black_box(plan_from(&kin, &cfg, &start, black_box(&sitting), r, &dmp).is_ok()))
    });
    // from hsrb_interface's go pose: the DMP's path cannot be followed from there for a
    // sitting or lying receiver, the arm reconfigures first (motion::executor::transition)
    let go = MotionStart::at_rest(whole_body([0.0; 3], NamedPose::Go.arm()));
    for (name, goal) in [("sitting", sitting), ("lying", lying)] {
        let p = plan_from_any_start(&kin, &cfg, &go, &goal, r, &dmp, 0.0).expect("plans");
        let tr = p.transition.as_ref().expect("a reconfiguration");
        eprintln!(
            "from go, {name}: through {}, {:.2} s of reconfiguration, {} points, {:.2} s",
            tr.via,
            tr.ends,
            p.t.len(),
            p.duration()
        );
        g.bench_function(format!("from go (reconfiguring), {name}"), |b| {
            b.iter(|| {
                black_box(
                    plan_from_any_start(&kin, &cfg, &go, black_box(&goal), r, &dmp, 0.0).is_ok(),
                )
            })
        });
    }
    g.finish();
    // the arm's collision check of a plan (motion::collision), what every plan adds: the
    // policy's standing plan against the robot itself, the furnished room of the context →
    // command bench and the receiver's body
    let scene = hsr_handover::motion::scene::Scene::from_yaml(ROOM)
        .expect("the room parses")
        .obstacles;
    let (_, goal, learned) = &cases[3];
    let p = plan(&kin, &cfg, &carry, goal, r, learned).expect("plans");
    let body = receiver_body(Posture::Standing, [receiver.x, receiver.y], [0.0, 0.0]);
    let arm_cfg = ArmConfig::default();
    let check = ArmClearance {
        kin: &kin,
        cfg: &arm_cfg,
        scene: &scene,
        receiver: body.as_ref(),
        handover_point: Some(p.goal_odom),
    };
    eprintln!(
        "arm clearance of the policy's standing plan: {} points, {:?}",
        p.t.len(),
        check.check_points(&p.t, &p.q).map_err(|e| e.to_string())
    );
    let mut g = c.benchmark_group("arm clearance");
    g.bench_function("a plan against itself, 7 obstacles and the receiver", |b| {
        b.iter(|| black_box(check.check_points(black_box(&p.t), &p.q).is_ok()))
    });
    g.finish();
}

/// The furnished room of `benches/context_to_command.rs`.
const ROOM: &str = include_str!("room.yaml");

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(10)
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
