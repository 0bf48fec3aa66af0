//! Writing a roll-out row (`t` with 4 decimals, 7 numbers with 6) the way `handover rollout`
//! does: `hsr_handover::io::csv::push_fixed` against the standard library's `{:.6}`
//! formatting (the peer; identical text).
//!
//! `cargo bench -p hsr_handover_benches --bench csv`

use std::{hint::black_box, io::Write};

use criterion::{criterion_group, criterion_main, Criterion};
use hsr_handover::{io::csv::push_fixed, rng::Rng};

fn rows(n: usize) -> Vec<[f64; 8]> {
    let mut rng = Rng::new(3);
    (0..n)
        .map(|i| {
            let mut r = [0.0; 8];
            r[0] = i as f64 * 0.01;
            for v in &mut r[1..] {
                *v = rng.range(-1.0, 1.0);
            }
            r
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let data = rows(1000);
    let mut g = c.benchmark_group("csv_1000_rows");
    g.bench_function("push_fixed", |b| {
        let mut out = Vec::with_capacity(80_000);
        b.iter(|| {
            out.clear();
            for r in &data {
                push_fixed(&mut out, r[0], 4);
                for v in &r[1..] {
                    out.push(b',');
                    push_fixed(&mut out, *v, 6);
                }
                out.push(b'\n');
            }
            black_box(out.len())
        })
    });
    g.bench_function("std_format", |b| {
        let mut out = Vec::with_capacity(80_000);
        b.iter(|| {
            out.clear();
            for r in &data {
                let _ = writeln!(
                    out,
                    "{:.4},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
                    r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7]
                );
            }
            black_box(out.len())
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
