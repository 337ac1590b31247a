//! tact-franka against franka-sim (a MuJoCo-backed server of the Franka network protocol, FCI v10) over
//! loopback: the connection, the served model, the joint motion and the torque loop.
mod common;

use std::sync::Arc;

use franka::RealtimeConfig;
use tact_franka::link::{Arm, Link};
use tact_franka::{HeadSlot, TorqueCycle};
use tact_sim::RobotSpec;
use tact_sim::controllers::{ControllerKind, build_controller};
use tact_skill::Task;

#[test]
fn the_torque_loop_runs_on_franka_sim() {
    let server = common::SimServer::start(None);
    let link = Link::connect(&server.address(), Arm::Fr3, RealtimeConfig::Ignore).unwrap();
    assert_eq!(link.server_version(), 10);
    let spec = RobotSpec::fr3();
    let setup = tact_testkit::sim::setup_for(&spec, Task::Tray, 1);
    link.check_model(&setup.robot).unwrap();
    let q = link.joint_positions().unwrap();
    println!("q at connection {q:?}");
    let started = std::time::Instant::now();
    let d = link.move_to(&setup.q_start.clone().try_into().unwrap(), 1.0).unwrap();
    println!("moved to the start in {d:.2} s ({:.2} s wall)", started.elapsed().as_secs_f64());
    let q = link.joint_positions().unwrap();
    println!("q at start {q:?} vs {:?}", setup.q_start);
    let controller = build_controller(ControllerKind::Superposition, &setup, &Default::default()).unwrap();
    let mut cycle = TorqueCycle::new(controller, Arc::clone(&setup.robot), Arc::new(HeadSlot::new()), 1000.0, 20000);
    let started = std::time::Instant::now();
    let r = link.run_torque(&mut cycle, |c| c.time() >= 2.0);
    println!("run: {r:?} in {:.2} s wall, counts {:?}", started.elapsed().as_secs_f64(), cycle.counts());
    let (samples, counts, _) = cycle.finish();
    let mut periods: Vec<f64> = samples.iter().map(|s| s.period).collect();
    periods.sort_by(f64::total_cmp);
    println!("{} samples, periods p50 {} max {}; {counts:?}", samples.len(), periods[periods.len()/2], periods[periods.len()-1]);
    let last = samples.last().unwrap();
    println!("last q {:?} phase {}", last.q, last.telemetry.phase_time);
    r.unwrap();
}
