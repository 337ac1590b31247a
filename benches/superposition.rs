//! The whole mode (a) cycle: kinematics, the closest point over all shapes, the risk, the mixture of
//! eq. (1), the orientation PD and RNEA with two external wrenches.
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{UnitQuaternion, Vector3};
use tact_control::{CycleInput, HeadPose, HeadSample, InstrumentedController};

fn cycle(c: &mut Criterion) {
    let mut controller = tact_testkit::wam_superposition(tact_testkit::wam_params());
    let q = [0.1, 0.6, -0.2, 1.7, 0.1, 0.3, 0.2];
    let qd = [0.1, -0.1, 0.2, 0.1, -0.2, 0.3, 0.1];
    let pose = HeadPose::new(
        Vector3::new(0.5, 0.3, 0.9),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 3.0),
    );
    let mut k = 0u64;
    c.bench_function("mode (a) superposition cycle, head at 30 Hz", |b| {
        b.iter(|| {
            k += 1;
            let time = k as f64 * 1e-3;
            let head = k.is_multiple_of(33).then(|| HeadSample::new(time, pose));
            black_box(
                controller.cycle(&CycleInput {
                    time,
                    q: black_box(&q),
                    qd: black_box(&qd),
                    head,
                })[0],
            )
        })
    });
}

criterion_group!(benches, cycle);
criterion_main!(benches);
