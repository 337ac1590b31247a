//! Per-cycle cost of the risk monitor: tracking, indicator and clock (measured ~0.11 µs with a held
//! pose and ~0.13 µs with a new sample, release build, on the 2-core development machine).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use tact_risk::{ClosestPoint, HeadPose, HeadSample, MonitorSettings, RiskMonitor};

fn per_cycle(c: &mut Criterion) {
    let head = HeadPose::looking_along(Vector3::new(0.2, 0.1, 1.5), &Vector3::new(-1.0, 0.3, 0.0));
    let closest = ClosestPoint::new(Vector3::new(0.5, 0.0, 1.2), Vector3::z());

    c.bench_function("monitor update (held pose)", |b| {
        let mut monitor = RiskMonitor::new(MonitorSettings::default()).unwrap();
        monitor.update(0.0, Some(HeadSample::new(0.0, head)), closest);
        let mut k = 0u64;
        b.iter(|| {
            k += 1;
            // Stays below the 0.1 s timeout: the held pose is evaluated every time.
            let now = (k % 90) as f64 * 1e-3;
            let out = monitor.update(black_box(now), None, black_box(closest));
            black_box(out.risk.force);
        })
    });

    c.bench_function("monitor update (new sample)", |b| {
        let mut monitor = RiskMonitor::new(MonitorSettings::default()).unwrap();
        let mut k = 0u64;
        b.iter(|| {
            k += 1;
            let now = k as f64 * 1e-3;
            let sample = HeadSample::new(now, head);
            let out = monitor.update(black_box(now), black_box(Some(sample)), black_box(closest));
            black_box(out.risk.force);
        })
    });
}

criterion_group!(benches, per_cycle);
criterion_main!(benches);
