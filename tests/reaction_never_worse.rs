//! Mode (b)'s protective reaction against its barrier alone (docs/method.md §4.10): over a grid of head
//! speeds (0.3 to 2.0 m/s) and the approach directions of the campaign's families (tact-study's
//! `families`: crossing the path from the robot's left and from its right, walking along the path
//! head-on toward the arm, reaching in toward the robot's base), on the tray task on the WAM and on the
//! Panda, the closest approach of the true head with the reaction is, in every run, at least the
//! barrier's alone less 1 mm.
//!
//! Each family's head is the campaign's ([`Approach`]) at its hardest: its line passes through the
//! path's point at the middle of the movement (offset 0; `reach-in` stops on that point and stands
//! there), it starts 1.2 m up its line ([`tact::study::families::START_M`]) and looks along its walk; the motion
//! capture is the default one (no faults), so that nothing but the head's direction and speed varies.
//!
//! The tolerance, fixed before any run of this grid was measured: the two runs meet the same head path
//! (placed on one undisturbed run) under the same motion capture (same seed), so nothing but the
//! controllers differs; 1 mm is half the breach tolerance (2 mm, the depth by which the barrier may be
//! foreseen breached before the reaction fires) and under the motion capture's noise (σ_m = 2 mm), so a
//! difference below it says nothing about either controller.
//!
//! The CI grid is 4 speeds × 4 families on each robot; the full grid (every 0.1 m/s from 0.3 to 2.0,
//! the tray and the ironing on both robots) runs with
//! `cargo test --release --test reaction_never_worse -- --ignored --nocapture`.
use std::sync::Arc;

use tact::control::{Controller, Prioritized, PrioritizedParams, ProtectiveParams};
use tact::qp::Resolution;
use tact::sim::RobotSpec;
use tact::sim::controllers::{scene_table, task_params};
use tact::sim::run::{RunResult, RunSettings, TaskSetup};
use tact::sim::scenario::{Approach, ApproachLine, GazeSpec, Head, ScenarioSpec, Times};
use tact::sim::scene::TaskObject;
use tact::skill::Task;
use tact::study::families::START_M;
use tact::study::{Disturbance, Reference};

/// The per-run tolerance \[m\] (see the module docs).
const TOLERANCE: f64 = 1e-3;

/// The CI grid's speeds \[m/s\].
const SPEEDS: [f64; 4] = [0.3, 1.0, 1.6, 2.0];

/// Mode (b) strict with the barrier as tact-sim builds it: the scene's table known, the task object's
/// corners kept above it.
fn mode_b(s: &TaskSetup, protective: bool) -> Prioritized {
    let mut p = PrioritizedParams {
        barrier: true,
        protective: ProtectiveParams {
            enabled: protective,
            table: Some(scene_table(s)),
            ..ProtectiveParams::default()
        },
        ..PrioritizedParams::default()
    };
    p.object_points_in_tool = TaskObject::for_task(s.task).bottom_corners_in_tool();
    p.qp.resolution = Resolution::Strict;
    p.qp.solver.time_limit = f64::INFINITY;
    let (robot, skill) = (Arc::clone(&s.robot), Arc::clone(&s.skill));
    Prioritized::new(robot, skill, task_params(s), p).unwrap()
}

/// The campaign's families, by name: the line the head walks and how far past the path's point it
/// ends (negative: short of it).
const FAMILIES: [(&str, ApproachLine, f64); 4] = [
    ("cross-left", ApproachLine::World([0.0, -1.0, 0.0]), START_M),
    ("cross-right", ApproachLine::World([0.0, 1.0, 0.0]), START_M),
    ("walk-along", ApproachLine::AgainstPath, START_M),
    ("reach-in", ApproachLine::TowardRobot, 0.0),
];

/// The family's head at `speed`, through the path's point at the middle of the movement.
fn approach(along: ApproachLine, beyond: f64, speed: f64) -> Disturbance {
    Disturbance::from(ScenarioSpec {
        times: Times::Phase,
        head: Head::Approach(Approach {
            at: 0.5,
            offset: 0.0,
            speed,
            start: START_M,
            beyond,
            along,
        }),
        gaze: Some(GazeSpec::AlongWalk),
        ..ScenarioSpec::default()
    })
}

fn transitions(r: &RunResult) -> String {
    let m = &r.metrics;
    format!(
        "{} fired, {} retreats, {} holds, {} re-entries, {} failed, {} failed resumes, {} escalations",
        m.protective_reactions,
        m.protective_retreats,
        m.protective_holds,
        m.protective_re_entries,
        m.protective_failed_retreats,
        m.protective_failed_resumes,
        m.protective_escalations
    )
}

/// What a grid measured: the points at which the reaction came closer than the barrier alone less the
/// tolerance (by name), and the number of points at which it fired.
struct Outcome {
    closer: Vec<String>,
    fired: usize,
}

/// Runs every family at every speed on `setup`, both controllers on the same head paths.
fn grid(label: &str, s: &TaskSetup, speeds: &[f64]) -> Outcome {
    let scene = s.build_scene().unwrap();
    let settings = RunSettings::default();
    // One undisturbed run places every head, so that both controllers meet the same head path.
    let mut alone = mode_b(s, false);
    let mut reacting = mode_b(s, true);
    let reference = Reference::run(&scene, s, &mut alone, &settings).unwrap();
    let (mut closer, mut fired) = (Vec::new(), 0);
    for &speed in speeds {
        for (name, along, beyond) in FAMILIES {
            let d = approach(along, beyond, speed);
            let run = |c: &mut dyn Controller| {
                reference
                    .disturbed(&scene, s, c, &d, &settings)
                    .unwrap()
                    .run
            };
            let (a, b) = (run(&mut alone), run(&mut reacting));
            let (da, db) = (a.metrics.min_head_distance_m, b.metrics.min_head_distance_m);
            println!(
                "{label}, {name} at {speed:.1} m/s: closest {db:.4} m with the reaction ({}), {da:.4} m with \
                 the barrier alone; {} and {} cycles inside d_min + margin; contact while approaching {} \
                 and {}",
                transitions(&b),
                b.metrics.cycles_inside_protective_distance,
                a.metrics.cycles_inside_protective_distance,
                b.metrics.contact_while_approaching,
                a.metrics.contact_while_approaching,
            );
            assert_eq!(a.metrics.protective_reactions, 0);
            fired += usize::from(b.metrics.protective_reactions > 0);
            if db < da - TOLERANCE {
                closer.push(format!(
                    "{label}, {name} at {speed:.1} m/s: {db:.4} < {da:.4} m"
                ));
            }
        }
    }
    Outcome { closer, fired }
}

/// Asserts that the points closer with the reaction are exactly `known` (each a prefix of a point's
/// line): any other point failing, or a known one passing, fails.
fn assert_only_known(outcome: &Outcome, known: &[&str]) {
    let unknown: Vec<&String> = outcome
        .closer
        .iter()
        .filter(|f| !known.iter().any(|k| f.starts_with(k)))
        .collect();
    assert!(unknown.is_empty(), "closer with the reaction: {unknown:#?}");
    for k in known {
        assert!(
            outcome.closer.iter().any(|f| f.starts_with(k)),
            "{k} now holds: remove it from the known points"
        );
    }
}

#[test]
fn on_the_wam_the_reaction_never_brings_the_head_closer_than_the_barrier_alone() {
    let s = tact_testkit::sim::wam_setup(Task::Tray);
    let outcome = grid("WAM tray", &s, &SPEEDS);
    assert!(outcome.fired > 0, "the reaction never fired on the grid");
    assert_only_known(&outcome, &[]);
}

#[test]
fn on_the_panda_the_reaction_never_brings_the_head_closer_than_the_barrier_alone() {
    let s = tact_testkit::sim::setup_for(&RobotSpec::panda(), Task::Tray, 1);
    let outcome = grid("Panda tray", &s, &SPEEDS);
    assert!(outcome.fired > 0, "the reaction never fired on the grid");
    assert_only_known(&outcome, &[]);
}

#[test]
#[ignore = "the full grid, minutes: cargo test --release --test reaction_never_worse -- --ignored --nocapture"]
fn over_the_full_grid_the_reaction_never_brings_the_head_closer_than_the_barrier_alone() {
    let speeds: Vec<f64> = (3..=20).map(|k| f64::from(k) / 10.0).collect();
    let mut all = Outcome {
        closer: Vec::new(),
        fired: 0,
    };
    for (label, spec) in [("WAM", RobotSpec::wam()), ("Panda", RobotSpec::panda())] {
        for task in [Task::Tray, Task::Ironing] {
            let s = tact_testkit::sim::setup_for(&spec, task, 1);
            let outcome = grid(&format!("{label} {task:?}"), &s, &speeds);
            all.closer.extend(outcome.closer);
            all.fired += outcome.fired;
        }
    }
    println!(
        "the reaction fired on {} of {} points; closer than the barrier alone on {}: {:#?}",
        all.fired,
        4 * 4 * speeds.len(),
        all.closer.len(),
        all.closer
    );
    assert!(all.fired > 0, "the reaction never fired on the grid");
    // Claims that do not hold, measured: on the WAM, 7 of the 288 points come nearer with the reaction
    // by more than the tolerance, all on the ironing. The walk-along at 0.9, 1.0, 1.3, 1.4 and 1.9 m/s
    // (1.1 to 1.4 mm): the head walks head-on at the iron's height over the table, past the path and into
    // the robot, and both controllers let it inside d_min (0.031 to 0.037 m, on the base's link that
    // joint 1 alone moves). The reach-in at 1.6 and 1.7 m/s (1.9 and 2.9 mm, both beyond d_min +
    // margin): the reach-in's head stops on the path and stands; after the retreat and the hold the
    // resumed task passes it later, on another link, a little nearer than the barrier alone's closest
    // approach, where the barrier's rows ask nothing. Listed so that any other point failing, or one of
    // these passing, fails the test.
    const KNOWN: [&str; 7] = [
        "WAM Ironing, walk-along at 0.9 m/s",
        "WAM Ironing, walk-along at 1.0 m/s",
        "WAM Ironing, walk-along at 1.3 m/s",
        "WAM Ironing, walk-along at 1.4 m/s",
        "WAM Ironing, reach-in at 1.6 m/s",
        "WAM Ironing, reach-in at 1.7 m/s",
        "WAM Ironing, walk-along at 1.9 m/s",
    ];
    assert_only_known(&all, &KNOWN);
}

/// The barrier alone on the Panda tray at the slow heads of docs/results.md ("The Panda at the grid's
/// hardest offset"): with the Panda's torque-rate limit and without it, the closest approaches and contact
/// cycles are printed, and the heads that come inside d_min (a known limitation, not a claim that holds)
/// must be the listed ones. `cargo test --release --test reaction_never_worse -- --ignored --nocapture panda_barrier`
#[test]
#[ignore = "a measurement behind docs/results.md (about 1 min)"]
fn panda_barrier_alone_lets_slow_heads_inside_d_min() {
    let s = tact_testkit::sim::setup_for(&RobotSpec::panda(), Task::Tray, 1);
    let scene = s.build_scene().unwrap();
    let settings = RunSettings::default();
    let d_min = PrioritizedParams::default().barrier_distance;
    let points = [
        ("cross-right", 0.3),
        ("walk-along", 0.3),
        ("cross-right", 0.4),
        ("walk-along", 0.4),
        ("cross-left", 0.5),
    ];
    let mut inside = Vec::new();
    for limited in [true, false] {
        let mut alone = mode_b(&s, false);
        if !limited {
            let mut params = task_params(&s);
            params.torque_rate_limit = None;
            let (robot, skill) = (Arc::clone(&s.robot), Arc::clone(&s.skill));
            alone = Prioritized::new(robot, skill, params, alone.params().clone()).unwrap();
        }
        let reference = Reference::run(&scene, &s, &mut alone, &settings).unwrap();
        for (name, speed) in points {
            let (_, along, beyond) = FAMILIES.into_iter().find(|f| f.0 == name).unwrap();
            let m = reference
                .disturbed(
                    &scene,
                    &s,
                    &mut alone,
                    &approach(along, beyond, speed),
                    &settings,
                )
                .unwrap()
                .run
                .metrics;
            println!(
                "Panda, {name} at {speed} m/s, rate limit {limited}: closest {:.3} m, {} cycles of contact \
                 while approaching, peak torque rate {:.0} N·m/s",
                m.min_head_distance_m, m.contact_while_approaching, m.max_torque_rate_nm_per_s
            );
            assert_eq!(m.contact_while_approaching, 0, "{name} at {speed} m/s");
            inside.push((name, speed, limited, m.min_head_distance_m < d_min));
        }
    }
    // With the further links' rows, the tray's corners above the table and σ_p over the frame, the
    // crossing from the right and the walk-along at 0.4 m/s come inside d_min, with the limit and
    // without it; none has contact while approaching.
    const INSIDE: [(&str, f64, bool); 4] = [
        ("cross-right", 0.4, true),
        ("walk-along", 0.4, true),
        ("cross-right", 0.4, false),
        ("walk-along", 0.4, false),
    ];
    let listed: Vec<_> = inside
        .iter()
        .filter(|p| p.3)
        .map(|p| (p.0, p.1, p.2))
        .collect();
    assert_eq!(
        listed, INSIDE,
        "the heads inside d_min differ from the documented ones"
    );
}
