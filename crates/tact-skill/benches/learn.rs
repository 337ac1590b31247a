//! Learning time against the number of samples N (10^3 … 10^6, K = 8, D = 3).
//!
//! `cargo bench -p tact-skill --bench learn`. Each N is split into 10 demonstrations of N/10 samples of a smooth
//! 3-D path; the timed call is `tact_skill::learn` (derivatives, Y, streaming QR least squares, eqs. 3 and 4).
use std::hint::black_box;
use std::time::Duration;

use criterion::{
    BenchmarkId, Criterion, SamplingMode, Throughput, criterion_group, criterion_main,
};
use tact_skill::{Demonstration, LearnParams, learn};

fn demos(total: usize) -> Vec<Demonstration> {
    let m = 10;
    let t = total / m;
    (0..m)
        .map(|k| {
            let mut pos = Vec::with_capacity(t * 3);
            for n in 0..t {
                let s = n as f64 / t as f64;
                let a = 0.01 * k as f64;
                pos.extend_from_slice(&[
                    0.5 + 0.1 * (3.0 * s).sin() + a,
                    0.3 * (2.0 * s).cos() - a,
                    0.3 + 0.05 * s * s + 0.5 * a,
                ]);
            }
            Demonstration::new(format!("{k}"), 3, 0.01, pos).expect("valid demo")
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let params = LearnParams::with_states(8);
    let mut g = c.benchmark_group("learn");
    g.sampling_mode(SamplingMode::Flat);
    for &n in &[1_000usize, 10_000, 100_000, 1_000_000] {
        let d = demos(n);
        g.throughput(Throughput::Elements(n as u64));
        g.sample_size(10);
        g.warm_up_time(Duration::from_millis(if n >= 1_000_000 {
            100
        } else {
            500
        }));
        g.measurement_time(Duration::from_secs(if n >= 100_000 { 10 } else { 3 }));
        g.bench_with_input(BenchmarkId::from_parameter(n), &d, |b, d| {
            b.iter(|| learn(black_box(d), &params).expect("learns"))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
