//! DMP hot paths on the real KTH demonstration: learning the weights, a full roll-out
//! (1.5 s at 100 Hz, position and position + orientation), a batch of 2,000 goals (what
//! `handover rollout --goals` computes) and one online step.
//!
//! `cargo bench -p hsr_handover_benches --bench dmp`. The peer comparison against Python
//! movement_primitives is `benches/peers/dmp_movement_primitives.py`.

use std::{hint::black_box, path::Path};

use criterion::{criterion_group, criterion_main, Criterion};
use hsr_handover::{
    skill::demonstration::{learn_from_bag, DemoLearnOptions},
    skill::dmp::{CartesianDmp, DmpParams, LearnOptions},
};
use nalgebra::Vector3;

fn kth() -> hsr_handover::skill::demonstration::LearnedDemo {
    let bag = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/bags/kth_handover_demo");
    learn_from_bag(&bag, &DemoLearnOptions::default())
        .unwrap_or_else(|e| panic!("the KTH demonstration at {}: {e}", bag.display()))
}

fn benches(c: &mut Criterion) {
    let l = kth();
    let params = DmpParams::with_num_basis(50);
    c.bench_function(
        "dmp/learn 50 basis, position + orientation (KTH, 131 samples)",
        |b| {
            b.iter(|| {
                CartesianDmp::learn(&params, &LearnOptions::default(), black_box(&l.demo)).unwrap()
            })
        },
    );

    let mut dmp = l.dmp.clone();
    dmp.set_tau(1.5).unwrap();
    dmp.set_goal(Vector3::new(0.45, 0.1, 0.35)).unwrap();
    c.bench_function("dmp/rollout 1.5 s at 100 Hz, position + orientation", |b| {
        b.iter(|| black_box(&dmp).rollout_for(0.01, 1.5).unwrap())
    });
    let pos = dmp.position().clone();
    c.bench_function("dmp/rollout 1.5 s at 100 Hz, position only", |b| {
        b.iter(|| black_box(&pos).rollout_for(0.01, 1.5).unwrap())
    });

    // what `handover rollout --goals` computes: 2,000 goals around the demonstrated one,
    // positions into one buffer (the affine map built once per batch, as the CLI does)
    let mut rng = hsr_handover::rng::Rng::new(1);
    let goals: Vec<Vector3<f64>> = (0..2000)
        .map(|_| pos.goal() + Vector3::from_fn(|_, _| rng.range(-0.15, 0.15)))
        .collect();
    let mut out = Vec::with_capacity(goals.len() * 151);
    c.bench_function(
        "dmp/rollout 1.5 s at 100 Hz to 2,000 goals, positions (batch)",
        |b| {
            b.iter(|| {
                out.clear();
                let map = black_box(&pos).affine_rollout(0.01, 1.5).unwrap();
                for g in &goals {
                    map.positions_into(g, &mut out);
                }
                black_box(&out);
            })
        },
    );

    let mut s = dmp.initial_state();
    c.bench_function("dmp/online step (position + orientation, 10 ms)", |b| {
        b.iter(|| {
            if s.x < 0.02 {
                s = dmp.initial_state();
            }
            dmp.step(black_box(&mut s), 0.01, 0.0).unwrap();
        })
    });
}

criterion_group!(dmp_benches, benches);
criterion_main!(dmp_benches);
