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
    run_with(setup, kind, disturbance, reference, &RunSettings::default())
}

/// [`run_disturbed`] with `settings` (a set-up's seed of the motion capture's jitter).
pub fn run_with(
    setup: &TaskSetup,
    kind: ControllerKind,
    disturbance: &Disturbance,
    reference: Option<&RunResult>,
    settings: &RunSettings,
) -> RunResult {
    let mut controller = build_controller(kind, setup, &ControllerOptions::default()).unwrap();
    let scene = setup.build_scene().unwrap();
    let path = reference.map(RunResult::as_reference).unwrap_or_default();
    let r = run_on_path(
        &scene,
        setup,
        controller.as_mut(),
        path,
        disturbance,
        settings,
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

/// The robot's name for messages: its URDF's stem.
pub fn robot_name(robot: &RobotSpec) -> String {
    robot
        .urdf
        .file()
        .file_stem()
        .map_or_else(|| "robot".into(), |s| s.to_string_lossy().into_owned())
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

/// The seeds every claim over set-ups runs: each learns the task from its own 7 synthetic demonstrations
/// and draws its own motion-capture jitter.
pub const SEEDS: [u64; 3] = [1, 2, 3];
/// The head offsets from the path of claims 4-6 \[m\].
pub const OFFSETS: [f64; 2] = [0.2, 0.3];
/// The (early, late) phase fractions of claims 4-6: the presets' 0.25 and 0.8, each moved by 0.05, one
/// pair both earlier and one both later, fixed before any was measured.
pub const PHASES: [(f64, f64); 2] = [(0.2, 0.75), (0.3, 0.85)];

/// One set-up of claims 4-6.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IntrusionSetup {
    pub seed: u64,
    pub offset: f64,
    pub early: f64,
    pub late: f64,
}

impl std::fmt::Display for IntrusionSetup {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "seed {} offset {:.2} m early {:.2} late {:.2}",
            self.seed, self.offset, self.early, self.late
        )
    }
}

/// A claim that failed on a set-up: which claim, under which mode, where, and the measured value against
/// its margin.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    pub claim: &'static str,
    pub mode: &'static str,
    pub setup: String,
    pub detail: String,
}

/// Fails the test unless the failures are exactly `known` (claim, mode, set-up), each of which the
/// docs/results.md and papers/calinon2010 state with its reason: a claim that starts holding on a listed set-up
/// fails the test as much as one that stops holding on another.
pub fn assert_failures(robot: &RobotSpec, failures: &[Failure], known: &[(&str, &str, &str)]) {
    println!("{}: {} failing set-ups", robot_name(robot), failures.len());
    for f in failures {
        println!("  FAIL {} {} {}: {}", f.claim, f.mode, f.setup, f.detail);
    }
    let found: Vec<(&str, &str, &str)> = failures
        .iter()
        .map(|f| (f.claim, f.mode, f.setup.as_str()))
        .collect();
    let unexpected: Vec<_> = found.iter().filter(|f| !known.contains(f)).collect();
    let resolved: Vec<_> = known.iter().filter(|k| !found.contains(k)).collect();
    assert!(
        unexpected.is_empty() && resolved.is_empty(),
        "{}: claims failing on set-ups not listed as known: {unexpected:?}; listed but now holding: {resolved:?}",
        robot_name(robot)
    );
}

/// Claims 4, 5 and 6 (Fig. 1) on the tray, over [`SEEDS`] × [`OFFSETS`] × [`PHASES`], both modes: the
/// deviation early vs late and looking away vs watching, and the slow-down near the user. Every margin
/// holds on every set-up, or the set-up is returned as a failure.
pub fn claims4_5_6_over_setups(robot: &RobotSpec) -> Vec<Failure> {
    let mut failures = Vec::new();
    for seed in SEEDS {
        let s = TaskSetup::synthetic_for(robot, Task::Tray, 7, seed).unwrap();
        let settings = RunSettings {
            seed,
            ..RunSettings::default()
        };
        for kind in MODES {
            let reference = run_with(&s, kind, &Scenario::None.into(), None, &settings);
            for offset in OFFSETS {
                for (early, late) in PHASES {
                    let setup = IntrusionSetup {
                        seed,
                        offset,
                        early,
                        late,
                    };
                    let dev = |head_at, gaze| {
                        let scenario = Scenario::Intrude {
                            head_at,
                            head_offset: offset,
                            gaze,
                        };
                        run_with(&s, kind, &scenario.into(), Some(&reference), &settings).metrics
                    };
                    let early_away = dev(early, Gaze::Away);
                    let late_away = dev(late, Gaze::Away);
                    let early_toward = dev(early, Gaze::Toward);
                    let late_toward = dev(late, Gaze::Toward);
                    let mut fail = |claim, detail: String| {
                        failures.push(Failure {
                            claim,
                            mode: kind.name(),
                            setup: setup.to_string(),
                            detail,
                        })
                    };
                    let ratio = early_away.max_deviation_m / late_away.max_deviation_m;
                    println!(
                        "{} {}: {setup}: early/late away {:.1}/{:.1} mm ({ratio:.2}, margin 2), watching {:.1}/{:.1} mm; min α {:.2}; completes {:?} (undisturbed {:?}), final error {:.1} mm; task success {}/{}/{}/{}",
                        robot_name(robot),
                        kind.name(),
                        early_away.max_deviation_m * 1e3,
                        late_away.max_deviation_m * 1e3,
                        early_toward.max_deviation_m * 1e3,
                        late_toward.max_deviation_m * 1e3,
                        early_away.min_phase_rate,
                        early_away.completion_time_s,
                        reference.metrics.completion_time_s,
                        early_away.final_error_m * 1e3,
                        early_away.quality.task_success,
                        late_away.quality.task_success,
                        early_toward.quality.task_success,
                        late_toward.quality.task_success,
                    );
                    // Claim 4, margin: the early user deviates the tray at least twice as far as the
                    // late one ("far more").
                    if ratio.is_nan() || ratio < 2.0 {
                        fail("claim4", format!("early/late {ratio:.2} < 2"));
                    }
                    // Claim 5, margin: looking away deviates at least 5 times as far as watching, early
                    // and late.
                    for (phase, away, toward) in [
                        ("early", &early_away, &early_toward),
                        ("late", &late_away, &late_toward),
                    ] {
                        let r = away.max_deviation_m / toward.max_deviation_m;
                        if r.is_nan() || r <= 5.0 {
                            fail("claim5", format!("{phase}: away/watching {r:.2} <= 5"));
                        }
                    }
                    // Claim 6, margins: α dips below 0.6 α_max near the early user, the movement
                    // completes at least 0.5 s later than undisturbed, within 2 cm of its goal.
                    let alpha_max = 2.0;
                    let undisturbed = reference.metrics.completion_time_s.unwrap();
                    let done = early_away.completion_time_s;
                    if !(early_away.min_phase_rate < 0.6 * alpha_max
                        && done.is_some_and(|d| d > undisturbed + 0.5)
                        && early_away.final_error_m < 0.02)
                    {
                        fail(
                            "claim6",
                            format!(
                                "min α {:.2} (< 1.2), completed {done:?} (> {:.2}), final error {:.1} mm (< 20)",
                                early_away.min_phase_rate,
                                undisturbed + 0.5,
                                early_away.final_error_m * 1e3
                            ),
                        );
                    }
                }
            }
        }
    }
    failures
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

/// The forces of claim 7 \[N\].
pub const FORCES: [f64; 4] = [5.0, 10.0, 15.0, 20.0];

/// Claim 7 (Fig. 5, bottom): a constant force parallel to the table deforms the ironing motion more
/// than the same force applied vertically, at every force of [`FORCES`], over [`SEEDS`], both modes.
/// Only a parallel push under which the ironing succeeds counts (`tact_sim::quality`): a run that leaves
/// the task is a failure of the claim there, whatever its ratio.
pub fn claim7_over_setups(robot: &RobotSpec) -> Vec<Failure> {
    let mut failures = Vec::new();
    for seed in SEEDS {
        let s = TaskSetup::synthetic_for(robot, Task::Ironing, 7, seed).unwrap();
        let settings = RunSettings {
            seed,
            ..RunSettings::default()
        };
        for kind in MODES {
            let reference = run_with(&s, kind, &Scenario::None.into(), None, &settings);
            for force in FORCES {
                let push = |direction| {
                    run_with(
                        &s,
                        kind,
                        &Scenario::Push { force, direction }.into(),
                        Some(&reference),
                        &settings,
                    )
                    .metrics
                };
                let (parallel, vertical) =
                    (push(PushDirection::Parallel), push(PushDirection::Vertical));
                let ratio = parallel.max_deviation_m / vertical.max_deviation_m;
                println!(
                    "{} {}: seed {seed}, {force} N push deforms the motion {:.1} mm parallel (task {}{:?}), {:.1} mm vertical (task {}{:?}), ratio {ratio:.1} (margin 1.5)",
                    robot_name(robot),
                    kind.name(),
                    parallel.max_deviation_m * 1e3,
                    parallel.quality.task_success,
                    parallel.quality.task_failures,
                    vertical.max_deviation_m * 1e3,
                    vertical.quality.task_success,
                    vertical.quality.task_failures,
                );
                let setup = format!("seed {seed} force {force} N");
                if !parallel.quality.task_success {
                    failures.push(Failure {
                        claim: "claim7",
                        mode: kind.name(),
                        setup: setup.clone(),
                        detail: format!(
                            "the parallel push leaves the task ({:?}, {:.1} mm off the path)",
                            parallel.quality.task_failures,
                            parallel.max_deviation_m * 1e3
                        ),
                    });
                } else if ratio.is_nan() || ratio < 1.5 {
                    failures.push(Failure {
                        claim: "claim7",
                        mode: kind.name(),
                        setup,
                        detail: format!("parallel/vertical {ratio:.2} < 1.5"),
                    });
                }
            }
        }
    }
    failures
}
