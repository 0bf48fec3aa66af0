//! Cost per wrist-force sample of the release detectors, as the executor runs them at the
//! sensor's rate (100 Hz on the fake HSR; the HSR's sensor is faster): the suite's
//! [`PullDetector`] (payload-model residual of the whole force vector, sequential test, the
//! payload's recursive least squares while the evidence is weak) against the original
//! one-axis [`CusumFz`] as the peer, and the wrist sensor's pose from forward kinematics
//! that the executor adds per sample to compensate the object's weight and inertia.
//!
//! `cargo bench -p hsr_handover_benches --bench release`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use hsr_handover::{
    handover::payload::SensorMotion,
    handover::release::{CusumFz, PullDetector, PullSettings, ReleaseDetector},
    motion::kinematics::{whole_body, HsrKinematics},
    rng::Rng,
};
use nalgebra::Vector3;

/// 0.3 kg held still, 0.5 N noise per axis: what the detector sees while presenting.
fn samples(n: usize) -> Vec<Vector3<f64>> {
    let mut rng = Rng::new(7);
    (0..n)
        .map(|_| {
            Vector3::new(0.8, -0.5, 2.0 - 0.3 * 9.81)
                + Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.5
        })
        .collect()
}

/// Feeds one sample per iteration at 100 Hz, cycling through `forces`, after the baseline.
fn per_sample(c: &mut Criterion, name: &str, mut d: impl ReleaseDetector, forces: &[Vector3<f64>]) {
    let still = SensorMotion::still();
    d.arm(0.0);
    let mut t = 0.0;
    for f in forces.iter().take(100) {
        t += 0.01;
        d.update(t, f, &still);
    }
    let mut i = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            t += 0.01;
            i = (i + 1) % forces.len();
            black_box(d.update(t, black_box(&forces[i]), &still))
        })
    });
}

fn bench(c: &mut Criterion) {
    let forces = samples(4096);
    per_sample(
        c,
        "release detector per sample: pull (suite)",
        PullDetector::new(PullSettings::default()),
        &forces,
    );
    per_sample(
        c,
        "release detector per sample: cusum_fz (original)",
        CusumFz::new(0.3),
        &forces,
    );
    let kin = HsrKinematics::default_model();
    let q = whole_body([0.0; 3], [0.3, -0.9, 0.0, -0.6, 0.0]);
    c.bench_function("wrist sensor pose (forward kinematics)", |b| {
        b.iter(|| black_box(kin.sensor_pose(black_box(&q))))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
