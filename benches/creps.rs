//! C-REPS update (d = 3 and d = 10, 40 new samples per update with the default re-use of 3
//! iterations, and 100 samples without re-use as in the reference formulation) and one
//! rehearsal roll-out. `cargo bench -p hsr_handover_benches --bench creps -- --warm-up-time 1
//! --measurement-time 3`.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use hsr_handover::{
    learning::creps::{Creps, CrepsConfig, GaussianPolicy, Sample},
    learning::synthetic::SyntheticProblem,
    learning::training::{TrainConfig, Trainer},
    rng::Rng,
};
use nalgebra::{DMatrix, DVector};

/// A learner with a full re-use history and the next batch, on the synthetic problem.
fn prepared(dim: usize, cfg: CrepsConfig, n: usize) -> (Creps, Vec<Sample>) {
    let problem = SyntheticProblem::new(dim, 1);
    let initial = GaussianPolicy::new(DMatrix::zeros(dim, 3), DMatrix::identity(dim, dim)).unwrap();
    let mut learner = Creps::new(cfg, initial).unwrap();
    let mut rng = Rng::new(2);
    let batch = |l: &Creps, rng: &mut Rng| -> Vec<Sample> {
        (0..n)
            .map(|_| {
                let s = [2.0 * rng.uniform() - 1.0, 2.0 * rng.uniform() - 1.0];
                let phi = SyntheticProblem::features(&s);
                let omega = l.policy().sample(&phi, rng);
                Sample {
                    reward: problem.reward(&omega, &s),
                    phi,
                    omega,
                }
            })
            .collect()
    };
    for _ in 0..4 {
        let b = batch(&learner, &mut rng);
        learner.update(b).unwrap();
    }
    let next = batch(&learner, &mut rng);
    (learner, next)
}

fn update(c: &mut Criterion) {
    for dim in [3, 10] {
        for (name, cfg, n) in [
            ("default", CrepsConfig::default(), 40),
            ("reference_formulation_100", CrepsConfig::reference(), 100),
        ] {
            let (learner, next) = prepared(dim, cfg, n);
            c.bench_function(&format!("creps_update_d{dim}_{name}"), |b| {
                b.iter_batched(
                    || (learner.clone(), next.clone()),
                    // return the learner so that dropping it is not timed
                    |(mut l, s)| {
                        let info = l.update(s).unwrap();
                        (l, info)
                    },
                    BatchSize::SmallInput,
                )
            });
        }
    }
}

fn rehearsal(c: &mut Criterion) {
    let root = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let cfg = TrainConfig::load(&root.join("params/training/train.yaml")).unwrap();
    let dmp = hsr_handover::skill::dmp::CartesianDmp::load_yaml(
        root.join("params/models/handover_dmp.yaml"),
    )
    .unwrap()
    .0
    .position()
    .clone();
    let trainer = Trainer::new(cfg.clone(), dmp).unwrap();
    let ctx = trainer.eval_contexts()[1];
    let omega = DVector::from_vec(cfg.policy.initial_mean.clone());
    c.bench_function("rehearsal_rollout_sitting", |b| {
        b.iter(|| trainer.evaluate(&ctx, &omega).unwrap())
    });
}

criterion_group!(benches, update, rehearsal);
criterion_main!(benches);
