//! Issue 6's closed-loop checks beyond the paper's claims: the task clock under a motion-capture dropout,
//! and the distance barrier of mode (b) on the intrusion and walk-through scenarios.

use tact::sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact::sim::run::{RunResult, RunSettings, TaskSetup};
use tact::sim::scenario::{Scenario, ScenarioPlan};
use tact::skill::Task;
use tact::study::{Disturbance, run_paired};

fn setup(task: Task) -> TaskSetup {
    tact_testkit::sim::wam_setup(task)
}

fn simulate(
    s: &TaskSetup,
    kind: ControllerKind,
    options: ControllerOptions,
    scenario: Scenario,
) -> (RunResult, ScenarioPlan) {
    let mut c = build_controller(kind, s, &options).unwrap();
    let scene = s.build_scene().unwrap();
    let disturbance = Disturbance::from(scenario);
    let pair = run_paired(&scene, s, c.as_mut(), &disturbance, &RunSettings::default()).unwrap();
    let plan = pair.reference.plan(s, &disturbance);
    (pair.run().run.clone(), plan)
}

#[test]
fn the_clock_stops_while_the_head_is_lost_and_the_task_then_completes() {
    let s = setup(Task::Tray);
    for kind in [ControllerKind::Superposition, ControllerKind::QpStrict] {
        let (r, plan) = simulate(
            &s,
            kind,
            ControllerOptions::default(),
            Scenario::preset("tracking-dropout").unwrap(),
        );
        let (lost, back) = plan.dropouts[0];
        // Stale 0.1 s after the last frame was captured (at most one frame period before `lost`), and α
        // ramped to 0 over the next 0.05 s (tact-risk's `lost`): frozen from 0.16 s after `lost`.
        let from = lost + 0.1 + 0.05 + 0.01;
        let frozen: Vec<_> = r
            .log
            .iter()
            .filter(|row| row.t >= from && row.t < back)
            .collect();
        // The dropout lasts 15 % of the 3 s movement: about 0.29 s of it frozen.
        assert!(frozen.len() > 250, "{} frozen steps", frozen.len());
        let first = frozen[0].phase_time;
        let drift = frozen
            .iter()
            .map(|row| (row.phase_time - first).abs())
            .fold(0.0, f64::max);
        assert!(
            drift < 1e-12,
            "{}: the phase time moved {drift} s while the head was lost",
            kind.name()
        );
        assert!(
            frozen
                .iter()
                .all(|row| row.risk == 1.0 && row.phase_rate == 0.0)
        );
        let m = &r.metrics;
        assert!(
            r.log
                .iter()
                .all(|row| row.tau.iter().all(|t| t.is_finite()))
        );
        assert!(
            m.joint_limit_violation_rad < 1e-3,
            "{}: joint limits passed by {}",
            kind.name(),
            m.joint_limit_violation_rad
        );
        let done = m.completion_time_s.expect("the task resumes and completes");
        println!(
            "{}: phase frozen for {:.2} s, completed at {done:.2} s, final error {:.1} mm",
            kind.name(),
            back - lost - 0.11,
            m.final_error_m * 1e3
        );
        // Margin: ends within 2 cm of its goal.
        assert!(
            m.final_error_m < 0.02,
            "{}: final error {}",
            kind.name(),
            m.final_error_m
        );
    }
}

#[test]
fn the_barrier_keeps_the_head_beyond_d_min() {
    let d_min = tact::control::PrioritizedParams::default().barrier_distance;
    let margin = tact_testkit::wam_params().collision_margin;
    let with_barrier = ControllerOptions {
        barrier: true,
        ..ControllerOptions::default()
    };
    for task in [Task::Tray, Task::Ironing] {
        let s = setup(task);
        for name in [
            "early-attentive",
            "early-inattentive",
            "late-attentive",
            "late-inattentive",
            "walk-through",
        ] {
            let (r, _) = simulate(
                &s,
                ControllerKind::QpStrict,
                with_barrier,
                Scenario::preset(name).unwrap(),
            );
            // The barrier acts on the distance the controller measures: to the geometry inflated by the
            // margin, from the latest head sample (30 Hz, 20 ms late). That distance must stay beyond d_min
            // (tolerance 1 mm for the discrete-time barrier). The true distance, from the head's pose at
            // each step, lags it by the head's speed times the sample's age, and is reported beside it.
            let measured = r
                .log
                .iter()
                .map(|row| row.distance)
                .fold(f64::INFINITY, f64::min);
            let truth = r.metrics.min_head_distance_m - margin;
            println!(
                "{task:?} {name}: measured distance ≥ {measured:.3} m, true ≥ {truth:.3} m (d_min {d_min})"
            );
            assert!(
                measured >= d_min - 1e-3,
                "{task:?} {name}: the measured distance came to {measured} m"
            );
        }
        // A head walking straight through the path at about 0.9 m/s, starting beside the robot's start:
        // the barrier keeps it farther than without, but not always beyond d_min (the arm cannot always
        // outrun it within its torque and rate limits). Measured, and reported; the margin checked is
        // that the barrier gains at least 3 cm of closest approach.
        let crossing = Scenario::WalkThrough {
            head_offset: 0.0,
            gaze: tact::sim::scenario::Gaze::Away,
            head_speed: tact::sim::scenario::DEFAULT_HEAD_SPEED,
        };
        let (guarded, _) = simulate(&s, ControllerKind::QpStrict, with_barrier, crossing);
        let (free, _) = simulate(
            &s,
            ControllerKind::QpStrict,
            ControllerOptions::default(),
            crossing,
        );
        let (g, f) = (
            guarded.metrics.min_head_distance_m - margin,
            free.metrics.min_head_distance_m - margin,
        );
        let (gm, fm) = (&guarded.metrics, &free.metrics);
        println!(
            "{task:?} head crossing the path: closest approach {g:.3} m with the barrier, {f:.3} m without; \
             robot approaching at {:.3} and {:.3} m/s there; {} and {} cycles inside d_min; {} and {} cycles \
             of contact while approaching",
            gm.approach_speed_at_closest_m_per_s,
            fm.approach_speed_at_closest_m_per_s,
            gm.cycles_inside_protective_distance,
            fm.cycles_inside_protective_distance,
            gm.contact_while_approaching,
            fm.contact_while_approaching
        );
        // The barrier never lets the robot run into the head.
        assert_eq!(gm.contact_while_approaching, 0, "{task:?}");
        // Inside d_min means within d_min + margin of the head's centre: the count agrees with the
        // closest approach.
        assert_eq!(
            gm.cycles_inside_protective_distance > 0,
            g < 0.15,
            "{task:?}"
        );
        assert_eq!(
            fm.cycles_inside_protective_distance > 0,
            f < 0.15,
            "{task:?}"
        );
        assert!(
            g > f + 0.03,
            "{task:?}: {g} with the barrier vs {f} without"
        );
    }
}
