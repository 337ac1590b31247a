//! The control rate (issue 12): one value, `TaskSetup::set_rate`, sets MuJoCo's step and the
//! controllers' `ControllerParams::control_period`. At 250 Hz, 500 Hz, 1 kHz and 2 kHz, under mode (a)
//! and mode (b) strict: the limits hold (torque limits in both modes; mode (b) also its torque-rate limit
//! per second, the joint speed limits and the position limits), the undisturbed tray and ironing
//! complete, and the claims' orderings stay (claims 4 and 5 on the tray, claim 7 on the ironing, with
//! the margins of `tests/claims.rs`). Every test prints its numbers.
//!
//! The speed limits in the ironing: the iron's sole slides on the napkin in frictional contact, which
//! the QP's one-step prediction (q̈ = M⁻¹(τ − h)) does not see, and the light wrist rides its speed limit
//! there (mode (a), which has no limits, turns J5 and J7 at up to 2.6 rad/s against their 2.5): the
//! contact kicks J7 past its limit by up to 0.27 rad/s at 1 kHz (0.19 at 500 Hz and 2 kHz, none at
//! 250 Hz; with the table lowered out of reach J7 stays 0.30 rad/s below it). So the ironing's speed
//! limits are checked against an allowance for contact of 0.4 rad/s, the tray's (free motion) within
//! 1 % of the limit.
//!
//! At 250 Hz mode (a) (no rate limit) chatters against the wrist's effort limits in the ironing: 839
//! saturated steps, none at 300 Hz and above (`tact_sim::run::RATES`); its torque still meets the limits
//! (it is clamped) and the claims still hold.
use std::sync::Arc;

use tact::control::{
    Controller, ControllerParams, CycleInput, CycleObserver, Observed, Prioritized,
    PrioritizedParams, Superposition,
};
use tact::robot::RobotModel;
use tact::sim::controllers::{ControllerKind, ControllerOptions, build_controller, task_params};
use tact::sim::metrics::Metrics;
use tact::sim::run::{RunResult, RunSettings, TaskSetup};
use tact::sim::scenario::{EARLY, Gaze, LATE, PushDirection, Scenario, ScenarioPlan};
use tact::skill::Task;
use tact::study::{Disturbance, run_on_path};

const MODES: [ControllerKind; 2] = [ControllerKind::Superposition, ControllerKind::QpStrict];

/// Mode (b)'s torque-rate limit: a fraction of the effort per millisecond (its default).
const RATE_FRACTION_PER_MS: f64 = 0.05;

fn setup(task: Task, hz: f64) -> TaskSetup {
    let robot = tact_testkit::wam();
    TaskSetup::synthetic(robot, task, 7, 1)
        .unwrap()
        .with_rate(hz)
        .unwrap()
}

/// The largest excess over each limit the closed loop saw, measured on the controller's own input
/// (q, q̇) and output (τ) every cycle.
#[derive(Debug, Clone, Copy, Default)]
struct Excess {
    /// |τ_i| − effort_i [N·m].
    torque: f64,
    /// |τ_i − τ_i,prev| − 0.05·effort_i·dt/1 ms [N·m].
    rate: f64,
    /// |q̇_i| − q̇_max,i [rad/s].
    speed: f64,
    /// Beyond [q_min, q_max] \[rad\].
    position: f64,
    /// Largest |Δτ_i| / (effort_i·dt/1 ms): how close the torque came to the rate limit (0.05 at it).
    rate_used: f64,
}

/// Measures [`Excess`] while the controller it observes runs.
struct Watch {
    robot: Arc<RobotModel>,
    dt: f64,
    prev: Option<Vec<f64>>,
    excess: Excess,
}

impl Watch {
    fn new(setup: &TaskSetup) -> Self {
        Self {
            robot: Arc::clone(&setup.robot),
            dt: setup.scene.timestep,
            prev: None,
            excess: Excess {
                torque: f64::NEG_INFINITY,
                rate: f64::NEG_INFINITY,
                speed: f64::NEG_INFINITY,
                position: f64::NEG_INFINITY,
                rate_used: 0.0,
            },
        }
    }
}

impl<C: Controller> CycleObserver<C> for Watch {
    fn after(&mut self, _controller: &C, input: &CycleInput<'_>, torques: &[f64]) {
        let tau = torques.to_vec();
        let e = &mut self.excess;
        for (i, l) in self.robot.limits().iter().enumerate() {
            e.torque = e.torque.max(tau[i].abs() - l.effort);
            e.speed = e.speed.max(input.qd[i].abs() - l.velocity);
            let q = input.q[i];
            e.position = e
                .position
                .max(l.position_lower - q)
                .max(q - l.position_upper);
            if let Some(prev) = &self.prev {
                let step = (tau[i] - prev[i]).abs();
                let per_ms = l.effort * self.dt / 1e-3;
                e.rate = e.rate.max(step - RATE_FRACTION_PER_MS * per_ms);
                e.rate_used = e.rate_used.max(step / per_ms);
            }
        }
        self.prev = Some(tau);
    }

    fn reset(&mut self) {
        self.prev = None;
    }
}

/// Runs `disturbance` on the path of `reference` (none: the undisturbed run) under `kind`, watched;
/// mode (b) never falls back.
fn run_watched(
    setup: &TaskSetup,
    kind: ControllerKind,
    disturbance: &Disturbance,
    reference: Option<&RunResult>,
) -> (RunResult, Excess) {
    let inner = build_controller(kind, setup, &ControllerOptions::default()).unwrap();
    let mut c = Observed::new(inner, Watch::new(setup));
    let scene = setup.build_scene().unwrap();
    let path = reference.map(RunResult::as_reference).unwrap_or_default();
    let r = run_on_path(
        &scene,
        setup,
        &mut c,
        path,
        disturbance,
        &RunSettings::default(),
    )
    .unwrap()
    .run;
    assert_eq!(r.metrics.fallbacks, 0, "{}: {:?}", kind.name(), disturbance);
    (r, c.observer().excess)
}

fn run_scenario(
    setup: &TaskSetup,
    kind: ControllerKind,
    scenario: Scenario,
    reference: Option<&RunResult>,
) -> (RunResult, Excess) {
    run_watched(setup, kind, &scenario.into(), reference)
}

fn intrude(head_at: f64, gaze: Gaze) -> Scenario {
    Scenario::Intrude {
        head_at,
        head_offset: tact::sim::scenario::DEFAULT_OFFSET,
        gaze,
    }
}

/// Allowance over the speed limits in free motion [rad/s]: 1 % of the smallest (J1, J2: 0.75 rad/s).
/// MuJoCo's integration (joint damping and friction) is not the QP's one-step prediction.
const FREE_SPEED: f64 = 0.0075;

/// Allowance over the speed limits with the iron's sole in contact [rad/s] (see the module docs).
const CONTACT_SPEED: f64 = 0.4;

/// The limits of one run: torque limits in both modes (mode (a) saturates); mode (b) also its rate limit
/// and the joint limits. Tolerances: the torque and rate boxes are met exactly by the QP (rounding only);
/// the speed limits within `speed` rad/s, the position limits within 1 mrad.
fn check_limits(what: &str, kind: ControllerKind, e: &Excess, speed: f64) {
    println!(
        "  {what}: torque excess {:.1e} N·m, rate excess {:.1e} N·m (largest step {:.4} of the effort per ms), \
         speed excess {:.1e} rad/s, position excess {:.1e} rad",
        e.torque, e.rate, e.rate_used, e.speed, e.position
    );
    assert!(e.torque <= 1e-9, "{what}: torque {}", e.torque);
    if kind == ControllerKind::QpStrict {
        assert!(e.rate <= 1e-9, "{what}: rate {}", e.rate);
        assert!(e.speed <= speed, "{what}: speed {}", e.speed);
        assert!(e.position <= 1e-3, "{what}: position {}", e.position);
    }
}

fn completes(what: &str, m: &Metrics) -> f64 {
    let t = m
        .completion_time_s
        .unwrap_or_else(|| panic!("{what} did not complete"));
    println!(
        "  {what}: completes at {t:.3} s, final error {:.1} mm, peak torque {:.1} N·m, {} saturated steps",
        m.final_error_m * 1e3,
        m.peak_torque_nm,
        m.saturated_steps
    );
    t
}

/// Everything at one rate: the undisturbed runs, the tray's four intrusions, the ironing's two pushes.
fn check_rate(hz: f64) {
    let tray = setup(Task::Tray, hz);
    let ironing = setup(Task::Ironing, hz);
    assert_eq!(tray.rate(), hz);
    for kind in MODES {
        let name = format!("{} Hz {}", hz, kind.name());
        let params = task_params(&tray);
        assert_eq!(params.control_period, 1.0 / hz);

        // The undisturbed tray and ironing complete, within the limits.
        let (tray_ref, e) = run_scenario(&tray, kind, Scenario::None, None);
        completes(&format!("{name} tray"), &tray_ref.metrics);
        check_limits(&format!("{name} tray"), kind, &e, FREE_SPEED);
        let (iron_ref, e) = run_scenario(&ironing, kind, Scenario::None, None);
        completes(&format!("{name} ironing"), &iron_ref.metrics);
        check_limits(&format!("{name} ironing"), kind, &e, CONTACT_SPEED);

        // Claims 4 and 5 on the tray.
        let dev = |head_at, gaze| {
            let (r, e) = run_scenario(&tray, kind, intrude(head_at, gaze), Some(&tray_ref));
            check_limits(
                &format!("{name} tray {head_at} {gaze:?}"),
                kind,
                &e,
                FREE_SPEED,
            );
            r.metrics.max_deviation_m
        };
        let (early_away, late_away) = (dev(EARLY, Gaze::Away), dev(LATE, Gaze::Away));
        let (early_toward, late_toward) = (dev(EARLY, Gaze::Toward), dev(LATE, Gaze::Toward));
        println!(
            "  {name}: tray deviation early/late looking away {:.1}/{:.1} mm (claim 4: ratio {:.2}, margin 2), \
             watching {:.1}/{:.1} mm (claim 5: ratios {:.1} and {:.1}, margin 5)",
            early_away * 1e3,
            late_away * 1e3,
            early_away / late_away,
            early_toward * 1e3,
            late_toward * 1e3,
            early_away / early_toward,
            late_away / late_toward
        );
        assert!(early_away >= 2.0 * late_away, "{name}: claim 4");
        assert!(early_away > 5.0 * early_toward, "{name}: claim 5 early");
        assert!(late_away > 5.0 * late_toward, "{name}: claim 5 late");

        // Claim 7 on the ironing, at 10 N.
        let push = |direction| {
            let scenario = Scenario::Push {
                force: 10.0,
                direction,
            };
            let (r, e) = run_scenario(&ironing, kind, scenario, Some(&iron_ref));
            check_limits(
                &format!("{name} ironing push {direction:?}"),
                kind,
                &e,
                CONTACT_SPEED,
            );
            r.metrics.max_deviation_m
        };
        let (parallel, vertical) = (push(PushDirection::Parallel), push(PushDirection::Vertical));
        println!(
            "  {name}: 10 N push deforms the ironing {:.1} mm parallel, {:.1} mm vertical (claim 7: ratio {:.1}, \
             margin 1.5)",
            parallel * 1e3,
            vertical * 1e3,
            parallel / vertical
        );
        assert!(parallel >= 1.5 * vertical, "{name}: claim 7");
    }
}

#[test]
fn at_250_hz() {
    check_rate(250.0);
}

#[test]
fn at_500_hz() {
    check_rate(500.0);
}

#[test]
fn at_1000_hz() {
    check_rate(1000.0);
}

#[test]
fn at_2000_hz() {
    check_rate(2000.0);
}

/// The one value: a set-up's rate sets MuJoCo's step and both modes' control period, which mode (b)
/// makes its QP's step; the rate limit is per second (per cycle it scales with the period). Rates
/// outside the range, and a scene built at another rate, are refused.
#[test]
fn the_rate_sets_the_step_and_the_control_period() {
    let base = TaskSetup::synthetic(tact_testkit::wam(), Task::Tray, 7, 1).unwrap();
    assert_eq!(base.rate(), 1000.0);
    for hz in [250.0, 500.0, 2000.0] {
        let s = base.clone().with_rate(hz).unwrap();
        assert_eq!(s.scene.timestep, 1.0 / hz);
        let params = task_params(&s);
        assert_eq!(params.control_period, 1.0 / hz);
        let b = Prioritized::new(
            Arc::clone(&s.robot),
            Arc::clone(&s.skill),
            params.clone(),
            PrioritizedParams::default(),
        )
        .unwrap();
        let p = b.qp().problem();
        assert_eq!(p.dt, 1.0 / hz);
        let effort = s.robot.limits()[0].effort;
        let per_cycle = p.dtau_max(0);
        let want = 0.05 * effort * (1e3 / hz);
        assert!(
            (per_cycle - want).abs() <= 1e-12 * want,
            "{per_cycle} vs {want}"
        );
        assert!(Superposition::new(Arc::clone(&s.robot), Arc::clone(&s.skill), params).is_ok());
    }
    for hz in [0.0, -1000.0, 50.0, 20_000.0, f64::NAN, f64::INFINITY] {
        assert!(base.clone().with_rate(hz).is_err(), "{hz} Hz");
    }
    for period in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let params = ControllerParams {
            control_period: period,
            ..task_params(&base)
        };
        let a = Superposition::new(
            Arc::clone(&base.robot),
            Arc::clone(&base.skill),
            params.clone(),
        );
        assert!(a.is_err(), "mode (a) at {period} s");
        let b = Prioritized::new(
            Arc::clone(&base.robot),
            Arc::clone(&base.skill),
            params,
            PrioritizedParams::default(),
        );
        assert!(b.is_err(), "mode (b) at {period} s");
    }
    // A scene built at 1 kHz does not run a 500 Hz set-up.
    let scene = base.build_scene().unwrap();
    let slow = base.clone().with_rate(500.0).unwrap();
    let mut c =
        build_controller(ControllerKind::Superposition, &slow, &Default::default()).unwrap();
    let plan = ScenarioPlan::undisturbed(slow.duration());
    let err = tact::sim::run::run_in_scene(
        &scene,
        &slow,
        c.as_mut(),
        &plan,
        Default::default(),
        &RunSettings::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("control period"), "{err}");
}
