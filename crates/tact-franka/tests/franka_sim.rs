//! tact-franka against franka-sim (a MuJoCo-backed server of the Franka network protocol, FCI v10, on
//! models/fr3.xml) over loopback: a movement run through the session, and each bad input refused with
//! what was expected. The servers come from `scripts/franka-sim-server` (`make test` sets up its
//! environment first).
use std::path::PathBuf;
use std::time::Duration;

use tact_control::{Controller, CycleInput, Instrumented};

use franka::RealtimeConfig;
use tact_franka::head::HeadFeed;
use tact_franka::link::{Arm, Link, LinkError, check_served};
use tact_franka::session::{self, SessionSettings};
use tact_sim::RobotSpec;
use tact_sim::controllers::{ControllerKind, build_controller};
use tact_sim::scenario::ScenarioPlan;
use tact_skill::Task;
use tact_testkit::franka_sim::{SimServer, root};

fn connect(server: &SimServer) -> Link {
    Link::connect(&server.address(), Arm::Fr3, RealtimeConfig::Ignore).unwrap()
}

/// The tray under mode (a) through the whole session: the start pose reached by the joint motion, the
/// movement completed within the task's 2 cm, no command past 1000 N·m/s, the cycles recorded.
#[test]
fn the_tray_runs_to_completion_on_franka_sim() {
    let server = SimServer::start(None);
    let link = connect(&server);
    assert_eq!(link.server_version(), 10);
    let spec = RobotSpec::fr3();
    let setup = tact_testkit::sim::setup_for(&spec, Task::Tray, 1);
    let controller =
        build_controller(ControllerKind::Superposition, &setup, &Default::default()).unwrap();
    let plan = ScenarioPlan::undisturbed(setup.duration());
    let settings = SessionSettings::default();
    let run = session::run(
        &link,
        &setup,
        controller,
        &plan,
        HeadFeed::Scenario,
        Default::default(),
        &settings,
    )
    .unwrap();
    let m = &run.result.metrics;
    let c = run.counts;
    println!(
        "approach {:.2} s; {:.2} s of control in {:.2} s wall; {c:?}; completed at {:?} s, final error \
         {:.1} mm, callback p50 {:.1} µs p99 {:.1} µs max {:.1} µs",
        run.approach_s,
        run.controller_s,
        run.wall_s,
        m.completion_time_s,
        m.final_error_m * 1e3,
        m.cycle_us.p50,
        m.cycle_us.p99,
        m.cycle_us.max
    );
    assert!(run.preflight.start_distance > 0.1, "{:?}", run.preflight);
    assert!(m.completion_time_s.is_some(), "{m:?}");
    assert!(m.final_error_m < 0.02, "{m:?}");
    assert_eq!(m.fallbacks, 0);
    assert!(c.peak_command_rate <= 1000.0 * (1.0 + 1e-12), "{c:?}");
    assert_eq!(c.non_finite, 0);
    assert_eq!(c.unrecorded, 0);
    assert_eq!(run.result.log.len() as u64, c.cycles);
    assert!(run.head_samples > 0);
}

/// An address no robot answers at: a name that resolves nowhere (RFC 6761's `.invalid`), and an address
/// routed nowhere (TEST-NET-1, RFC 5737; this machine's network answers it with a refusal, a robot's
/// network with a timeout: either is named with the address and the port expected).
#[test]
fn an_unreachable_address_is_named() {
    let e = Link::connect("no-such-robot.invalid", Arm::Fr3, RealtimeConfig::Ignore).unwrap_err();
    println!("{e}");
    assert!(matches!(e, LinkError::Unreachable { .. }), "{e:?}");
    assert!(
        e.to_string().contains("no-such-robot.invalid") && e.to_string().contains("1337"),
        "{e}"
    );
    let e = Link::connect("192.0.2.1", Arm::Fr3, RealtimeConfig::Ignore).unwrap_err();
    println!("{e}");
    assert!(
        matches!(e, LinkError::Unreachable { .. } | LinkError::Refused { .. }),
        "{e:?}"
    );
    assert!(
        e.to_string().contains("192.0.2.1") && e.to_string().contains("1337"),
        "{e}"
    );
}

#[test]
fn a_refused_connection_is_named() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let address = format!("127.0.0.1:{port}");
    let e = Link::connect(&address, Arm::Fr3, RealtimeConfig::Ignore).unwrap_err();
    println!("{e}");
    assert!(matches!(e, LinkError::Refused { .. }), "{e:?}");
    assert!(e.to_string().contains(&address), "{e}");
}

/// The Panda speaks FCI v5; franka-sim serves v10.
#[test]
fn a_protocol_version_mismatch_is_named() {
    let server = SimServer::start(None);
    let e = Link::connect(&server.address(), Arm::Panda, RealtimeConfig::Ignore).unwrap_err();
    println!("{e}");
    match e {
        LinkError::Version {
            expected, served, ..
        } => assert_eq!((expected, served), (5, 10)),
        other => panic!("{other:?}"),
    }
}

/// franka-sim serving an FR3 whose link 4 is 10 % heavier: refused, naming the body and both masses;
/// and nothing is commanded (the session stops at its preflight).
#[test]
fn a_model_mismatch_is_named_and_nothing_moves() {
    let text = std::fs::read_to_string(root().join("models/fr3.urdf")).unwrap();
    let heavier = text.replace(r#"<mass value="2.6156"/>"#, r#"<mass value="2.87716"/>"#);
    assert_ne!(heavier, text);
    let file = std::env::temp_dir().join(format!("tact-fr3-heavier-{}.urdf", std::process::id()));
    std::fs::write(&file, heavier).unwrap();
    let server = SimServer::start(Some(&file));
    let link = connect(&server);
    let spec = RobotSpec::fr3();
    let setup = tact_testkit::sim::setup_for(&spec, Task::Tray, 1);
    let before = link.joint_positions().unwrap();
    let controller =
        build_controller(ControllerKind::Superposition, &setup, &Default::default()).unwrap();
    let plan = ScenarioPlan::undisturbed(setup.duration());
    let e = session::run(
        &link,
        &setup,
        controller,
        &plan,
        HeadFeed::Scenario,
        Default::default(),
        &Default::default(),
    )
    .unwrap_err();
    println!("{e}");
    let message = e.to_string();
    assert!(matches!(e, LinkError::Model { .. }), "{e:?}");
    assert!(
        message.contains("joint 4") && message.contains("2.87716") && message.contains("2.6156"),
        "{message}"
    );
    assert_eq!(message.matches("its mass").count(), 1, "{message}");
    let after = link.joint_positions().unwrap();
    let moved = before
        .iter()
        .zip(&after)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(moved < 1e-3, "the arm moved {moved} rad");
    let _ = std::fs::remove_file(file);
}

/// Franka's own FR3 description (franka_description's URDF, as franka-sim bundles it) agrees with
/// models/fr3.urdf, which takes its kinematics from it and its inertias from Menagerie: the two
/// published sources agree within the check's tolerances.
#[test]
fn franka_descriptions_fr3_agrees_with_models_fr3() {
    let lib = root().join(".venv-franka-sim/lib");
    let bundled: PathBuf = std::fs::read_dir(&lib)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path().join("site-packages/franka_sim/models/fr3.urdf"))
        .find(|p| p.exists())
        .expect("franka-sim's bundled fr3.urdf (scripts/franka-sim-env)");
    let text = std::fs::read_to_string(bundled).unwrap();
    check_served(&text, &tact_robot::fr3::model().unwrap()).unwrap();
    let panda = tact_robot::panda::model().unwrap();
    assert!(matches!(
        check_served(&text, &panda),
        Err(LinkError::Model { .. })
    ));
}

#[test]
fn a_start_pose_out_of_reach_is_refused_with_the_distance() {
    let server = SimServer::start(None);
    let link = connect(&server);
    let spec = RobotSpec::fr3();
    let setup = tact_testkit::sim::setup_for(&spec, Task::Tray, 1);
    let settings = SessionSettings {
        max_approach: 0.1,
        ..SessionSettings::default()
    };
    let e = session::preflight(&link, &setup, &settings).unwrap_err();
    println!("{e}");
    match &e {
        LinkError::StartTooFar {
            distance, allowed, ..
        } => {
            assert!(*distance > 0.1 && *allowed == 0.1, "{e:?}");
            assert!(e.to_string().contains(&format!("{distance:.3} rad")), "{e}");
        }
        other => panic!("{other:?}"),
    }
    // A start pose outside the arm's range.
    let mut outside = setup.clone();
    outside.q_start[5] = 0.3;
    let e = session::preflight(&link, &outside, &SessionSettings::default()).unwrap_err();
    println!("{e}");
    assert!(
        matches!(e, LinkError::StartOutOfRange { joint: 6, .. }),
        "{e:?}"
    );
}

/// A fault injected into tact's controller from `at` s of the run on.
#[derive(Clone, Copy)]
enum Fault {
    /// The callback is late once by this long (the control computer stalled).
    Stall(Duration),
    /// The torque asks for this much more on a joint (a user's controller gone wrong).
    Push { joint: usize, torque: f64 },
}

struct Faulty<C> {
    inner: C,
    at: f64,
    fault: Fault,
    stalled: bool,
}

impl<C: Controller> Controller for Faulty<C> {
    fn step(&mut self, input: &CycleInput<'_>, torques: &mut [f64]) {
        self.inner.step(input, torques);
        if input.time < self.at {
            return;
        }
        match self.fault {
            Fault::Stall(late) if !self.stalled => {
                self.stalled = true;
                std::thread::sleep(late);
            }
            Fault::Stall(_) => {}
            Fault::Push { joint, torque } => torques[joint] += torque,
        }
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.stalled = false;
    }

    fn instrumented(&self) -> Option<&dyn Instrumented> {
        self.inner.instrumented()
    }
}

/// The tray under mode (a) on a franka-sim started with `options`, `fault` injected at 0.5 s: the
/// run must end mid-movement with the robot's error. Checks what every such end must show (the
/// cycles recorded until then, each command within 1 N·m of the last, the arm stopped) and returns
/// the error's message, the reflexes named and the controller time the run ended at.
fn run_into(options: &[&str], fault: Fault) -> (String, Vec<&'static str>, f64) {
    const AT: f64 = 0.5;
    let server = SimServer::start_with(None, options);
    let link = connect(&server);
    let spec = RobotSpec::fr3();
    let setup = tact_testkit::sim::setup_for(&spec, Task::Tray, 1);
    let inner =
        build_controller(ControllerKind::Superposition, &setup, &Default::default()).unwrap();
    let controller = Faulty {
        inner,
        at: AT,
        fault,
        stalled: false,
    };
    let plan = ScenarioPlan::undisturbed(setup.duration());
    let e = session::run(
        &link,
        &setup,
        controller,
        &plan,
        HeadFeed::Scenario,
        Default::default(),
        &SessionSettings::default(),
    )
    .unwrap_err();
    let message = e.to_string();
    println!("{message}");
    let LinkError::Ended { error, run } = e else {
        panic!(
            "not ended mid-run: {e:?}\nserver log:\n{}",
            server.log_text()
        );
    };
    let LinkError::Robot { errors, mode, .. } = *error else {
        panic!("not the robot's error: {error:?}");
    };
    assert_eq!(mode, "Reflex", "{message}");
    // Ended mid-movement, at the fault: the cycles until then recorded, none after.
    let c = run.counts;
    let ended = run.controller_s;
    assert!(
        ended >= AT - 1e-9 && ended < setup.duration() * 0.5,
        "ended at {ended} s"
    );
    assert!(run.result.metrics.completion_time_s.is_none());
    assert_eq!(run.result.log.len() as u64, c.cycles);
    assert_eq!(c.unrecorded, 0);
    assert_eq!(c.non_finite, 0);
    // Every command sent is the rate-limited τ − g(q) tact computed: within 1 N·m of the previous
    // one (1000 N·m/s over 1 ms), the first within 1 N·m of 0.
    assert!(c.peak_command_rate <= 1000.0 * (1.0 + 1e-12), "{c:?}");
    // The arm is stopped: the robot's own controller holds it where it is, within 2 s. Measured by
    // the position over 0.2 s windows (at most 0.2 mrad, a mean 1 mrad/s), not the velocity:
    // franka-sim's hold chatters at about ±0.08 rad/s around a fixed pose (1e-5 rad of amplitude);
    // after the joint-velocity reflex the hold brings the arm to rest in about 0.6 s.
    let mut previous = link.joint_positions().unwrap();
    let mut held_after = None;
    for k in 1..=10 {
        std::thread::sleep(Duration::from_millis(200));
        let now = link.joint_positions().unwrap();
        let drift = now
            .iter()
            .zip(&previous)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        previous = now;
        if drift < 2e-4 {
            held_after = Some(0.2 * k as f64);
            break;
        }
    }
    println!("held after {held_after:?} s");
    assert!(
        held_after.is_some(),
        "the arm still moves 2 s after the end"
    );
    (message, errors, ended)
}

/// The control computer late by 50 ms mid-run (50 states unanswered; the robot stops after 20 in a
/// row): the run ends with the communication constraint named and what the robot expected.
#[test]
fn a_late_reply_mid_run_ends_with_the_communication_constraint_named() {
    let (message, errors, ended) = run_into(
        &["--enforce-comm-constraints"],
        Fault::Stall(Duration::from_millis(50)),
    );
    assert_eq!(errors, ["communication_constraints_violation"], "{message}");
    assert!(
        message.contains("expected a command answering each state within its 1 ms cycle"),
        "{message}"
    );
    // The stall is the last cycle's: the run ended at it, not later.
    assert!(ended < 0.5 + 0.1, "ended at {ended} s");
}

/// A controller asking joint 1 for 40 N·m more from mid-run on: the arm speeds up until the robot's
/// joint-velocity reflex ends the run, named with what the robot expected.
#[test]
fn a_reflex_mid_run_ends_the_run_with_the_reflex_named() {
    let (message, errors, _) = run_into(
        &["--enforce-motion-limits"],
        Fault::Push {
            joint: 0,
            torque: 40.0,
        },
    );
    assert!(
        message.contains("motion aborted by reflex") && !errors.is_empty(),
        "{message}"
    );
    for name in &errors {
        assert!(
            message.contains(&format!("{name}: the robot expected")),
            "{message}"
        );
    }
}
