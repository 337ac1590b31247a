#![allow(
    clippy::needless_range_loop,
    clippy::type_complexity,
    clippy::too_many_arguments,
    clippy::field_reassign_with_default
)]
//! The fallback and the refusals of the prioritised QP controller: injected solver faults, bad
//! inputs, bad settings and problems.
mod common;

use common::*;
use nalgebra::DVector;
use tact_qp::*;

const N: usize = 7;

/// The fallback torque is the caller's fallback saturated to the torque box and rate-limited.
fn expected_fallback(p: &QpProblem, inp: &CycleInput) -> DVector<f64> {
    DVector::from_fn(inp.n(), |i, _| {
        let (lo, hi) = torque_box(p, inp, i);
        inp.tau_fallback[i].max(lo).min(hi)
    })
}

#[test]
fn injected_faults_give_the_fallback_torque() {
    for res in [Resolution::Strict, Resolution::Weighted] {
        let mut inp = CycleInput::new(N, 6);
        let mut r = rng(3);
        let mut sc = Scenario::nominal();
        sc.prev_spread = 0.2; // fallback torques outside the rate box: saturation matters
        let p = problem(&sc, N);
        let mut c = QpController::new(p.clone(), settings(res)).unwrap();
        let cases = [
            (
                FaultInjection {
                    force_solver_failure: true,
                    ..Default::default()
                },
                FallbackKind::SolverStatus,
            ),
            (
                FaultInjection {
                    force_timeout: true,
                    ..Default::default()
                },
                FallbackKind::Timeout,
            ),
            (
                FaultInjection {
                    force_nan_output: true,
                    ..Default::default()
                },
                FallbackKind::NonFiniteOutput,
            ),
        ];
        for (fault, kind) in cases {
            c.set_fault_injection(fault);
            let before = c.telemetry().fallbacks;
            for _ in 0..20 {
                fill(&mut r, &mut inp, &sc);
                let tau = c.solve(&inp).clone();
                let t = c.telemetry();
                assert_eq!(t.outcome, Outcome::Fallback(kind), "{res:?} {fault:?}");
                assert!(in_box(&p, &inp, &tau));
                assert_eq!(tau, expected_fallback(&p, &inp));
                if kind != FallbackKind::NonFiniteOutput {
                    let failed = t
                        .levels
                        .iter()
                        .chain([&t.weighted])
                        .any(|l| matches!(l.status, LevelStatus::Failed(_)));
                    assert!(failed, "{:?}", t.levels);
                }
            }
            assert_eq!(c.telemetry().fallbacks.get(kind), before.get(kind) + 20);
            assert_eq!(c.telemetry().fallbacks.total(), before.total() + 20);
        }
        c.set_fault_injection(FaultInjection::default());
        fill(&mut r, &mut inp, &sc);
        c.solve(&inp);
        assert_eq!(c.telemetry().outcome, Outcome::Optimal);
    }
}

#[test]
fn nan_and_invalid_inputs_give_the_fallback_torque() {
    let p = problem(&Scenario::nominal(), N);
    let mut c = QpController::new(p.clone(), settings(Resolution::Strict)).unwrap();
    let mut r = rng(4);
    let mut base = CycleInput::new(N, 6);
    fill(&mut r, &mut base, &Scenario::nominal());
    type Edit = fn(&mut CycleInput);
    let nan_cases: [Edit; 8] = [
        |i| i.mass[(2, 3)] = f64::NAN,
        |i| i.bias[0] = f64::NAN,
        |i| i.qdot[6] = f64::INFINITY,
        |i| i.task.acc_des[1] = f64::NAN,
        |i| i.task.weight[(0, 0)] = f64::NAN,
        |i| i.safety.activity = f64::NAN,
        |i| i.posture.q_rest[3] = f64::NAN,
        |i| {
            i.barrier.enabled = true;
            i.barrier.head_velocity[1] = f64::INFINITY;
        },
    ];
    for edit in nan_cases {
        let mut inp = base.clone();
        edit(&mut inp);
        let tau = c.solve(&inp).clone();
        assert_eq!(
            c.telemetry().outcome,
            Outcome::Fallback(FallbackKind::NonFiniteInput)
        );
        assert!(tau.iter().all(|v| v.is_finite()));
    }
    assert_eq!(
        c.telemetry().fallbacks.non_finite_input,
        nan_cases.len() as u64
    );
    let invalid_cases: [Edit; 4] = [
        |i| i.mass[(0, 0)] = -1.0,
        |i| i.mass[(0, 1)] += 1.0,
        |i| i.task.weight[(1, 1)] = -2.0,
        |i| {
            i.barrier.enabled = true;
            i.barrier.normal.fill(0.0);
        },
    ];
    for edit in invalid_cases {
        let mut inp = base.clone();
        edit(&mut inp);
        let tau = c.solve(&inp).clone();
        assert_eq!(
            c.telemetry().outcome,
            Outcome::Fallback(FallbackKind::InvalidInput)
        );
        assert!(tau.iter().all(|v| v.is_finite()));
    }
    assert_eq!(
        c.telemetry().fallbacks.invalid_input,
        invalid_cases.len() as u64
    );
    // A NaN fallback torque (and NaN τ_prev): the safe value is then h, saturated.
    let mut inp = base.clone();
    inp.mass[(1, 1)] = f64::NAN;
    inp.tau_fallback[0] = f64::NAN;
    inp.tau_prev[1] = f64::NAN;
    let tau = c.solve(&inp).clone();
    assert!(tau.iter().all(|v| v.is_finite()));
    let lim = p.tau_max[0];
    assert!(tau[0] <= lim && tau[0] >= -lim);
    let (lo0, hi0) = torque_box(&p, &inp, 0);
    assert_eq!(tau[0], inp.tau_prev[0].max(lo0).min(hi0));
    assert_eq!(
        tau[1],
        inp.tau_fallback[1].max(p.tau_min[1]).min(p.tau_max[1])
    );
    // Wrong buffer size.
    let mut inp = base.clone();
    inp.bias = DVector::zeros(N + 1);
    let tau = c.solve(&inp).clone();
    assert_eq!(
        c.telemetry().outcome,
        Outcome::Fallback(FallbackKind::InvalidInput)
    );
    assert!(tau.iter().all(|v| v.is_finite()));
    // And the controller recovers.
    let tau = c.solve(&base).clone();
    assert_eq!(c.telemetry().outcome, Outcome::Optimal);
    assert!(in_box(&p, &base, &tau));
}

/// Closed loop on the synthetic model: no fallback, limits held, and the recorded run exercises
/// the solver and the fast paths.
#[test]
fn closed_loop_recording_runs_clean() {
    for res in [Resolution::Strict, Resolution::Weighted] {
        let p = record_problem(N, 6);
        let mut c = QpController::new(p.clone(), settings(res)).unwrap();
        let states = record(9, 600, &mut c, true);
        assert_eq!(c.telemetry().fallbacks.total(), 0);
        assert_eq!(c.telemetry().cycles, states.len() as u64);
        let mut r2 = QpController::new(p.clone(), settings(res)).unwrap();
        for inp in &states {
            let tau = r2.solve(inp).clone();
            assert_eq!(r2.telemetry().outcome, Outcome::Optimal);
            assert!(in_box(&p, inp, &tau));
        }
    }
}

#[test]
fn bad_settings_are_rejected() {
    let mut s = QpSettings::default();
    s.weights.posture = 0.0;
    assert!(matches!(
        QpController::new(QpProblem::new(N, 6), s),
        Err(BuildError::BadSetting(_))
    ));
    assert!(matches!(
        QpController::new(QpProblem::new(0, 6), QpSettings::default()),
        Err(BuildError::BadDimension)
    ));
    let c = QpController::new(QpProblem::new(N, 6), QpSettings::default()).unwrap();
    let sizes = c.problem_sizes();
    assert_eq!(sizes[1].0, N);
    assert_eq!(sizes[0].1, 5 * N + 2);
}

/// The problem's constants are checked once, at construction: each bad field is refused with
/// its name (in place of the per-cycle fallbacks they gave while they travelled in the input).
#[test]
fn bad_problems_are_rejected() {
    type Edit = fn(&mut QpProblem);
    let cases: [(Edit, &str); 13] = [
        (|p| p.dt = 0.0, "dt"),
        (|p| p.dt = -1e-3, "dt"),
        (|p| p.dt = f64::NAN, "dt"),
        (|p| p.dt = f64::INFINITY, "dt"),
        (|p| p.tau_max[3] = f64::NAN, "tau_max"),
        (|p| p.tau_min[2] = p.tau_max[2] + 1.0, "tau_min, tau_max"),
        (|p| p.q_min[1] = f64::INFINITY, "q_min, q_max"),
        (|p| p.qdot_max[0] = -1.0, "qdot_max"),
        (|p| p.tau_rate_max[4] = -1.0, "tau_rate_max"),
        (|p| p.tau_rate_max = DVector::zeros(N + 1), "tau_rate_max"),
        (
            |p| p.posture.stiffness[5] = f64::INFINITY,
            "posture.stiffness",
        ),
        (|p| p.barrier.k0 = -1.0, "barrier.k0"),
        (|p| p.barrier.d_min = f64::NAN, "barrier.d_min"),
    ];
    for (edit, name) in cases {
        let mut p = problem(&Scenario::nominal(), N);
        edit(&mut p);
        match QpController::new(p, settings(Resolution::Strict)) {
            Err(BuildError::BadProblem(n)) => assert_eq!(n, name),
            Err(e) => panic!("{name}: {e}"),
            Ok(_) => panic!("{name}: accepted"),
        }
    }
    // Infinite limits, a zero rate (the torque is held) and zero gains are valid.
    let mut p = problem(&Scenario::nominal(), N);
    p.tau_rate_max[0] = 0.0;
    p.q_max[1] = f64::INFINITY;
    p.barrier.k1 = 0.0;
    assert!(QpController::new(p, settings(Resolution::Strict)).is_ok());
}
