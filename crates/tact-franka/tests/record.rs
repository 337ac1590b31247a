//! The robot's run as `tact simulate`'s metrics: every counter the simulation's metrics.json reports
//! is filled from the controller's counts over the recorded cycles, here with the protective reaction
//! made to fire (mode (b) with the barrier, a head 5 cm from the tool, the arm held still so the
//! retreat cannot gain distance).
use std::sync::Arc;

use tact_franka::cycle::{DOF, PERIOD};
use tact_franka::{HeadSlot, TorqueCycle};
use tact_robot::nalgebra::Point3;
use tact_robot::{RobotData, kinematics};
use tact_sim::RobotSpec;
use tact_sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact_sim::metrics::RunCounters;
use tact_sim::run::RunSettings;
use tact_skill::Task;

#[test]
fn every_counter_of_the_reaction_is_reported_from_the_cycles() {
    let spec = RobotSpec::fr3();
    let setup = tact_testkit::sim::setup_for(&spec, Task::Tray, 1);
    let options = ControllerOptions {
        barrier: true,
        ..Default::default()
    };
    let controller = build_controller(ControllerKind::QpStrict, &setup, &options).unwrap();
    let slot = Arc::new(HeadSlot::new());
    let cycles = 1500;
    let mut cycle = TorqueCycle::new(
        controller,
        Arc::clone(&setup.urdf_robot),
        Arc::clone(&slot),
        1000.0,
        cycles,
    );
    let q: [f64; DOF] = setup.q_start.as_slice().try_into().unwrap();
    let qd = [0.0; DOF];
    let mut kin = RobotData::new(&setup.robot);
    kinematics::forward_kinematics(&setup.robot, &mut kin, &q);
    let tool = kin
        .point_in_world(setup.tool_link, &Point3::from(setup.tool_point))
        .coords;
    let head = [tool.x, tool.y + 0.05, tool.z];
    for k in 0..cycles {
        if k % 33 == 0 {
            slot.publish(&tact_testkit::head_at(k as f64 * PERIOD, head, 0.0));
        }
        cycle.step(if k == 0 { 0.0 } else { PERIOD }, &q, &qd);
    }
    let before = cycle.counters_at_start();
    let (samples, _, _) = cycle.finish();
    let after = RunCounters::of(&samples.last().unwrap().telemetry);
    println!("{before:?} -> {after:?}");
    assert!(
        after.protective_reactions >= 1 && after.transitions.retreats >= 1,
        "the reaction did not fire: {after:?}"
    );
    let result = tact_franka::record::run_result(
        &setup,
        &samples,
        &before,
        Vec::new(),
        None,
        Default::default(),
        &RunSettings::default(),
    );
    let m = &result.metrics;
    let t = &after.transitions;
    assert_eq!(
        [
            m.fallbacks,
            m.protective_reactions,
            m.protective_retreats,
            m.protective_holds,
            m.protective_re_entries,
            m.protective_failed_retreats,
            m.protective_failed_resumes,
            m.protective_escalations,
        ],
        [
            after.fallbacks - before.fallbacks,
            after.protective_reactions - before.protective_reactions,
            t.retreats - before.transitions.retreats,
            t.holds - before.transitions.holds,
            t.re_entries - before.transitions.re_entries,
            t.failed_retreats - before.transitions.failed_retreats,
            t.failed_resumes - before.transitions.failed_resumes,
            t.escalations - before.transitions.escalations,
        ]
    );
    assert!(m.protective_s > 0.0, "{m:?}");
}
