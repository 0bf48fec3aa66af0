//! `handover improve` on a robot's worth of episodes: 10,000 explored hand-overs over 300
//! receivers (every posture, receivers on a grid through the policy's training domain),
//! reading them from a bag and the update (reward model, 200 artificial roll-outs rehearsed,
//! C-REPS, the bound). `cargo bench -p hsr_handover_benches --bench improve -- --warm-up-time
//! 1 --measurement-time 10`.

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use hsr_handover::{
    learning::{
        episodes::{read_bags, synthetic, write_bag},
        improve::{improve, ImproveConfig},
        training::{TrainConfig, Trainer},
    },
    perception::posture::Posture,
    policy::{context::HandoverContext, upper_level::LinearPolicy},
    skill::dmp::CartesianDmp,
};
use hsr_handover_msgs::hsr_handover_msgs::ExecuteHandoverResult as R;
use nalgebra::{Vector2, Vector3};

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn contexts(policy: &LinearPolicy) -> Vec<HandoverContext> {
    let range = |l: &str| {
        policy
            .file
            .domain
            .as_ref()
            .and_then(|d| d.0.get(l).copied())
            .unwrap()
    };
    let (xs, ys) = (range("receiver_x"), range("receiver_y"));
    let mut out = Vec::new();
    for i in 0..10 {
        for j in 0..10 {
            for p in Posture::KNOWN {
                out.push(HandoverContext {
                    posture: p,
                    receiver: Vector2::new(
                        xs[0] + (xs[1] - xs[0]) * i as f64 / 9.0,
                        ys[0] + (ys[1] - ys[0]) * j as f64 / 9.0,
                    ),
                    fragility: 0.0,
                    counter: false,
                    body: Default::default(),
                });
            }
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let policy = LinearPolicy::load(&root().join("params/models/handover_policy.yaml")).unwrap();
    let dmp = CartesianDmp::load_yaml(&policy.dmp_path)
        .unwrap()
        .0
        .position()
        .clone();
    let trainer = Trainer::new(
        TrainConfig::load(&root().join("params/training/train.yaml")).unwrap(),
        dmp,
    )
    .unwrap();
    let episodes = synthetic(
        &policy,
        &contexts(&policy),
        10_000,
        Vector3::new(0.05, 0.0, 0.1),
        1,
        |d| {
            if d <= 0.3 {
                (R::HANDED_OVER, 0.3 + 4.0 * d, None)
            } else {
                (R::NOT_TAKEN, f64::NAN, None)
            }
        },
    );
    assert_eq!(episodes.len(), 10_000);
    let dir = std::env::temp_dir().join(format!("hsr_bench_improve_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let written = write_bag(&episodes, &dir).unwrap();
    let bytes = std::fs::metadata(&written.mcap_path).unwrap().len();
    eprintln!("10,000 episodes: {:.1} MB of bag", bytes as f64 / 1e6);
    let cfg = ImproveConfig::default();
    c.bench_function("improve_10000_episodes_from_a_bag", |b| {
        b.iter(|| {
            let (records, refused) = read_bags(&[dir.as_path()]);
            improve(&policy, &trainer, &records, refused, &cfg).unwrap()
        })
    });
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
