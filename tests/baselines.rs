//! The baseline strategies' defining behaviours (docs/method.md §3.4), in closed loop on the WAM at
//! 1 kHz: `impedance` has one stiffness everywhere, `distance-only` ignores the gaze, `ssm` stops before
//! the protective separation distance is crossed, and `task-only` never reacts. Each test prints its
//! numbers next to what it checks.
use std::sync::Arc;

use tact::control::{Baseline, BaselineController};
use tact::risk::SeparationParams;
use tact::sim::controllers::{ControllerKind, ControllerOptions, build_controller, task_params};
use tact::sim::run::{RunResult, RunSettings, TaskSetup};
use tact::sim::scenario::{Gaze, Scenario};
use tact::skill::Task;
use tact::study::{Disturbance, run_on_path};

fn tray() -> TaskSetup {
    let robot = tact_testkit::wam();
    TaskSetup::synthetic(robot, Task::Tray, 7, 1).unwrap()
}

fn run(setup: &TaskSetup, kind: ControllerKind, scenario: Scenario) -> (RunResult, RunResult) {
    let scene = setup.build_scene().unwrap();
    let go = |path: tact::sim::run::ReferencePath<'_>, d: &Disturbance| {
        let mut c = build_controller(kind, setup, &ControllerOptions::default()).unwrap();
        run_on_path(&scene, setup, c.as_mut(), path, d, &RunSettings::default())
            .unwrap()
            .run
    };
    let reference = go(Default::default(), &Disturbance::from(Scenario::None));
    let disturbed = go(reference.as_reference(), &Disturbance::from(scenario));
    (reference, disturbed)
}

fn intrude(head_at: f64, head_offset: f64, gaze: Gaze) -> Scenario {
    Scenario::Intrude {
        head_at,
        head_offset,
        gaze,
    }
}

#[test]
fn impedance_has_the_same_stiffness_everywhere() {
    let setup = tray();
    let params = task_params(&setup);
    let skill = Arc::clone(&setup.skill);
    let c = BaselineController::new(
        Baseline::Impedance { stiffness: None },
        Arc::clone(&setup.robot),
        Arc::clone(&skill),
        params,
    )
    .unwrap();
    let kappa = skill.mean_stiffness();
    assert_eq!(
        c.baseline(),
        &Baseline::Impedance {
            stiffness: Some(kappa)
        }
    );
    let used = c.superposition().task().skill();
    let (mut learned, mut constant) = ([0.0; 9], [0.0; 9]);
    let (mut lo, mut hi, mut worst) = (f64::INFINITY, 0.0f64, 0.0f64);
    for k in 0..=200 {
        let t = skill.phase_duration() * k as f64 / 200.0;
        skill.stiffness_at(t, &mut learned).unwrap();
        used.stiffness_at(t, &mut constant).unwrap();
        let (eig, _) = tact::skill::learn::symmetric_eigen(&learned, 3).unwrap();
        lo = lo.min(eig.iter().copied().fold(f64::INFINITY, f64::min));
        hi = hi.max(eig.iter().copied().fold(0.0, f64::max));
        for (i, v) in constant.iter().enumerate() {
            let want = if i % 4 == 0 { kappa } else { 0.0 };
            worst = worst.max((v - want).abs());
        }
    }
    println!(
        "impedance: κ = {kappa} 1/s² at every phase (largest departure {worst:.1e}); the learned K̂(t) spans \
         eigenvalues {lo:.0} to {hi:.0}"
    );
    assert!(worst < 1e-9 * kappa, "{worst}");
    assert!(hi > 2.0 * lo, "the learned stiffness varies: {lo} to {hi}");
    // In closed loop it carries the tray to the goal.
    let (reference, _) = run(&setup, ControllerKind::Impedance, Scenario::None);
    let m = &reference.metrics;
    println!(
        "impedance, tray, nobody near: completed at {:?} s, final error {:.4} m",
        m.completion_time_s, m.final_error_m
    );
    assert!(
        m.completion_time_s.is_some() && m.final_error_m < 0.02,
        "{m:?}"
    );
}

#[test]
fn distance_only_ignores_the_gaze() {
    let setup = tray();
    let deviation = |kind, gaze| run(&setup, kind, intrude(0.25, 0.3, gaze)).1.metrics;
    let (d_away, d_toward) = (
        deviation(ControllerKind::DistanceOnly, Gaze::Away),
        deviation(ControllerKind::DistanceOnly, Gaze::Toward),
    );
    let (p_away, p_toward) = (
        deviation(ControllerKind::Superposition, Gaze::Away),
        deviation(ControllerKind::Superposition, Gaze::Toward),
    );
    println!(
        "early intrusion, deviation looking away / watching: distance-only {:.4} / {:.4} m, the paper {:.4} / \
         {:.4} m; paper risk integral under distance-only {:.4} / {:.4} s",
        d_away.max_deviation_m,
        d_toward.max_deviation_m,
        p_away.max_deviation_m,
        p_toward.max_deviation_m,
        d_away.risk_integral_s,
        d_toward.risk_integral_s
    );
    assert!(
        (d_away.max_deviation_m - d_toward.max_deviation_m).abs() < 1e-9,
        "the gaze changed what distance-only did"
    );
    assert!(
        p_away.max_deviation_m > 2.0 * p_toward.max_deviation_m,
        "the paper's reaction depends on the gaze (claim 5)"
    );
    // r_d is r at ω = π, its largest value over the gaze: distance-only reacts at least as strongly as
    // the paper to a user facing away (who is not at exactly ω = π as the robot moves past).
    assert!(
        d_away.max_deviation_m >= p_away.max_deviation_m - 1e-9,
        "{} < {}",
        d_away.max_deviation_m,
        p_away.max_deviation_m
    );
    // The reported r stays the paper's: smaller for the attentive user.
    assert!(d_toward.risk_integral_s < d_away.risk_integral_s);
}

#[test]
fn ssm_stops_before_the_protective_distance_is_crossed() {
    let setup = tray();
    // The head stands 0.12 m beside the middle of the path, looking away: without safety the robot
    // passes inside the protective distance.
    let scenario = intrude(0.5, 0.12, Gaze::Away);
    let p = SeparationParams::default();
    let at_rest = p.protective_distance(0.0, 0.0);
    let (_, task_only) = run(&setup, ControllerKind::TaskOnly, scenario);
    let (_, ssm) = run(&setup, ControllerKind::Ssm, scenario);
    let (t, s) = (&task_only.metrics, &ssm.metrics);
    println!(
        "S_p at rest {at_rest:.3} m; closest true approach: task-only {:.4} m, ssm {:.4} m; ssm stopped {:.3} s, \
         completed {:?}",
        t.min_head_distance_m, s.min_head_distance_m, s.stopped_s, s.completion_time_s
    );
    assert!(
        t.min_head_distance_m < at_rest,
        "the scenario must bring the unprotected robot inside S_p"
    );
    // Measured on the bare geometry: the collision margin is the slack the stop may use.
    assert!(
        s.min_head_distance_m >= at_rest,
        "ssm crossed the protective distance: {} < {at_rest}",
        s.min_head_distance_m
    );
    assert!(s.stopped_s > 0.0, "ssm never stopped");
    // The head stands too near the path to pass it at any speed: the protective stop holds until the
    // run's time limit, as the standard asks (the task does not complete).
    assert!(s.completion_time_s.is_none());
    assert!(s.fallbacks == 0 && s.joint_limit_violation_rad == 0.0);
    // The stopping time T_s of the defaults: from the first halted cycle until the tool is at rest.
    let log = &ssm.log;
    let halted = log.iter().position(|r| r.phase_rate == 0.0).unwrap();
    let speed = |k: usize| {
        let (a, b) = (log[k - 1].tool, log[k].tool);
        let d: f64 = (0..3).map(|i| (b[i] - a[i]).powi(2)).sum::<f64>().sqrt();
        d / (log[k].t - log[k - 1].t)
    };
    let at_halt = speed(halted.max(1));
    let rest = (halted.max(1)..log.len())
        .find(|&k| speed(k) < 0.01)
        .unwrap();
    let stopping = log[rest].t - log[halted].t;
    println!(
        "ssm: halted at t = {:.3} s at {at_halt:.3} m/s; tool under 1 cm/s {stopping:.3} s later (T_s = {} s)",
        log[halted].t, p.stopping_time
    );
    assert!(stopping <= p.stopping_time, "{stopping} > T_s");
}

#[test]
fn task_only_never_reacts() {
    let setup = tray();
    let (reference, disturbed) = run(
        &setup,
        ControllerKind::TaskOnly,
        intrude(0.25, 0.3, Gaze::Away),
    );
    let alpha_max = tact_testkit::wam_params().monitor.risk.max_phase_rate;
    let m = &disturbed.metrics;
    println!(
        "task-only, early inattentive user: deviation {:.2e} m, min α {} 1/s, risk integral {:.3} s",
        m.max_deviation_m, m.min_phase_rate, m.risk_integral_s
    );
    assert!(m.max_deviation_m < 1e-9, "{}", m.max_deviation_m);
    assert_eq!(m.min_phase_rate, alpha_max);
    assert!(m.risk_integral_s > 0.05, "the paper's r is still reported");
    assert_eq!(reference.tool_path.len(), disturbed.tool_path.len());
}
