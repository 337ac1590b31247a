//! Torques a real arm accepts (docs/method.md §3.4, §4.10): on the simulated Panda, whose own limit is
//! 1000 N·m/s per joint (libfranka refuses a faster command with a reflex), every controller's torque
//! changes by at most that much per second in every cycle, through the closest point's changes of link
//! (heads crossing the path), tracking dropouts, 1 m jumps of the motion capture and mode (b)'s
//! protective reaction (a head crossing at 1.6 m/s). Mode (a) and the baselines built on it clamp their
//! torque to the robot's rate ([`tact::control::ControllerParams::torque_rate_limit`]), mode (b)'s QP
//! poses it as a hard limit; f_O is ramped between links and into and out of a lost head, so that the
//! limiter rarely has to act.
use tact::sim::RobotSpec;
use tact::sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact::sim::run::{RunSettings, TaskSetup};
use tact::sim::scenario::{Gaze, Scenario, ScenarioFile};
use tact::skill::Task;
use tact::study::{Disturbance, Reference};

/// The Panda's limit [N·m/s], and the allowance for round-off in |τ(k) − τ(k−1)|/dt.
const LIMIT: f64 = 1000.0;
const ROUND_OFF: f64 = 1e-6;

fn scenarios() -> Vec<(&'static str, Disturbance)> {
    let file = |name: &str| {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios/faults")
            .join(name);
        Disturbance::from(ScenarioFile::read(&path).unwrap().spec)
    };
    vec![
        (
            "walk-through",
            Disturbance::from(Scenario::preset("walk-through").unwrap()),
        ),
        (
            "crossing at 1.6 m/s",
            Disturbance::from(Scenario::WalkThrough {
                head_offset: 0.0,
                gaze: Gaze::Away,
                head_speed: 1.6,
            }),
        ),
        (
            "tracking-dropout",
            Disturbance::from(Scenario::preset("tracking-dropout").unwrap()),
        ),
        ("dropout-2s", file("dropout-2s.toml")),
        ("jumps-1m", file("jumps-1m.toml")),
    ]
}

#[test]
fn every_controller_keeps_the_pandas_torque_rate_in_every_cycle() {
    let setup: TaskSetup = tact_testkit::sim::setup_for(&RobotSpec::panda(), Task::Tray, 1);
    assert_eq!(setup.torque_rate_limit, Some(LIMIT));
    let scene = setup.build_scene().unwrap();
    let settings = RunSettings::default();
    let mut failures = Vec::new();
    let mut reactions = 0;
    for kind in [
        ControllerKind::Superposition,
        ControllerKind::QpStrict,
        ControllerKind::QpWeighted,
        ControllerKind::DistanceOnly,
        ControllerKind::Ssm,
    ] {
        let options = ControllerOptions {
            barrier: kind.is_qp(),
            ..ControllerOptions::default()
        };
        let mut c = build_controller(kind, &setup, &options).unwrap();
        let reference = Reference::run(&scene, &setup, c.as_mut(), &settings).unwrap();
        for (name, d) in scenarios() {
            let r = reference
                .disturbed(&scene, &setup, c.as_mut(), &d, &settings)
                .unwrap()
                .run;
            let m = &r.metrics;
            println!(
                "{} / {name}: torque rate at most {:.1} N·m/s; {} protective reaction(s)",
                kind.name(),
                m.max_torque_rate_nm_per_s,
                m.protective_reactions
            );
            reactions += m.protective_reactions;
            if m.max_torque_rate_nm_per_s > LIMIT * (1.0 + ROUND_OFF) {
                failures.push(format!(
                    "{} / {name}: {:.1} N·m/s",
                    kind.name(),
                    m.max_torque_rate_nm_per_s
                ));
            }
        }
    }
    assert!(
        reactions > 0,
        "no protective reaction: the reactions went untested"
    );
    assert!(
        failures.is_empty(),
        "over the Panda's torque rate: {failures:#?}"
    );
}
