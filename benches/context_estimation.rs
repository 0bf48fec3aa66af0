//! The pure estimator's update time per detection message (2-D and 3-D alternately), fed the
//! stand/sit/lie scenario with clutter. Prints median and p99 of single updates as well as
//! criterion's estimate. Run: `cargo bench -p hsr_handover_benches --bench context_estimation`.

use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use hsr_handover::{
    perception::estimation::{ContextEstimator, EstimatorParams},
    perception::scenario,
};

fn frames() -> Vec<scenario::Frame> {
    let mut s = scenario::stand_sit_lie();
    s.clutter = true;
    s.frames()
}

fn percentiles(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[(v.len() * 99 / 100).min(v.len() - 1)])
}

fn bench(c: &mut Criterion) {
    let frames = frames();
    let dt = 1.0 / 15.0;
    // Single-update timing distribution.
    let mut est = ContextEstimator::new(EstimatorParams::default()).unwrap();
    let mut times = Vec::with_capacity(frames.len() * 20);
    let mut t = 0.0;
    for _ in 0..10 {
        for f in &frames {
            let a = Instant::now();
            std::hint::black_box(est.update_2d(t, &f.d2).unwrap());
            times.push(a.elapsed().as_secs_f64());
            let a = Instant::now();
            std::hint::black_box(est.update_3d(t, &f.d3).unwrap());
            times.push(a.elapsed().as_secs_f64());
            t += dt;
        }
    }
    let (med, p99) = percentiles(times.clone());
    println!(
        "estimator update over {} messages: median {:.2} us, p99 {:.2} us",
        times.len(),
        med * 1e6,
        p99 * 1e6
    );
    let mut est = ContextEstimator::new(EstimatorParams::default()).unwrap();
    let mut k = 0;
    let mut t = 0.0;
    c.bench_function("estimator_update_2d_and_3d", |b| {
        b.iter(|| {
            let f = &frames[k % frames.len()];
            k += 1;
            t += dt;
            std::hint::black_box(est.update_2d(t, &f.d2).unwrap());
            std::hint::black_box(est.update_3d(t, &f.d3).unwrap());
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
