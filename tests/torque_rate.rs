//! Torques a real arm accepts (docs/method.md §3.4, §4.10): on the simulated Panda, whose own limit is
//! 1000 N·m/s per joint (libfranka refuses a faster command with a reflex), every controller's torque
//! changes by at most that much per second in every cycle, through the closest point's changes of link
//! (heads crossing the path), tracking dropouts, 1 m jumps of the motion capture and mode (b)'s
//! protective reaction (a head crossing at 1.6 m/s). Mode (a) and the baselines built on it clamp their
//! torque to the robot's rate ([`tact::control::ControllerParams::torque_rate_limit`]), mode (b)'s QP
//! poses it as a hard limit; f_O is ramped between links and into and out of a lost head, so that the
//! limiter rarely has to act.
use tact::control::Controller;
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

/// The largest |Δτ_i|/dt of `controller` held at the Panda's ready pose (q̇ = 0) while a head at 30 Hz
/// moves at 1 m/s from `from` to `to` (0.8 m apart) and is then lost (no sample from 0.8 s on, stale
/// from 0.9 s); and the number of changes of the closest point's link seen.
fn user_loop(controller: &mut dyn Controller, from: [f64; 3], to: [f64; 3]) -> (f64, usize) {
    use tact::control::CycleInput;
    let q = tact::robot::panda::READY;
    let dt = 1e-3;
    let mut tau = [0.0; 7];
    let mut last: Option<[f64; 7]> = None;
    let (mut fastest, mut switches, mut link) = (0.0f64, 0, None);
    for k in 0..1500 {
        let t = k as f64 * dt;
        let s = (t / 0.8).min(1.0);
        let at = [0, 1, 2].map(|i| from[i] + s * (to[i] - from[i]));
        let frame = k % 33 == 0 && t < 0.8;
        let head = frame.then(|| tact_testkit::head_at(t, at, std::f64::consts::PI));
        controller.step(
            &CycleInput {
                time: t,
                q: &q,
                qd: &[0.0; 7],
                head,
            },
            &mut tau,
        );
        if let Some(prev) = last {
            for (a, b) in tau.iter().zip(prev) {
                fastest = fastest.max((a - b).abs() / dt);
            }
        }
        last = Some(tau);
        let now = controller
            .instrumented()
            .and_then(|i| i.telemetry().closest_link);
        if link.is_some() && now.is_some() && now != link {
            switches += 1;
        }
        link = now.or(link);
    }
    (fastest, switches)
}

#[test]
fn a_users_loop_on_the_panda_sees_no_step_at_a_link_switch_or_a_lost_head() {
    use std::sync::Arc;
    use tact::control::{
        ControllerParams, Prioritized, PrioritizedParams, RobotDescription, Superposition,
    };
    let robot = tact_testkit::panda();
    let skill = tact_testkit::tray_skill();
    let params = ControllerParams::for_robot(&RobotDescription::panda());
    let mut a = Superposition::new(Arc::clone(&robot), Arc::clone(&skill), params.clone()).unwrap();
    let mut b = Prioritized::new(robot, skill, params, PrioritizedParams::default()).unwrap();
    // Vertical and horizontal sweeps past the wrist (the flange is near (0.31, 0, 0.59) at the ready
    // pose); the first along which mode (a)'s closest point changes link is the test's.
    let sweeps = [
        ([0.55, 0.0, 1.0], [0.55, 0.0, 0.2]),
        ([0.3, 0.3, 1.0], [0.3, 0.3, 0.2]),
        ([0.3, -0.4, 0.75], [0.3, 0.4, 0.75]),
        ([0.6, -0.4, 0.5], [0.6, 0.4, 0.5]),
        ([0.0, 0.3, 1.0], [0.0, 0.3, 0.2]),
    ];
    let (from, to) = sweeps
        .into_iter()
        .find(|(from, to)| {
            a.reset();
            user_loop(&mut a, *from, *to).1 > 0
        })
        .expect("a sweep past a change of link");
    for (name, c) in [
        ("mode (a)", &mut a as &mut dyn Controller),
        ("mode (b)", &mut b),
    ] {
        c.reset();
        let (fastest, switches) = user_loop(c, from, to);
        println!(
            "{name}, head from {from:?} to {to:?} then lost: {switches} link switch(es), torque rate at \
             most {fastest:.1} N·m/s"
        );
        assert!(switches > 0, "{name}: the sweep never changed link");
        assert!(fastest <= LIMIT * (1.0 + ROUND_OFF), "{name}: {fastest}");
    }
}
