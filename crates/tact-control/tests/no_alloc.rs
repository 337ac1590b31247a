//! A whole mode (a) control step allocates nothing, nor does an [`Observed`] wrapper around it.
use std::sync::Arc;

use nalgebra::{UnitQuaternion, Vector3};
use tact_control::{
    Controller, ControllerParams, CycleInput, CycleObserver, HeadPose, HeadSample, Observed,
    Superposition,
};
use tact_skill::{LearnParams, Task, learn, synthetic};

#[global_allocator]
static GLOBAL: tact_alloc_count::CountingAllocator = tact_alloc_count::CountingAllocator;

#[test]
fn a_control_step_does_not_allocate() {
    let robot = Arc::new(tact_robot::wam::model().unwrap());
    let demos = synthetic::generate(Task::Tray, 7, 3).unwrap();
    let skill = Arc::new(
        learn(
            &demos,
            &LearnParams {
                states: 6,
                ..LearnParams::default()
            },
        )
        .unwrap(),
    );
    let mut controller = Superposition::new(robot, skill, ControllerParams::default()).unwrap();
    let q = [0.1, 0.6, -0.2, 1.7, 0.1, 0.3, 0.2];
    let qd = [0.1, -0.1, 0.2, 0.1, -0.2, 0.3, 0.1];
    let before = tact_alloc_count::allocations();
    let mut checksum = 0.0;
    for k in 0..3000 {
        let time = k as f64 * 1e-3;
        // 30 Hz motion capture with a dropout in the middle, and one NaN input.
        let head = (k % 33 == 0 && !(1000..1500).contains(&k)).then(|| {
            let p = Vector3::new(0.5, 0.3 + 1e-4 * k as f64, 0.9);
            HeadSample::new(
                time,
                HeadPose::new(p, UnitQuaternion::from_euler_angles(0.0, 0.0, 3.0)),
            )
        });
        let qd_k = if k == 2000 { [f64::NAN; 7] } else { qd };
        checksum += controller.step(&CycleInput {
            time,
            q: &q,
            qd: &qd_k,
            head,
        })[1];
    }
    let made = tact_alloc_count::allocations() - before;
    assert!(checksum.is_finite());
    assert_eq!(made, 0, "{made} allocations in 3000 control steps");

    /// Sums the first joint's torque.
    struct Sum(f64);
    impl CycleObserver<Superposition> for Sum {
        fn after(&mut self, c: &Superposition, _input: &CycleInput<'_>) {
            self.0 += c.torques()[0];
        }
    }
    let mut observed = Observed::new(controller, Sum(0.0));
    let before = tact_alloc_count::allocations();
    for k in 3000..3300 {
        observed.step(&CycleInput {
            time: k as f64 * 1e-3,
            q: &q,
            qd: &qd,
            head: None,
        });
    }
    let made = tact_alloc_count::allocations() - before;
    assert!(observed.observer().0.is_finite());
    assert_eq!(made, 0, "{made} allocations in 300 observed control steps");
    let before = tact_alloc_count::allocations();
    let v: Vec<u8> = std::hint::black_box(Vec::with_capacity(8));
    assert!(
        tact_alloc_count::allocations() > before && v.capacity() >= 8,
        "the counter sees allocations"
    );
}
