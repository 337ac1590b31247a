// The shared generator (common/mod.rs) indexes by loop variable and sets settings field by field.
#![allow(clippy::needless_range_loop, clippy::field_reassign_with_default)]
//! Further barrier points ([`tact_qp::BarrierPoint`]): one level-1 row each besides x_O's, checked
//! against the closed-form barrier value of each row, against a controller without them, and
//! against plain Clarabel solves of the same level 1.
mod common;

use common::*;
use nalgebra::DVector;
use rand::RngExt;
use tact_qp::{
    BarrierPoint, BuildError, CycleInput, FallbackKind, LevelSolverKind, MAX_BARRIER_POINTS,
    Outcome, QpController, QpProblem, Resolution,
};

const N: usize = 7;
const POINTS: usize = 3;

/// ḧ + k1 ḣ + k0 (d − d_min) of a further point at torque τ [m/s²]: ≥ 0 where its row is met.
fn point_value(p: &QpProblem, inp: &CycleInput, point: &BarrierPoint, tau: &DVector<f64>) -> f64 {
    let a = qdd(inp, tau);
    let g = &p.barrier;
    let nrm = &point.normal / point.normal.norm();
    let hdot = nrm.dot(&(&point.jacobian * &inp.qdot - &point.obstacle_velocity));
    let hdd = nrm.dot(&(&point.jacobian * &a + &point.jdot_qdot));
    hdd + g.k1 * hdot + g.k0 * (point.distance - point.min_distance)
}

/// Random further points: links up to k (columns after k zero), a head's points near d_min
/// (d_min of the problem, the head's velocity) and a static obstacle's (d_min 0, at rest).
fn fill_points(r: &mut rand::rngs::StdRng, inp: &mut CycleInput, d_min: f64) {
    let head_velocity = inp.barrier.head_velocity.clone();
    for (i, point) in inp.barrier.points.iter_mut().enumerate() {
        let k = 2 + (r.random::<f64>() * (N - 1) as f64) as usize;
        for row in 0..3 {
            for j in 0..N {
                point.jacobian[(row, j)] = if j < k {
                    0.5 * (2.0 * r.random::<f64>() - 1.0)
                } else {
                    0.0
                };
            }
            point.jdot_qdot[row] = 0.2 * (2.0 * r.random::<f64>() - 1.0);
            point.normal[row] = 2.0 * r.random::<f64>() - 1.0;
        }
        point.enabled = r.random::<f64>() < 0.8;
        if i + 1 < POINTS {
            point.min_distance = d_min;
            point.distance = d_min - 0.05 + 0.2 * r.random::<f64>();
            point.obstacle_velocity.copy_from(&head_velocity);
        } else {
            point.min_distance = 0.0;
            point.distance = 0.05 * r.random::<f64>();
            point.obstacle_velocity.fill(0.0);
        }
    }
}

fn barrier_scenario() -> Scenario {
    let mut sc = Scenario::nominal();
    sc.barrier = true;
    sc.p_user = 1.0;
    sc
}

/// Every enabled row, x_O's and each point's, holds at the torque whenever level 1 is feasible; and
/// the points matter: without them the same states break a point's row in many cycles.
#[test]
fn every_barrier_row_holds_when_feasible() {
    let sc = barrier_scenario();
    let base = problem(&sc, N);
    let with_points = base.clone().with_barrier_points(POINTS);
    for res in [Resolution::Strict, Resolution::Weighted] {
        let mut c = QpController::new(with_points.clone(), settings(res)).unwrap();
        let mut without = QpController::new(base.clone(), settings(res)).unwrap();
        let mut inp = CycleInput::for_problem(&with_points);
        let mut bare = CycleInput::new(N, 6);
        let mut r = rng(31);
        let (mut worst, mut feasible, mut binding, mut broken_without): (f64, usize, usize, usize) =
            (0.0, 0, 0, 0);
        for _ in 0..2000 {
            fill(&mut r, &mut inp, &sc);
            inp.barrier.distance = 0.1 + 0.15 * (inp.barrier.distance - 0.1);
            fill_points(&mut r, &mut inp, base.barrier.d_min);
            let tau = c.solve(&inp).clone();
            let t = c.telemetry();
            assert_eq!(t.outcome, Outcome::Optimal);
            assert!(in_box(&with_points, &inp, &tau));
            // The same state without the points: x_O's row only.
            bare.clone_from(&inp);
            bare.barrier.points.clear();
            let tau_bare = without.solve(&bare).clone();
            let broke = inp
                .barrier
                .points
                .iter()
                .any(|p| p.enabled && point_value(&with_points, &inp, p, &tau_bare) < -1e-3);
            if t.hard_violation > 0.0 {
                continue;
            }
            feasible += 1;
            broken_without += usize::from(broke);
            worst = worst.min(barrier_value(&with_points, &inp, &tau));
            for p in inp.barrier.points.iter().filter(|p| p.enabled) {
                let v = point_value(&with_points, &inp, p, &tau);
                if v < 1e-3 {
                    binding += 1;
                }
                worst = worst.min(v);
            }
        }
        println!(
            "{res:?}: {feasible} feasible cycles, min row value {worst:.2e} m/s², {binding} binding \
             point rows, {broken_without} cycles whose points a controller without them breaks"
        );
        assert!(feasible > 500, "{res:?}: only {feasible} feasible cycles");
        assert!(
            worst >= -1e-6,
            "{res:?}: a barrier row is broken by {worst} m/s²"
        );
        assert!(
            binding > 100,
            "{res:?}: the point rows must bind in these states"
        );
        assert!(
            broken_without > 100,
            "{res:?}: without the points their rows must be broken ({broken_without})"
        );
    }
}

/// Level 1 with points: the exact active-set answer's minimal violations equal plain Clarabel's, and
/// with every point disabled the torque is a controller's without points.
#[test]
fn points_agree_with_clarabel_and_disabled_points_change_nothing() {
    let sc = barrier_scenario();
    let base = problem(&sc, N);
    let with_points = base.clone().with_barrier_points(POINTS);
    for res in [Resolution::Strict, Resolution::Weighted] {
        let mut fast = QpController::new(with_points.clone(), settings(res)).unwrap();
        let mut plain = QpController::new(with_points.clone(), settings(res)).unwrap();
        plain.set_level_solver(LevelSolverKind::Clarabel);
        let mut without = QpController::new(base.clone(), settings(res)).unwrap();
        let mut inp = CycleInput::for_problem(&with_points);
        let mut bare = CycleInput::new(N, 6);
        let mut r = rng(32);
        let (mut worst_objective, mut infeasible, mut worst_disabled): (f64, usize, f64) =
            (0.0, 0, 0.0);
        let mut exact_cycles = 0;
        for k in 0..900 {
            fill(&mut r, &mut inp, &sc);
            inp.barrier.distance = 0.1 + 0.15 * (inp.barrier.distance - 0.1);
            fill_points(&mut r, &mut inp, base.barrier.d_min);
            if k % 2 == 0 {
                // All points off: the rows are vacuous.
                inp.barrier
                    .points
                    .iter_mut()
                    .for_each(|p| p.enabled = false);
                bare.clone_from(&inp);
                bare.barrier.points.clear();
                // From a fresh controller's state: the warm starts of the cycles before differ.
                fast.reset();
                without.reset();
                let a = fast.solve(&inp).clone();
                let b = without.solve(&bare).clone();
                // Where Clarabel answered a level (the problems differ by the vacuous rows, so do
                // its iterates) the torques agree only to its tolerance; closed forms and the
                // active-set method must agree to round-off.
                if fast.telemetry().solver_calls == 0 && without.telemetry().solver_calls == 0 {
                    exact_cycles += 1;
                    worst_disabled = worst_disabled.max((&a - &b).amax());
                }
                continue;
            }
            fast.solve(&inp);
            assert_eq!(fast.telemetry().outcome, Outcome::Optimal);
            plain.solve(&inp);
            assert_eq!(plain.telemetry().outcome, Outcome::Optimal);
            let objective = |s: &[f64]| s.iter().map(|v| 0.5 * v * v + v).sum::<f64>();
            let (sf, _) = fast.minimal_violations();
            let (sp, _) = plain.minimal_violations();
            assert_eq!(sf.len(), N + 1 + POINTS);
            let (of, op) = (objective(sf), objective(sp));
            if of > 0.0 {
                infeasible += 1;
            }
            worst_objective = worst_objective.max((of - op).abs() / (1.0 + op.abs()));
        }
        println!(
            "{res:?}: level-1 objective against Clarabel {worst_objective:.2e} (relative), \
             {infeasible} cycles with s* > 0; disabled points: max |Δτ| {worst_disabled:.2e} N·m over \
             {exact_cycles} cycles without Clarabel"
        );
        assert!(
            exact_cycles > 50,
            "{res:?}: only {exact_cycles} cycles without Clarabel"
        );
        assert!(
            infeasible > 20,
            "{res:?}: the rows must conflict in some cycles"
        );
        // Clarabel's own accuracy at its default tolerances (1e-8) bounds the comparison.
        assert!(worst_objective <= 1e-6, "{res:?}: {worst_objective}");
        assert!(
            worst_disabled <= 1e-12,
            "{res:?}: disabled points moved τ by {worst_disabled}"
        );
    }
}

/// Bad points: a wrong number, a zero normal or a non-finite value while enabled give the fallback
/// torque with the named kind; a non-finite value in a disabled point is never read.
#[test]
fn bad_points_fall_back_and_disabled_ones_are_not_read() {
    let sc = barrier_scenario();
    let p = problem(&sc, N).with_barrier_points(2);
    let mut c = QpController::new(p.clone(), settings(Resolution::Strict)).unwrap();
    let mut r = rng(33);
    let mut inp = CycleInput::for_problem(&p);
    fill(&mut r, &mut inp, &sc);
    for point in &mut inp.barrier.points {
        point.enabled = true;
        point.normal[2] = 1.0;
        point.jacobian[(2, 1)] = 0.3;
    }
    c.solve(&inp);
    assert_eq!(c.telemetry().outcome, Outcome::Optimal);

    let mut wrong = inp.clone();
    wrong.barrier.points.pop();
    c.solve(&wrong);
    assert_eq!(
        c.telemetry().outcome,
        Outcome::Fallback(FallbackKind::InvalidInput)
    );

    let mut zero = inp.clone();
    zero.barrier.points[1].normal.fill(0.0);
    c.solve(&zero);
    assert_eq!(
        c.telemetry().outcome,
        Outcome::Fallback(FallbackKind::InvalidInput)
    );

    let mut nan = inp.clone();
    nan.barrier.points[0].jacobian[(0, 0)] = f64::NAN;
    let tau = c.solve(&nan).clone();
    assert_eq!(
        c.telemetry().outcome,
        Outcome::Fallback(FallbackKind::NonFiniteInput)
    );
    assert!(tau.iter().all(|v| v.is_finite()));

    nan.barrier.points[0].enabled = false;
    c.solve(&nan);
    assert_eq!(c.telemetry().outcome, Outcome::Optimal);

    let too_many = problem(&sc, N).with_barrier_points(MAX_BARRIER_POINTS + 1);
    assert!(matches!(
        QpController::new(too_many, settings(Resolution::Strict)),
        Err(BuildError::BadProblem("barrier_points"))
    ));
}
