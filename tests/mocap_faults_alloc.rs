//! Issue 14 item 3: the control cycle stays allocation-free with the tracker's filter fed a faulty
//! motion capture. Each cycle runs what `tact_sim::run` runs per step on the head: the scenario plan's
//! true pose and visibility, the simulated motion capture with every fault on at once (dropouts, loss,
//! latency with jitter, out-of-order and repeated stamps, NaN poses, 1 m jumps), and a mode (a) step
//! (the tracker, its constant-velocity filter with its jump gate, the risk, the torque): no cycle
//! allocates. (Mode (b) adds only Clarabel's own allocations: tests/prioritized_alloc.rs.)

use tact::control::InstrumentedController;
use tact_alloc_count::{CountingAllocator, count_allocations};
use tact_control::{CycleInput, Superposition};
use tact_sim::mocap::{MocapSettings, MotionCapture};
use tact_sim::scenario::{Dropout, GazeSpec, Head, ScenarioPlan, ScenarioSpec, Tracking, Waypoint};
use tact_skill::Task;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn the_cycle_with_a_faulty_motion_capture_does_not_allocate() {
    let robot = tact_testkit::wam();
    let skill = tact_testkit::skill(Task::Tray, 6, 3);
    let mut controller = Superposition::new(robot, skill, tact_testkit::wam_params()).unwrap();
    let spec = ScenarioSpec {
        times: tact_sim::scenario::Times::Seconds,
        head: Head::Waypoints(vec![
            Waypoint {
                t: 0.0,
                position: [0.9, 0.6, 0.9],
            },
            Waypoint {
                t: 3.0,
                position: [0.5, -0.4, 0.9],
            },
        ]),
        gaze: Some(GazeSpec::AlongWalk),
        pushes: Vec::new(),
        tracking: Tracking {
            dropouts: vec![Dropout {
                start: 1.0,
                duration: 0.5,
            }],
            loss: 0.2,
            latency: Some(0.06),
            latency_jitter: 0.03,
            out_of_order: 0.2,
            duplicates: 0.2,
            nan_poses: 0.1,
            jumps: 0.1,
            jump_size: 1.0,
            window: None,
        },
        payload: None,
        controller: serde_json::Map::new(),
    };
    spec.validate().unwrap();
    let plan = ScenarioPlan::from_spec(&spec, 3.0, &[], 1e-3);
    let mut mocap = MotionCapture::with_faults(MocapSettings::default(), 7, plan.faults);
    let q = [0.1, 0.6, -0.2, 1.7, 0.1, 0.3, 0.2];
    let qd = [0.1, -0.1, 0.2, 0.1, -0.2, 0.3, 0.1];
    let (mut total, mut samples) = (0u64, 0u64);
    let mut checksum = 0.0;
    for k in 0..4000 {
        let time = k as f64 * 1e-3;
        let (made, tau) = count_allocations(|| {
            let pose = plan.head_pose(time);
            let head = mocap.poll(time, &pose, plan.visible(time));
            samples += u64::from(head.is_some());
            controller.cycle(&CycleInput {
                time,
                q: &q,
                qd: &qd,
                head,
            })[1]
        });
        checksum += tau;
        assert_eq!(made, 0, "cycle {k}: {made} allocations");
        total += made;
    }
    let faults = mocap.fault_counts();
    println!("4000 cycles, {samples} frames delivered, faults {faults:?}: {total} allocations");
    assert!(checksum.is_finite());
    assert!(faults.lost > 0 && faults.nan > 0 && faults.jumped > 0);
    assert!(faults.reordered > 0 && faults.duplicated > 0 && faults.delayed > 0);
}
