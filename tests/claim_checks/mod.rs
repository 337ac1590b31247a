//! The paper's claims (docs/method.md §7, claims 1-7) on a simulated robot in closed loop at 1 kHz, under
//! each control mode: `tests/claims.rs` runs them on the WAM, `tests/claims_panda.rs` on the Panda, with the
//! same margins. Every check prints its numbers and states its margin next to the value it checks; the
//! margins are what the claims say (issue 11), not fitted per mode or robot. Every mode (b) run is checked
//! to have been in charge: no cycle fell back to mode (a)'s torque.
#![allow(dead_code)]
use std::sync::Arc;

use nalgebra::Vector3;
use rand::SeedableRng;
use rand::rngs::StdRng;
use tact::sim::RobotSpec;
use tact::sim::controllers::{ControllerKind, ControllerOptions, build_controller};
use tact::sim::run::{RunResult, RunSettings, TaskSetup};
use tact::sim::scenario::{Gaze, PushDirection, Scenario};
use tact::skill::Task;
use tact::study::{Disturbance, run_on_path};
use tact_figures::measure::{resample, spread};

/// The modes every claim is checked under.
pub const MODES: [ControllerKind; 2] = [ControllerKind::Superposition, ControllerKind::QpStrict];

/// `task` learned from 7 synthetic demonstrations (seed 1) with the robot's stiffness range and placed on it.
pub fn setup(robot: &RobotSpec, task: Task) -> TaskSetup {
    TaskSetup::synthetic_for(robot, task, 7, 1).unwrap()
}

fn run_scenario(
    setup: &TaskSetup,
    kind: ControllerKind,
    scenario: Scenario,
    reference: Option<&RunResult>,
) -> RunResult {
    run_disturbed(setup, kind, &scenario.into(), reference)
}

/// Runs `disturbance` on the path of `reference` (none: the undisturbed run) through tact-study, and
/// checks that mode (b), when it is the controller, never fell back.
fn run_disturbed(
    setup: &TaskSetup,
    kind: ControllerKind,
    disturbance: &Disturbance,
    reference: Option<&RunResult>,
) -> RunResult {
    let mut controller = build_controller(kind, setup, &ControllerOptions::default()).unwrap();
    let scene = setup.build_scene().unwrap();
    let path = reference.map_or(&[][..], |r| r.tool_path.as_slice());
    let r = run_on_path(
        &scene,
        setup,
        controller.as_mut(),
        path,
        disturbance,
        &RunSettings::default(),
    )
    .unwrap()
    .run;
    assert_eq!(
        r.metrics.fallbacks,
        0,
        "{}: {:?} fell back to mode (a) in {} cycles",
        kind.name(),
        disturbance,
        r.metrics.fallbacks
    );
    r
}

fn intrude(head_at: f64, gaze: Gaze) -> Scenario {
    Scenario::Intrude {
        head_at,
        head_offset: tact::sim::scenario::DEFAULT_OFFSET,
        gaze,
    }
}

/// Claim 1 (Fig. 3): stochastic reproductions on the robot vary along the movement like the
/// demonstrations: loose in transport, tight at the end.
pub fn claim1_stochastic_reproductions_vary_like_the_demonstrations(robot: &RobotSpec) {
    let base = setup(robot, Task::Tray);
    let demos = tact::skill::synthetic::generate(Task::Tray, 7, 1).unwrap();
    let steps = (base.duration() / 0.001) as usize;
    let demo_paths: Vec<_> = demos.iter().map(|d| resample(d, steps)).collect();
    let (demo_mid, demo_end) = (
        spread(&demo_paths, steps, 0.35, 0.6),
        spread(&demo_paths, steps, 0.9, 1.0),
    );
    for kind in MODES {
        let mut rng = StdRng::seed_from_u64(3);
        let mut paths = Vec::new();
        for _ in 0..6 {
            let mu = base.skill.sample_attractors(&mut rng).unwrap();
            let skill = Arc::new(tact_figures::sim::with_attractors(&base.skill, mu).unwrap());
            let s = TaskSetup {
                skill,
                ..base.clone()
            };
            paths.push(run_scenario(&s, kind, Scenario::None, None).tool_path);
        }
        let (mid, end) = (
            spread(&paths, steps, 0.35, 0.6),
            spread(&paths, steps, 0.9, 1.0),
        );
        println!(
            "{}: reproductions spread {:.1} mm mid-transport, {:.1} mm at the end; demonstrations {:.1} mm and {:.1} mm",
            kind.name(),
            mid * 1e3,
            end * 1e3,
            demo_mid * 1e3,
            demo_end * 1e3
        );
        // Margin: the spread in transport is at least 3 times the spread at the end, as in the
        // demonstrations (where it is far more).
        assert!(demo_mid > 3.0 * demo_end);
        assert!(mid > 3.0 * end, "{}: mid {mid} vs end {end}", kind.name());
    }
}

/// Deflection of the tool under a small constant push along `dir` over `window` (fractions of the
/// movement), against the undisturbed run: the mean distance between the two paths over the window.
fn deflection(
    setup: &TaskSetup,
    kind: ControllerKind,
    reference: &RunResult,
    force: Vector3<f64>,
    window: (f64, f64),
) -> f64 {
    let (a, b) = (window.0 * setup.duration(), window.1 * setup.duration());
    let r = run_disturbed(
        setup,
        kind,
        &Disturbance::push(force, a, b),
        Some(reference),
    );
    // Settled part of the window: its second half.
    let (i0, i1) = (((a + b) / 2.0 / 0.001) as usize, (b / 0.001) as usize);
    (i0..i1)
        .map(|i| (r.tool_path[i] - reference.tool_path[i]).norm())
        .sum::<f64>()
        / (i1 - i0) as f64
}

/// Claim 2 (Fig. 4): the tray task is compliant in transport and stiff near the end. The learned
/// stiffness says so, and the robot in closed loop yields more to the same push in transport.
pub fn claim2_tray_is_compliant_in_transport_and_stiff_at_the_end(robot: &RobotSpec) {
    let s = setup(robot, Task::Tray);
    // The softest direction of K̂(t) and its stiffness.
    let softest = |t: f64| {
        let mut k = [0.0; 9];
        s.skill.stiffness_at(t, &mut k).unwrap();
        let e = nalgebra::Matrix3::from_row_slice(&k).symmetric_eigen();
        let i = e.eigenvalues.imin();
        (e.eigenvalues[i], e.eigenvectors.column(i).into_owned())
    };
    let d = s.duration();
    let ((mid, mid_dir), (end, end_dir)) = (softest(0.45 * d), softest(0.95 * d));
    println!("softest stiffness {mid:.1} mid-transport, {end:.1} at the end");
    // Margin: at the end the softest direction is at least 1.5 times stiffer than mid-transport.
    assert!(end > 1.5 * mid);
    for kind in MODES {
        let reference = run_scenario(&s, kind, Scenario::None, None);
        // The same 5 N push along the softest direction of each phase.
        let transport = deflection(&s, kind, &reference, 5.0 * mid_dir, (0.35, 0.55));
        let final_part = deflection(&s, kind, &reference, 5.0 * end_dir, (0.85, 1.05));
        println!(
            "{}: 5 N push deflects the tray {:.1} mm in transport, {:.1} mm at the end",
            kind.name(),
            transport * 1e3,
            final_part * 1e3
        );
        // Margin: the same push deflects at least 1.2 times more in transport.
        assert!(
            transport > 1.2 * final_part,
            "{}: {transport} vs {final_part}",
            kind.name()
        );
    }
}

/// Claim 3 (Fig. 5): the ironing stiffness ellipsoids are flat: stiff vertically, compliant in the
/// table plane.
pub fn claim3_ironing_is_stiff_vertically_and_compliant_in_the_plane(robot: &RobotSpec) {
    let s = setup(robot, Task::Ironing);
    let d = s.skill.phase_duration();
    for k in 0..=10 {
        let t = d * k as f64 / 10.0;
        let mut m = [0.0; 9];
        s.skill.stiffness_at(t, &mut m).unwrap();
        let k_hat = nalgebra::Matrix3::from_row_slice(&m);
        let e = k_hat.symmetric_eigen();
        let stiffest = e.eigenvectors.column(e.eigenvalues.imax()).into_owned();
        let angle = stiffest.z.abs().clamp(0.0, 1.0).acos().to_degrees();
        // The stiffness along z and the largest stiffness of any direction in the table plane.
        let vertical = k_hat[(2, 2)];
        let plane = k_hat
            .fixed_view::<2, 2>(0, 0)
            .into_owned()
            .symmetric_eigen()
            .eigenvalues
            .max();
        println!(
            "t = {t:.2} s: vertical {vertical:.0} 1/s², in the plane at most {plane:.0} 1/s² ({:.2} of it), stiffest axis {angle:.1}° from vertical",
            plane / vertical
        );
        // Margins: in the plane at most half the vertical stiffness, and the stiffest axis within 5° of
        // vertical, at every tenth of the movement.
        assert!(plane <= 0.5 * vertical, "t = {t:.2}: {plane} vs {vertical}");
        assert!(
            angle < 5.0,
            "t = {t:.2}: stiffest axis {angle:.1}° from vertical"
        );
    }
}

/// Claims 4, 5 and 6 (Fig. 1) on the tray: deviation early vs late and looking away vs watching, and
/// the slow-down near the user.
pub fn claims4_5_6_intrusions_on_the_tray(robot: &RobotSpec) {
    let s = setup(robot, Task::Tray);
    for kind in MODES {
        let reference = run_scenario(&s, kind, Scenario::None, None);
        let dev = |head_at, gaze| {
            run_scenario(&s, kind, intrude(head_at, gaze), Some(&reference)).metrics
        };
        let early_away = dev(tact::sim::scenario::EARLY, Gaze::Away);
        let late_away = dev(tact::sim::scenario::LATE, Gaze::Away);
        let early_toward = dev(tact::sim::scenario::EARLY, Gaze::Toward);
        let late_toward = dev(tact::sim::scenario::LATE, Gaze::Toward);
        println!(
            "{}: deviation early/late looking away {:.1}/{:.1} mm, watching {:.1}/{:.1} mm; min α early away {:.2}",
            kind.name(),
            early_away.max_deviation_m * 1e3,
            late_away.max_deviation_m * 1e3,
            early_toward.max_deviation_m * 1e3,
            late_toward.max_deviation_m * 1e3,
            early_away.min_phase_rate
        );
        // Claim 4, margin: the early user deviates the tray at least twice as far as the late one ("far
        // more"). With the authors' stiffness range [100, 200] and ρ = 1e-3 m² this was 1.01-1.05.
        println!(
            "{}: claim 4, early/late {:.2} (margin 2)",
            kind.name(),
            early_away.max_deviation_m / late_away.max_deviation_m
        );
        assert!(
            early_away.max_deviation_m >= 2.0 * late_away.max_deviation_m,
            "{}",
            kind.name()
        );
        // Claim 5, margin: looking away deviates at least 5 times as far as watching, early and late.
        assert!(
            early_away.max_deviation_m > 5.0 * early_toward.max_deviation_m,
            "{}",
            kind.name()
        );
        assert!(
            late_away.max_deviation_m > 5.0 * late_toward.max_deviation_m,
            "{}",
            kind.name()
        );
        // Claim 6, margins: α dips below 0.6 α_max near the user, the movement completes, at least 0.5 s
        // later than undisturbed, and ends within 2 cm of its goal.
        let alpha_max = 2.0;
        assert!(
            early_away.min_phase_rate < 0.6 * alpha_max,
            "{}",
            kind.name()
        );
        let done = early_away
            .completion_time_s
            .expect("the movement completes");
        let undisturbed = reference.metrics.completion_time_s.unwrap();
        assert!(
            done > undisturbed + 0.5,
            "{}: {done} vs {undisturbed}",
            kind.name()
        );
        assert!(
            early_away.final_error_m < 0.02,
            "{}: {}",
            kind.name(),
            early_away.final_error_m
        );
    }
}

/// A user who stands beside the goal for the rest of the run, looking away, 0.1 to 0.3 m from the path:
/// the tray is stiff there, so it still ends within 2 cm of its goal (the static deflection against the
/// whole repulsion is f_max/(m_T κ_max) = 1 cm, `tact_control::sizing`).
pub fn a_late_user_beside_the_goal_does_not_keep_the_tray_from_it(robot: &RobotSpec) {
    let s = setup(robot, Task::Tray);
    for kind in MODES {
        let reference = run_scenario(&s, kind, Scenario::None, None);
        for offset in [0.1, 0.2, 0.3] {
            let scenario = Scenario::Intrude {
                head_at: 1.0,
                head_offset: offset,
                gaze: Gaze::Away,
            };
            let m = run_scenario(&s, kind, scenario, Some(&reference)).metrics;
            println!(
                "{}: user {offset:.1} m beside the goal: final error {:.1} mm (margin 20), completed {:?}, min α {:.2}",
                kind.name(),
                m.final_error_m * 1e3,
                m.completion_time_s,
                m.min_phase_rate
            );
            assert!(
                m.final_error_m < 0.02,
                "{} at {offset}: {}",
                kind.name(),
                m.final_error_m
            );
        }
    }
}

/// Claim 7 (Fig. 5, bottom): a constant force parallel to the table deforms the ironing motion more
/// than the same force applied vertically, at every force from 5 to 20 N.
pub fn claim7_ironing_yields_more_to_a_parallel_push(robot: &RobotSpec) {
    let s = setup(robot, Task::Ironing);
    for kind in MODES {
        let reference = run_scenario(&s, kind, Scenario::None, None);
        for force in [5.0, 10.0, 15.0, 20.0] {
            let push = |direction| {
                run_scenario(
                    &s,
                    kind,
                    Scenario::Push { force, direction },
                    Some(&reference),
                )
                .metrics
            };
            let (parallel, vertical) =
                (push(PushDirection::Parallel), push(PushDirection::Vertical));
            println!(
                "{}: {force} N push deforms the motion {:.1} mm parallel, {:.1} mm vertical, ratio {:.1} (margin 1.5)",
                kind.name(),
                parallel.max_deviation_m * 1e3,
                vertical.max_deviation_m * 1e3,
                parallel.max_deviation_m / vertical.max_deviation_m
            );
            // Margin: at least 1.5 times more in the plane.
            assert!(
                parallel.max_deviation_m >= 1.5 * vertical.max_deviation_m,
                "{} at {force} N",
                kind.name()
            );
        }
    }
}
