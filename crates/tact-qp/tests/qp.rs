#![allow(
    clippy::needless_range_loop,
    clippy::type_complexity,
    clippy::too_many_arguments,
    clippy::field_reassign_with_default
)]
//! Behavioural tests of the prioritised QP controller on seeded random WAM-sized states.
mod common;

use common::*;
use nalgebra::DVector;
use tact_qp::*;

const N: usize = 7;

/// No joint-limit rows, and a torque box that is finite but far from binding.
fn no_active_limits(mt: usize) -> QpProblem {
    let mut p = QpProblem::new(N, mt);
    for i in 0..N {
        p.tau_min[i] = -1e4;
        p.tau_max[i] = 1e4;
    }
    p
}

/// With no user and no active limit, the strict task level realises ẍ_T* exactly (closed form,
/// to 1e-8 relative); m = 3 and m = 6. Clarabel's solve of the same QPs is reported beside it.
#[test]
fn unconstrained_task_is_exact() {
    for mt in [3, 6] {
        let mut fast =
            QpController::new(no_active_limits(mt), settings(Resolution::Strict)).unwrap();
        let mut plain =
            QpController::new(no_active_limits(mt), settings(Resolution::Strict)).unwrap();
        plain.set_level_solver(LevelSolverKind::Clarabel);
        let mut inp = CycleInput::new(N, mt);
        let mut r = rng(11 + mt as u64);
        let (mut worst_fast, mut worst_plain): (f64, f64) = (0.0, 0.0);
        for _ in 0..300 {
            fill(&mut r, &mut inp, &Scenario::nominal());
            inp.safety.activity = 0.0;
            let tau = fast.solve(&inp).clone();
            assert_eq!(fast.telemetry().outcome, Outcome::Optimal);
            assert!(fast.telemetry().level(Level::Task).fast_path_hit());
            let scale = 1.0 + inp.task.acc_des.amax();
            worst_fast = worst_fast.max(task_residual(&inp, &tau).amax() / scale);
            let tau_p = plain.solve(&inp).clone();
            assert_eq!(plain.telemetry().outcome, Outcome::Optimal);
            assert_eq!(
                plain.telemetry().level(Level::Task).status,
                LevelStatus::Solved
            );
            worst_plain = worst_plain.max(task_residual(&inp, &tau_p).amax() / scale);
        }
        println!("m={mt}: task residual closed form {worst_fast:.2e}, Clarabel {worst_plain:.2e}");
        assert!(worst_fast < 1e-8, "closed form {worst_fast}");
        // Reported only: Clarabel resolves u = (τ − c)/w to ~1e-8 of the box half-width w
        // (1e4 N·m here, 100× any torque used), so its task residual is far coarser than the
        // closed form's (see the README).
        let _ = worst_plain;
    }
}

/// Strictness on 10^4 conflicting states (user always present, 6-D task + 3-D repulsion on a
/// 7-DOF arm, joints near limits, tight rates): solving the higher levels alone gives the same
/// optimum of each higher level as the full hierarchy, up to the stated tolerances.
#[test]
fn strict_lower_levels_do_not_degrade_higher_ones() {
    let p = problem(&Scenario::hard(), N);
    let mut full = QpController::new(p.clone(), settings(Resolution::Strict)).unwrap();
    let mut alone: Vec<QpController> = [Level::Hard, Level::Safety, Level::Task]
        .iter()
        .map(|&l| {
            let mut s = settings(Resolution::Strict);
            s.lowest_level = l;
            QpController::new(p.clone(), s).unwrap()
        })
        .collect();
    let mut inp = CycleInput::new(N, 6);
    let mut r = rng(2024);
    let (mut d_pos, mut d_vel, mut d_safe, mut d_task): (f64, f64, f64, f64) = (0.0, 0.0, 0.0, 0.0);
    let mut clarabel_levels = 0usize;
    for _ in 0..10_000 {
        fill(&mut r, &mut inp, &Scenario::hard());
        let tau = full.solve(&inp).clone();
        let t = full.telemetry();
        assert_eq!(t.outcome, Outcome::Optimal, "{:?}", t.levels);
        clarabel_levels += t.solver_calls as usize;
        // Level 1: next-step position and velocity violations.
        let t1 = alone[0].solve(&inp).clone();
        assert_eq!(alone[0].telemetry().outcome, Outcome::Optimal);
        let dt = p.dt;
        let (a_full, a_one) = (qdd(&inp, &tau), qdd(&inp, &t1));
        for i in 0..N {
            let viol = |a: f64| {
                let v = inp.qdot[i] + a * dt;
                let q = inp.q[i] + v * dt;
                let pv = (q - p.q_max[i]).max(p.q_min[i] - q).max(0.0);
                let vv = (v.abs() - p.qdot_max[i]).max(0.0);
                (pv, vv)
            };
            let (pf, vf) = viol(a_full[i]);
            let (p1, v1) = viol(a_one[i]);
            d_pos = d_pos.max(pf - p1);
            d_vel = d_vel.max(vf - v1);
        }
        // Level 2: the safety residual.
        let t2 = alone[1].solve(&inp).clone();
        assert_eq!(alone[1].telemetry().outcome, Outcome::Optimal);
        let (e_full, e_two) = (safety_residual(&inp, &tau), safety_residual(&inp, &t2));
        d_safe = d_safe.max((e_full - &e_two).amax() / (1.0 + e_two.amax()));
        // Level 3: the weighted task objective.
        let t3 = alone[2].solve(&inp).clone();
        assert_eq!(alone[2].telemetry().outcome, Outcome::Optimal);
        let (f_full, f_three) = (task_objective(&inp, &tau), task_objective(&inp, &t3));
        d_task = d_task.max((f_full - f_three) / (1.0 + f_three));
    }
    println!(
        "degradation: position {d_pos:.2e} rad, velocity {d_vel:.2e} rad/s, safety {d_safe:.2e} (rel), \
         task objective {d_task:.2e} (rel); {clarabel_levels} Clarabel solves"
    );
    assert!(d_pos <= 1e-9, "position {d_pos}");
    assert!(d_vel <= 1e-6, "velocity {d_vel}");
    assert!(d_safe <= 1e-6, "safety {d_safe}");
    assert!(d_task <= 1e-6, "task {d_task}");
    assert!(
        clarabel_levels > 10_000,
        "the states must exercise the solver path"
    );
}

/// Torque and rate limits hold on 10^4 states in both modes (exactly: the solution is clamped
/// onto the box after Clarabel's feasibility tolerance); next-step joint limits hold whenever the
/// hard level found them feasible (s* = 0).
#[test]
fn limits_hold_in_both_modes() {
    for res in [Resolution::Strict, Resolution::Weighted] {
        let scenarios = [Scenario::hard(), Scenario::nominal()];
        let mut controllers =
            scenarios.map(|sc| QpController::new(problem(&sc, N), settings(res)).unwrap());
        let mut inp = CycleInput::new(N, 6);
        let mut r = rng(7);
        let (mut box_v, mut pos_v, mut vel_v): (f64, f64, f64) = (0.0, 0.0, 0.0);
        let mut infeasible = 0;
        for k in 0..10_000 {
            let (sc, c) = (&scenarios[k % 2], &mut controllers[k % 2]);
            fill(&mut r, &mut inp, sc);
            let tau = c.solve(&inp).clone();
            let t = c.telemetry();
            let p = c.problem();
            assert_eq!(t.outcome, Outcome::Optimal, "{res:?} {:?}", t.levels);
            assert!(!t.rate_limit_relaxed);
            box_v = box_v.max(box_violation(p, &inp, &tau));
            if t.hard_violation > 0.0 {
                infeasible += 1;
                continue;
            }
            let a = qdd(&inp, &tau);
            for i in 0..N {
                let v = inp.qdot[i] + a[i] * p.dt;
                let q = inp.q[i] + v * p.dt;
                pos_v = pos_v.max(q - p.q_max[i]).max(p.q_min[i] - q);
                vel_v = vel_v.max(v.abs() - p.qdot_max[i]);
            }
        }
        println!(
            "{res:?}: box {box_v:.2e} N·m, position {pos_v:.2e} rad, velocity {vel_v:.2e} rad/s, \
             {infeasible} states with infeasible joint limits"
        );
        assert!(box_v <= 0.0, "box {box_v}");
        assert!(pos_v <= 1e-9, "position {pos_v}");
        assert!(vel_v <= 1e-6, "velocity {vel_v}");
    }
}

/// With the barrier on, ḧ + k1 ḣ + k0 h ≥ 0 holds whenever the hard level is feasible.
#[test]
fn barrier_holds_when_feasible() {
    for res in [Resolution::Strict, Resolution::Weighted] {
        let mut inp = CycleInput::new(N, 6);
        let mut r = rng(99);
        let mut sc = Scenario::nominal();
        sc.barrier = true;
        sc.p_user = 1.0;
        let p = problem(&sc, N);
        let mut c = QpController::new(p.clone(), settings(res)).unwrap();
        let (mut worst, mut active, mut infeasible): (f64, usize, usize) = (0.0, 0, 0);
        for _ in 0..3000 {
            fill(&mut r, &mut inp, &sc);
            // Head close: the barrier binds often.
            inp.barrier.distance = 0.1 + 0.15 * (inp.barrier.distance - 0.1);
            let tau = c.solve(&inp).clone();
            let t = c.telemetry();
            assert_eq!(t.outcome, Outcome::Optimal);
            if t.hard_violation > 0.0 {
                infeasible += 1;
                continue;
            }
            let v = barrier_value(&p, &inp, &tau);
            if v < 1e-3 {
                active += 1;
            }
            worst = worst.min(v);
        }
        println!(
            "{res:?}: min barrier value {worst:.2e} m/s², {active} near-active, {infeasible} infeasible"
        );
        assert!(worst >= -1e-6, "barrier {worst}");
        assert!(active > 100, "the barrier must bind in these states");
    }
}

fn posture_objective(p: &QpProblem, inp: &CycleInput, tau: &DVector<f64>) -> f64 {
    let target = p
        .posture
        .stiffness
        .component_mul(&(&inp.posture.q_rest - &inp.q))
        - p.posture.damping.component_mul(&inp.qdot);
    0.5 * (qdd(inp, tau) - target).norm_squared()
}

fn safety_objective(inp: &CycleInput, tau: &DVector<f64>) -> f64 {
    0.5 * safety_residual(inp, tau).norm_squared()
}

fn weighted_objective(p: &QpProblem, inp: &CycleInput, tau: &DVector<f64>, w: &Weights) -> f64 {
    let r = inp.safety.activity;
    let ws = if r > 1e-3 { w.safety * r } else { 0.0 };
    ws * safety_objective(inp, tau)
        + w.task * task_objective(inp, tau)
        + w.posture * posture_objective(p, inp, tau)
}

/// Every fast path against a plain Clarabel solve of the same QPs (fast paths off, tolerances
/// 1e-12), on random and recorded closed-loop states. Where the fast controller's result is
/// entirely closed form it is the exact optimum, so lexicographically (level by level, first
/// difference above 1e-6 relative decides) it must be at least as good as Clarabel's. The
/// torque difference is reported: it can be larger along directions in which the objectives are
/// nearly flat, where a solver tolerance does not pin τ down.
#[test]
fn fast_paths_match_clarabel() {
    let w = Weights::default();
    for res in [Resolution::Strict, Resolution::Weighted] {
        let mut ps = settings(res);
        // A reference tight enough to tell lexicographic levels apart.
        ps.solver.tol_gap_abs = 1e-12;
        ps.solver.tol_gap_rel = 1e-12;
        ps.solver.tol_feas = 1e-12;
        ps.solver.max_iter = 200;
        ps.solver.accept_almost_solved = true;
        let mut rec = QpController::new(record_problem(N, 6), settings(res)).unwrap();
        let (hard, nominal) = (Scenario::hard(), Scenario::nominal());
        let mut groups = vec![
            (record_problem(N, 6), record(5, 600, &mut rec, false)),
            (problem(&hard, N), Vec::new()),
            (problem(&nominal, N), Vec::new()),
        ];
        let mut r = rng(5);
        for k in 0..600 {
            let mut inp = CycleInput::new(N, 6);
            let (g, sc) = if k % 3 == 0 {
                (1, &hard)
            } else {
                (2, &nominal)
            };
            fill(&mut r, &mut inp, sc);
            groups[g].1.push(inp);
        }
        let total: usize = groups.iter().map(|g| g.1.len()).sum();
        let mut hits = [0usize; 5];
        let (mut worst_obj, mut worst_tau): (f64, f64) = (f64::NEG_INFINITY, 0.0);
        let (mut compared, mut mixed) = (0usize, 0usize);
        // A controller's problem is fixed: one pair of controllers per group of states.
        for (p, states) in &groups {
            let mut fast = QpController::new(p.clone(), settings(res)).unwrap();
            let mut plain = QpController::new(p.clone(), ps.clone()).unwrap();
            plain.set_level_solver(LevelSolverKind::Clarabel);
            for inp in states {
                let tf = fast.solve(inp).clone();
                let tel = fast.telemetry().clone();
                assert_eq!(tel.outcome, Outcome::Optimal);
                let tp = plain.solve(inp).clone();
                assert_eq!(plain.telemetry().outcome, Outcome::Optimal);
                assert!(box_violation(p, inp, &tf) <= 0.0);
                let any_hit = tel
                    .levels
                    .iter()
                    .chain([&tel.weighted])
                    .any(|l| l.fast_path_hit());
                for (i, l) in tel.levels.iter().chain([&tel.weighted]).enumerate() {
                    if l.fast_path_hit() {
                        hits[i] += 1;
                    }
                }
                if !any_hit {
                    continue;
                }
                // Only cycles whose every level was closed form (exact) are compared; mixed cycles
                // inherit Clarabel's accuracy at the levels above and are checked for limits only.
                let exact = tel.solver_calls == 0;
                if !exact {
                    mixed += 1;
                    continue;
                }
                compared += 1;
                // Lexicographic: at the first level where they differ by more than 1e-6
                // (relative), the exact result must be the better one.
                let levels: Vec<(f64, f64)> = match res {
                    Resolution::Strict => {
                        let mut v = vec![];
                        if inp.safety.activity > 1e-3 {
                            v.push((safety_objective(inp, &tf), safety_objective(inp, &tp)));
                        }
                        v.push((task_objective(inp, &tf), task_objective(inp, &tp)));
                        v.push((
                            posture_objective(p, inp, &tf),
                            posture_objective(p, inp, &tp),
                        ));
                        v
                    }
                    Resolution::Weighted => vec![(
                        weighted_objective(p, inp, &tf, &w),
                        weighted_objective(p, inp, &tp, &w),
                    )],
                };
                let mut d = 0.0;
                for (f, p) in levels {
                    let x = (f - p) / (1.0 + f.abs().max(p.abs()));
                    if x.abs() > 1e-6 {
                        d = x;
                        break;
                    }
                    d = x;
                }
                worst_obj = worst_obj.max(d);
                worst_tau = worst_tau.max((&tf - &tp).amax() / (1.0 + tp.amax()));
            }
        }
        println!(
            "{res:?}: fast-path hits per level {hits:?} over {total} states; {compared} closed-form cycles compared \
             ({mixed} mixed): worst lexicographic excess {worst_obj:.2e}, worst torque difference {worst_tau:.2e} (relative)"
        );
        assert!(compared > 200);
        assert!(worst_obj <= 1e-6, "{res:?}: {worst_obj}");
        let needed = if res == Resolution::Strict {
            [1, 2, 3]
        } else {
            [0, 4, 4]
        };
        for i in needed {
            assert!(
                hits[i] > 100,
                "{res:?}: level {i} fast path hit only {} times",
                hits[i]
            );
        }
    }
}

/// The weighted QP against an independent formulation built here directly in τ from the raw
/// input (M⁻¹ by nalgebra, Clarabel with its own defaults and equilibration), on states where
/// the joint limits are feasible.
#[test]
fn weighted_matches_independent_clarabel_formulation() {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};
    let w = Weights::default();
    let scenarios = [Scenario::hard(), Scenario::nominal()];
    let mut controllers = scenarios
        .map(|sc| QpController::new(problem(&sc, N), settings(Resolution::Weighted)).unwrap());
    let mut inp = CycleInput::new(N, 6);
    let mut r = rng(31);
    let (mut worst, mut worst_viol, mut worst_tau): (f64, f64, f64) =
        (f64::NEG_INFINITY, f64::NEG_INFINITY, 0.0);
    let mut compared = 0;
    for k in 0..400 {
        let (sc, c) = (&scenarios[k % 2], &mut controllers[k % 2]);
        fill(&mut r, &mut inp, sc);
        let tau = c.solve(&inp).clone();
        let pb = c.problem();
        if c.telemetry().hard_violation > 0.0 {
            continue;
        }
        let minv = inp.mass.clone().try_inverse().unwrap();
        let act = inp.safety.activity;
        // ½‖A τ − b‖² terms in τ: A = J M⁻¹, b = target + J M⁻¹ h.
        let term = |j: &nalgebra::DMatrix<f64>, target: &DVector<f64>| {
            let a = j * &minv;
            let b = target + &a * &inp.bias;
            (a, b)
        };
        let (a2, b2) = term(
            &inp.safety.jacobian,
            &(&inp.safety.acc_des - &inp.safety.jdot_qdot),
        );
        let l = inp.task.weight.clone().cholesky().unwrap().l();
        let (a3, b3) = term(
            &(l.transpose() * &inp.task.jacobian),
            &(l.transpose() * (&inp.task.acc_des - &inp.task.jdot_qdot)),
        );
        let post = pb
            .posture
            .stiffness
            .component_mul(&(&inp.posture.q_rest - &inp.q))
            - pb.posture.damping.component_mul(&inp.qdot);
        let (a4, b4) = term(&nalgebra::DMatrix::identity(N, N), &post);
        let ws = if act > 1e-3 { w.safety * act } else { 0.0 };
        let p = a2.transpose() * &a2 * ws
            + a3.transpose() * &a3 * w.task
            + a4.transpose() * &a4 * w.posture;
        let q = -(a2.transpose() * &b2 * ws
            + a3.transpose() * &b3 * w.task
            + a4.transpose() * &b4 * w.posture);
        // Rows G τ ≤ g: box ∩ rate, next-step joint limits on q̈ = M⁻¹(τ − h).
        let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
        let dt = pb.dt;
        for i in 0..N {
            let (lo, hi) = torque_box(pb, &inp, i);
            let mut e = vec![0.0; N];
            e[i] = 1.0;
            rows.push((e.clone(), hi));
            rows.push((e.iter().map(|v| -v).collect(), -lo));
            let acc_hi = ((pb.qdot_max[i] - inp.qdot[i]) / dt)
                .min((pb.q_max[i] - inp.q[i] - inp.qdot[i] * dt) / (dt * dt));
            let acc_lo = ((-pb.qdot_max[i] - inp.qdot[i]) / dt)
                .max((pb.q_min[i] - inp.q[i] - inp.qdot[i] * dt) / (dt * dt));
            let mrow: Vec<f64> = (0..N).map(|j| minv[(i, j)]).collect();
            let mh: f64 = (0..N).map(|j| minv[(i, j)] * inp.bias[j]).sum();
            rows.push((mrow.clone(), acc_hi + mh));
            rows.push((mrow.iter().map(|v| -v).collect(), -(acc_lo + mh)));
        }
        let m = rows.len();
        let a = CscMatrix::from(&(0..m).map(|i| rows[i].0.clone()).collect::<Vec<_>>());
        let b: Vec<f64> = rows.iter().map(|r| r.1).collect();
        let pu = CscMatrix::from(
            &(0..N)
                .map(|i| {
                    (0..N)
                        .map(|j| if j >= i { p[(i, j)] } else { 0.0 })
                        .collect()
                })
                .collect::<Vec<Vec<f64>>>(),
        );
        let settings = DefaultSettings {
            verbose: false,
            ..DefaultSettings::default()
        };
        let qv: Vec<f64> = q.iter().copied().collect();
        let mut s = DefaultSolver::new(
            &pu,
            &qv,
            &a,
            &b,
            &[SupportedConeT::NonnegativeConeT(m)],
            settings,
        )
        .unwrap();
        s.solve();
        assert_eq!(s.solution.status, clarabel::solver::SolverStatus::Solved);
        let tref = DVector::from_column_slice(&s.solution.x);
        let obj = |t: &DVector<f64>| 0.5 * t.dot(&(&p * t)) + q.dot(t);
        let viol = |t: &DVector<f64>| {
            rows.iter()
                .map(|(a, b)| {
                    (a.iter().zip(t.iter()).map(|(x, y)| x * y).sum::<f64>() - b) / (1.0 + b.abs())
                })
                .fold(f64::NEG_INFINITY, f64::max)
        };
        // The crate's optimum is at least as good as the reference's (to the reference's
        // tolerance) and feasible.
        worst = worst.max((obj(&tau) - obj(&tref)) / (1.0 + obj(&tref).abs()));
        worst_viol = worst_viol.max(viol(&tau));
        worst_tau = worst_tau.max((&tau - &tref).amax() / (1.0 + tref.amax()));
        compared += 1;
    }
    println!(
        "weighted vs independent formulation over {compared} states: objective excess {worst:.2e} (relative), \
         row violation {worst_viol:.2e}, torque difference {worst_tau:.2e}"
    );
    assert!(compared > 200);
    assert!(worst <= 1e-6, "{worst}");
    assert!(worst_viol <= 1e-8, "{worst_viol}");
}

/// The robot's configuration (one-sided safety, dampers, posture in the metric M, task damping,
/// kept-violation margin): every fast path, including the exact active-set path on the strictly
/// convex levels and the optimistic one-solve hierarchy, against a plain Clarabel solve of the same
/// QPs (fast paths off, tolerances 1e-12). With the task damped the strict result is unique, as the
/// weighted one is, so the torques themselves are compared: where the fast controller made no
/// Clarabel call they agree to 1e-4 of the torque scale (measured 2e-5: the reference's own accuracy
/// in the damped level's flat directions, and the σ = 1e-6 margins); where it called Clarabel with its
/// default tolerances the difference is reported (larger: 1e-8 on the gap leaves the torque looser
/// there).
#[test]
fn damped_and_one_sided_fast_paths_match_clarabel() {
    for res in [Resolution::Strict, Resolution::Weighted] {
        let mut s = settings(res);
        s.safety_axes = SafetyAxes::OneSided;
        s.joint_limits = JointLimitForm::Damper {
            gain: 10.0,
            speed_gain: None,
        };
        s.posture_metric = PostureMetric::Inertia;
        s.task_damping = 1e-2;
        s.tolerances.violation_margin = 1e-3;
        s.weights.posture = 1e-2;
        let mut ps = s.clone();
        ps.solver.tol_gap_abs = 1e-12;
        ps.solver.tol_gap_rel = 1e-12;
        ps.solver.tol_feas = 1e-12;
        ps.solver.max_iter = 200;
        ps.solver.accept_almost_solved = true;
        let mut rec = QpController::new(record_problem(N, 6), s.clone()).unwrap();
        let mut recorded = record(5, 600, &mut rec, true);
        recorded.extend(record(6, 600, &mut rec, false));
        let (hard, nominal) = (Scenario::hard(), Scenario::nominal());
        let mut groups = vec![
            (record_problem(N, 6), recorded),
            (problem(&hard, N), Vec::new()),
            (problem(&nominal, N), Vec::new()),
        ];
        let mut r = rng(8);
        for k in 0..2400 {
            let mut inp = CycleInput::new(N, 6);
            // Mostly free states with the user present (infeasible limits are left out below).
            let (g, mut sc) = if k % 4 == 0 { (1, hard) } else { (2, nominal) };
            sc.p_user = 0.8;
            sc.p_near_limit = 0.0;
            sc.prev_spread = 0.002;
            fill(&mut r, &mut inp, &sc);
            groups[g].1.push(inp);
        }
        let (mut worst_exact, mut worst_solver) = (0.0f64, 0.0f64);
        let (mut exact, mut constrained_exact, mut compared, mut infeasible) = (0, 0, 0, 0);
        // A controller's problem is fixed: one pair of controllers per group of states.
        for (p, states) in &groups {
            let mut fast = QpController::new(p.clone(), s.clone()).unwrap();
            let mut plain = QpController::new(p.clone(), ps.clone()).unwrap();
            plain.set_level_solver(LevelSolverKind::Clarabel);
            for inp in states {
                let tf = fast.solve(inp).clone();
                let tel = fast.telemetry().clone();
                let tp = plain.solve(inp).clone();
                assert_eq!(tel.outcome, Outcome::Optimal);
                if plain.telemetry().outcome != Outcome::Optimal {
                    continue;
                }
                // Where level 1 is infeasible the plain resolution keeps its own (slightly different)
                // minimal violation: left out.
                if tel.hard_violation > 0.0 || plain.telemetry().hard_violation > 0.0 {
                    infeasible += 1;
                    continue;
                }
                compared += 1;
                let d = (&tf - &tp).amax() / (1.0 + tp.amax());
                if tel.solver_calls == 0 {
                    exact += 1;
                    if !tel.unconstrained {
                        constrained_exact += 1;
                    }
                    worst_exact = worst_exact.max(d);
                } else {
                    worst_solver = worst_solver.max(d);
                }
            }
        }
        println!(
            "{res:?}: {compared} states compared ({infeasible} with infeasible limits left out); {exact} solved \
             without Clarabel, {constrained_exact} of them with an inequality active (active-set path): worst \
             torque difference {worst_exact:.2e} (relative); where the fast controller called Clarabel too \
             (default tolerances): {worst_solver:.2e}"
        );
        assert!(
            constrained_exact > 200,
            "{res:?}: the active-set path must be exercised"
        );
        assert!(worst_exact <= 1e-4, "{res:?}: {worst_exact}");
    }
}

/// The control period is the problem's: at 250 Hz, 500 Hz, 1 kHz and 2 kHz, with one torque-rate
/// limit per second, the torque meets the rate box of its own period (Δτ_max = τ̇_max·dt) exactly,
/// reaches it (so the period is not ignored: a coarser period allows a larger step), and meets
/// the next-step joint limits over its own dt wherever level 1 is feasible. A closed loop on the
/// synthetic model runs clean at every period.
#[test]
fn limits_hold_at_every_control_period() {
    for res in [Resolution::Strict, Resolution::Weighted] {
        for hz in [250.0, 500.0, 1000.0, 2000.0] {
            let mut p = problem(&Scenario::hard(), N);
            p.dt = 1.0 / hz;
            let mut c = QpController::new(p.clone(), settings(res)).unwrap();
            let mut inp = CycleInput::new(N, 6);
            let mut r = rng(17);
            let (mut box_v, mut limit_v, mut step_ratio) = (0.0f64, 0.0f64, 0.0f64);
            for _ in 0..2000 {
                fill(&mut r, &mut inp, &Scenario::hard());
                let tau = c.solve(&inp).clone();
                let t = c.telemetry();
                assert_eq!(t.outcome, Outcome::Optimal, "{res:?} {hz} Hz");
                box_v = box_v.max(box_violation(&p, &inp, &tau));
                for i in 0..N {
                    let step = (tau[i] - inp.tau_prev[i]).abs();
                    step_ratio = step_ratio.max(step / (p.tau_rate_max[i] * 1e-3));
                }
                if t.hard_violation == 0.0 {
                    // In rad/s² of q̈ over this dt: 1e-3 rad/s² is the tolerance of
                    // `limits_hold_in_both_modes` at 1 kHz (1e-9 rad, 1e-6 rad/s).
                    limit_v = limit_v.max(joint_limit_violation(&p, &inp, &tau));
                }
            }
            let want = p.dt / 1e-3;
            println!(
                "{res:?} {hz} Hz: box {box_v:.2e} N·m, largest step {step_ratio:.3} × the 1 ms step \
                 (allowed {want:.3}), next-step limit excess {limit_v:.2e} rad/s²"
            );
            assert!(box_v <= 0.0, "{res:?} {hz} Hz: box {box_v}");
            assert!(
                step_ratio <= want * (1.0 + 1e-12) && step_ratio >= 0.999 * want,
                "{res:?} {hz} Hz: step {step_ratio} of {want}"
            );
            assert!(limit_v <= 1e-3, "{res:?} {hz} Hz: limits {limit_v}");

            let mut rp = record_problem(N, 6);
            rp.dt = 1.0 / hz;
            let mut c = QpController::new(rp.clone(), settings(res)).unwrap();
            let states = record(9, (0.6 * hz) as usize, &mut c, true);
            assert_eq!(c.telemetry().fallbacks.total(), 0, "{res:?} {hz} Hz");
            let mut r2 = QpController::new(rp.clone(), settings(res)).unwrap();
            for inp in &states {
                let tau = r2.solve(inp).clone();
                assert_eq!(r2.telemetry().outcome, Outcome::Optimal);
                assert!(in_box(&rp, inp, &tau));
            }
        }
    }
}

/// `reset` forgets the warm starts (the active-set working sets, the SVDs' starting V): after it,
/// the same inputs give a fresh controller's torques bit for bit. Without it the strict cascade's
/// differ in the last digits (its null-space chain starts from the last V), which is what makes
/// the comparison a test; the weighted QP's exact paths land on the same bits either way.
#[test]
fn a_reset_controller_repeats_a_fresh_one_bit_for_bit() {
    for res in [Resolution::Strict, Resolution::Weighted] {
        let sc = Scenario::hard();
        let mut c = QpController::new(problem(&sc, N), settings(res)).unwrap();
        let mut inp = CycleInput::new(N, 6);
        let mut run = |c: &mut QpController| -> Vec<f64> {
            let mut r = rng(23);
            let mut out = Vec::new();
            for _ in 0..500 {
                fill(&mut r, &mut inp, &sc);
                out.extend_from_slice(c.solve(&inp).as_slice());
            }
            out
        };
        let first = run(&mut c);
        let carried = run(&mut c);
        c.reset();
        let again = run(&mut c);
        assert!(
            first == again,
            "{res:?}: a reset controller differs from a fresh one"
        );
        let differ = first.iter().zip(&carried).filter(|(a, b)| a != b).count();
        println!(
            "{res:?}: {differ} of {} torques differ without the reset",
            first.len()
        );
        if res == Resolution::Strict {
            assert!(differ > 0, "the warm starts changed nothing");
        }
    }
}
