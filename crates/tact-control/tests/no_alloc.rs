//! A whole mode (a) control step allocates nothing.
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::Arc;

use nalgebra::{UnitQuaternion, Vector3};
use tact_control::{Controller, ControllerParams, CycleInput, HeadPose, HeadSample, Superposition};
use tact_skill::{LearnParams, Task, learn, synthetic};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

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
    let before = allocations();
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
    let made = allocations() - before;
    assert!(checksum.is_finite());
    assert_eq!(made, 0, "{made} allocations in 3000 control steps");
    let before = allocations();
    let v: Vec<u8> = std::hint::black_box(Vec::with_capacity(8));
    assert!(
        allocations() > before && v.capacity() >= 8,
        "the counter sees allocations"
    );
}
