//! The robot's callback without the robot: tact's controller on the FR3's tray set-up, cycle after
//! cycle, against an independent evaluation of the convention (the command is τ − g(q), each joint's
//! command within 1000 N·m/s·1 ms of the last, from 0), and with no allocation.
use std::sync::Arc;

use tact_control::{Controller, InstrumentedController};
use tact_franka::cycle::{DOF, PERIOD};
use tact_franka::{HeadSlot, TorqueCycle};
use tact_robot::{RobotData, rnea};
use tact_sim::RobotSpec;
use tact_sim::controllers::{ControllerKind, build_controller};
use tact_skill::Task;
use tact_testkit::alloc::{self, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

const RATE: f64 = 1000.0;

/// States along a smooth motion near the tray's start (not a simulation: the callback's arithmetic is
/// what is checked here).
fn state(q0: &[f64], k: usize) -> ([f64; DOF], [f64; DOF]) {
    let t = k as f64 * PERIOD;
    let q = std::array::from_fn(|i| q0[i] + 0.05 * (1.3 * t + i as f64).sin());
    let qd = std::array::from_fn(|i| 0.05 * 1.3 * (1.3 * t + i as f64).cos());
    (q, qd)
}

fn cycle_for(
    kind: ControllerKind,
) -> (
    TorqueCycle<Box<dyn InstrumentedController + Send>>,
    Vec<f64>,
    Arc<HeadSlot>,
) {
    let spec = RobotSpec::fr3();
    let setup = tact_testkit::sim::setup_for(&spec, Task::Tray, 1);
    let controller = build_controller(kind, &setup, &Default::default()).unwrap();
    let slot = Arc::new(HeadSlot::new());
    let cycle = TorqueCycle::new(
        controller,
        Arc::clone(&setup.urdf_robot),
        Arc::clone(&slot),
        spec.torque_rate_limit.unwrap(),
        4000,
    );
    (cycle, setup.q_start.clone(), slot)
}

#[test]
fn the_command_is_tau_minus_gravity_within_the_rate_limit() {
    for kind in [ControllerKind::Superposition, ControllerKind::QpStrict] {
        let (mut cycle, q0, _slot) = cycle_for(kind);
        let model = tact_robot::fr3::model().unwrap();
        let mut data = RobotData::new(&model);
        let mut last = [0.0; DOF];
        let (mut limited, mut exact) = (0, 0);
        for k in 0..3000 {
            let (q, qd) = state(&q0, k);
            let command = cycle.step(if k == 0 { 0.0 } else { PERIOD }, &q, &qd);
            let tau = cycle
                .controller()
                .instrumented()
                .unwrap()
                .torques()
                .to_vec();
            let g = rnea::gravity_torques(&model, &mut data, &q).clone();
            for i in 0..DOF {
                let wanted = tau[i] - g[i];
                let expected = wanted.clamp(last[i] - RATE * PERIOD, last[i] + RATE * PERIOD);
                assert!(
                    (command[i] - expected).abs() <= 1e-12 * wanted.abs().max(1.0),
                    "{kind:?} cycle {k} J{}: command {} expected {expected} (τ {} g {})",
                    i + 1,
                    command[i],
                    tau[i],
                    g[i]
                );
                assert!((command[i] - last[i]).abs() <= RATE * PERIOD * (1.0 + 1e-12));
                if expected == wanted {
                    exact += 1;
                } else {
                    limited += 1;
                }
            }
            last = command;
        }
        let counts = cycle.counts();
        println!("{kind:?}: {counts:?}, {exact} joint-cycles as asked, {limited} rate-limited");
        assert_eq!(counts.cycles, 3000);
        assert_eq!(counts.missed_cycles, 0);
        assert!(counts.peak_command_rate <= RATE * (1.0 + 1e-12));
        assert!(exact > 0, "the command is never τ − g itself");
    }
}

/// A torque step the robot would refuse: the command walks to it at 1 N·m per cycle.
#[test]
fn a_step_in_the_torque_is_ramped_at_the_rate_limit() {
    let (mut cycle, q0, _slot) = cycle_for(ControllerKind::Superposition);
    let (q, qd) = state(&q0, 0);
    let first = cycle.step(0.0, &q, &qd);
    assert!(first.iter().all(|c| c.abs() <= 1.0 + 1e-12), "{first:?}");
    // A missed cycle: the period is 3 ms, the robot still differences consecutive commands.
    let (q, qd) = state(&q0, 3);
    let second = cycle.step(3.0 * PERIOD, &q, &qd);
    for (a, b) in first.iter().zip(&second) {
        assert!((a - b).abs() <= 1.0 + 1e-12);
    }
    assert_eq!(cycle.counts().missed_cycles, 2);
    assert!((cycle.time() - 3.0 * PERIOD).abs() < 1e-15);
}

#[test]
fn a_callback_allocates_nothing() {
    for kind in [ControllerKind::Superposition, ControllerKind::QpStrict] {
        let (mut cycle, q0, slot) = cycle_for(kind);
        let (q, qd) = state(&q0, 0);
        cycle.step(0.0, &q, &qd);
        let before = alloc::allocations();
        let mut checksum = 0.0;
        for k in 1..3000 {
            if k % 33 == 0 {
                slot.publish(&tact_testkit::head_at(
                    k as f64 * PERIOD - 0.02,
                    [0.6, 0.2 + 1e-4 * k as f64, 1.0],
                    3.0,
                ));
            }
            let (q, qd) = state(&q0, k);
            checksum += cycle.step(PERIOD, &q, &qd)[1];
        }
        let made = alloc::allocations() - before;
        assert!(checksum.is_finite());
        assert_eq!(made, 0, "{kind:?}: {made} allocations in 3000 callbacks");
        let (samples, counts, _) = cycle.finish();
        assert_eq!(samples.len(), 3000);
        assert_eq!(counts.unrecorded, 0);
        assert_eq!(samples.iter().filter(|s| s.head.is_some()).count(), 90);
    }
}
