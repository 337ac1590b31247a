//! tact-franka against franka-sim (a MuJoCo-backed server of the Franka network protocol, FCI v10, on
//! models/fr3.xml) over loopback: a movement run through the session, and each bad input refused with
//! what was expected. The servers come from `scripts/franka-sim-server` (`make test` sets up its
//! environment first).
use std::path::PathBuf;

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
