//! Kinematics benchmarks: FK, Jacobian and one IK solve (warm-started along a path, the
//! executor's case, and cold from a random seed). Throughput is reported per solve
//! (criterion's "elem/s" = solves/s), single-threaded.
//!
//! `cargo bench -p hsr_handover_benches --bench kinematics`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hsr_handover::motion::kinematics::{
    whole_body, HsrKinematics, IkOptions, IkTarget, OrientationGoal, WholeBody, HAND_UP_AXIS,
};
use nalgebra::Vector3;

fn bench(c: &mut Criterion) {
    let k = HsrKinematics::default_model();
    let carry = whole_body([0.0; 3], [0.05, -0.7, 0.0, -0.87, 0.0]);
    let mut g = c.benchmark_group("kinematics");
    g.throughput(Throughput::Elements(1));

    let mut s = hsr_handover::rng::Rng::from_state(1);
    let configs: Vec<WholeBody> = (0..1024)
        .map(|_| k.random_configuration(&mut s, 1.0))
        .collect();
    let mut i = 0;
    g.bench_function("fk hand_palm_link", |b| {
        b.iter(|| {
            i = (i + 1) % configs.len();
            black_box(k.hand_pose(black_box(&configs[i])))
        })
    });
    g.bench_function("jacobian 6x8 (with pose)", |b| {
        b.iter(|| {
            i = (i + 1) % configs.len();
            black_box(k.pose_and_jacobian(black_box(&configs[i])))
        })
    });

    // The executor's case: the next point of a hand-over path (1.35 mm further, the hand
    // at 0.135 m/s and 100 Hz), upright, arm only, from the previous solution; executor
    // tolerances (10 µm, 1e-4 rad).
    let exec_opts = IkOptions {
        lock_base: true,
        position_tolerance: 1e-5,
        orientation_tolerance: 1e-4,
        ..IkOptions::default()
    };
    let start = k.hand_pose(&carry).translation.vector;
    let goal = Vector3::new(0.5, 0.078, 0.8);
    let steps = ((goal - start).norm() / 1.35e-3).ceil() as usize;
    let path: Vec<IkTarget> = (1..=steps)
        .map(|j| IkTarget::upright(start + (goal - start) * (j as f64 / steps as f64)))
        .collect();
    let mut q = carry;
    let mut j = 0;
    g.bench_function("ik warm-started along a path (arm, upright)", |b| {
        b.iter(|| {
            if j == path.len() {
                j = 0;
                q = carry;
            }
            let sol = k
                .ik(black_box(&path[j]), &q, &exec_opts)
                .expect("path is reachable");
            q = sol.q;
            j += 1;
            black_box(sol)
        })
    });

    // Cold: a random reachable target (FK of a random configuration) from an unrelated
    // random seed, whole body, upright, default tolerances (0.1 mm, 1e-3 rad).
    let cases = cold_cases(&k, &mut s, false);
    let cold = IkOptions::default();
    report("ik cold", &k, &cases, &cold);
    let mut n = 0;
    g.bench_function("ik cold from a random seed (whole body, upright)", |b| {
        b.iter(|| {
            n = (n + 1) % cases.len();
            let (t, seed) = &cases[n];
            black_box(k.ik(black_box(t), seed, &cold).is_ok())
        })
    });

    // Cold, arm only: the target is reachable from the seed's base (FK of a random arm on
    // that base), the arm starts from an unrelated random configuration. Harder than the
    // whole body: 5 joints for 5 task rows, so no redundancy to go around a limit.
    let arm_cases = cold_cases(&k, &mut s, true);
    let arm_cold = IkOptions::arm_only();
    report("ik cold, arm only", &k, &arm_cases, &arm_cold);
    g.bench_function("ik cold from a random arm (arm only, upright)", |b| {
        b.iter(|| {
            n = (n + 1) % arm_cases.len();
            let (t, seed) = &arm_cases[n];
            black_box(k.ik(black_box(t), seed, &arm_cold).is_ok())
        })
    });
    g.finish();
}

/// 512 cold cases: an upright target at the hand of a random configuration, and an
/// unrelated random seed (on the target's base if `same_base`).
fn cold_cases(
    k: &HsrKinematics,
    rng: &mut hsr_handover::rng::Rng,
    same_base: bool,
) -> Vec<(IkTarget, WholeBody)> {
    (0..512)
        .map(|_| {
            let q = k.random_configuration(rng, 1.0);
            let p = k.hand_pose(&q);
            let t = IkTarget {
                position: p.translation.vector,
                orientation: OrientationGoal::Upright {
                    axis_world: p.rotation * HAND_UP_AXIS,
                },
            };
            let mut seed = k.random_configuration(rng, 1.0);
            if same_base {
                seed.fixed_rows_mut::<3>(0).copy_from(&q.fixed_rows::<3>(0));
            }
            (t, seed)
        })
        .collect()
}

/// What the cold solves do: success rate and iterations (summed over all attempts).
fn report(label: &str, k: &HsrKinematics, cases: &[(IkTarget, WholeBody)], opts: &IkOptions) {
    let mut solved: Vec<usize> = cases
        .iter()
        .filter_map(|(t, seed)| k.ik(t, seed, opts).ok().map(|s| s.iterations))
        .collect();
    solved.sort();
    let mean = solved.iter().sum::<usize>() as f64 / solved.len().max(1) as f64;
    println!(
        "{label}: {}/{} solved; iterations of the solved: mean {mean:.1}, median {}, p95 {}",
        solved.len(),
        cases.len(),
        solved.get(solved.len() / 2).copied().unwrap_or(0),
        solved.get(solved.len() * 95 / 100).copied().unwrap_or(0)
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
