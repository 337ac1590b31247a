#![allow(clippy::needless_range_loop, clippy::field_reassign_with_default)]
//! The fast paths against Clarabel, level by level: what a fast path answers is what Clarabel, the
//! solver behind it, answers for the same level problem.
mod common;

use common::*;
use nalgebra::DVector;
use tact_qp::*;

const N: usize = 7;

/// The fast paths' acceptance tolerance: every KKT condition (primal in row units relative to
/// 1 + |b|, dual in the level's scaled objective units) to 1e-9 (`active`, `kkt`, `slack`).
const FAST_TOL: f64 = 1e-9;

/// Clarabel's gap and feasibility tolerances in the reference solve: far below [`FAST_TOL`], so that
/// the reference is the level problem's optimum for this comparison.
const REFERENCE_TOL: f64 = 1e-12;

/// Clarabel's gap and feasibility tolerances at the controller's defaults (`SolverSettings`).
const DEFAULT_TOL: f64 = 1e-8;

/// The agreement asked of a level's objective value f against the reference, in the level's own
/// scaled units (rows of unit norm over u ∈ [−1, 1], P divided by its largest diagonal: the units
/// of Clarabel's stopping test and of the fast paths' acceptance test). A point meeting the KKT
/// conditions to ε (primal residual ε·(1 + |b_i|) per row, dual residual ε) is within
/// ε·(‖z‖₁·(1 + ‖b‖∞) + 2·nv) of the optimum, z the rows' multipliers (|x| ≤ 1 on the box); the
/// reference adds its gap, ε_ref·max(1, |f|). Ten times the sum, with ε = [`FAST_TOL`]; z, b and f
/// are the reference's. The multiplier term is needed: a fixed fraction of max(1, |f|) alone does
/// not bound what the fast paths' tolerance allows, as one cycle shows (a damped task level whose
/// fast-path point meets a row to 3.4e-10, within that tolerance, where the row's multiplier is
/// about 5e4: its objective is 1.6e-5 below the reference's −7.96, at a torque 1.1e-7 N·m away).
fn objective_tol(e: &ExportedQp, f: f64) -> f64 {
    let z1: f64 = e.z.iter().map(|v| v.abs()).sum();
    let b_inf = e.b.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    10.0 * (FAST_TOL * (z1 * (1.0 + b_inf) + 2.0 * e.n() as f64) + REFERENCE_TOL * f.abs().max(1.0))
}

/// The agreement asked of a minimal violation (s* per level-1 slack, s₂*) against the reference, in
/// row units: the slacks are primal variables, which the fast paths' certificates meet to
/// [`FAST_TOL`] relative to 1 + |b|, ten times that.
fn slack_tol(e: &ExportedQp) -> f64 {
    let b_inf = e.b.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    10.0 * FAST_TOL * (1.0 + b_inf)
}

/// Level 1's objective against Clarabel at the controller's own settings (the fallback as it
/// runs): its duality gap is below [`DEFAULT_TOL`]·max(1, |f|) (Clarabel's relative gap), 100 times
/// that for the residual terms (as in [`objective_tol`], whose ‖z‖₁(1 + ‖b‖∞) is of the order of
/// |f| on level 1, where each slack's multiplier is 1 + s).
fn default_tol(f: f64) -> f64 {
    100.0 * DEFAULT_TOL * f.abs().max(1.0)
}

/// Level 1's slacks against the fallback: f = Σ(½s² + s) is strongly convex in s with modulus 1 and
/// its optimum s* unique, so a feasible s with f(s) − f(s*) ≤ tol has ‖s − s*‖₂ ≤ √(2·tol). An error
/// in the slacks costs only second order where it trades one slack against another through u (two
/// rows coupled by the arm's inertia), so no first-order bound holds: one cycle's Clarabel answer
/// moves s₃ by −1.6e-5 and the barrier's slack by +9.2e-5 at an objective 1e-8 above the optimum.
fn default_slack_tol(f: f64) -> f64 {
    (2.0 * default_tol(f)).sqrt()
}

/// A configuration of the controller and which of its levels have a unique optimum.
struct Config {
    name: &'static str,
    settings: QpSettings,
    /// The level whose optimum is the final torque and is unique (a strictly convex QP): the damped
    /// task level (strict) or the weighted QP. `None`: the undamped strict cascade, whose final
    /// level is strictly convex but sits on the kept optima of the levels above; its torque
    /// difference is reported, not asserted.
    unique: Option<ClarabelProblem>,
}

fn configs() -> Vec<Config> {
    // The robot's configuration (tact-control's `PrioritizedParams` default, with the WAM's stiffness
    // range 125-1875 in the weighted posture weight).
    let mut robot = QpSettings::default();
    robot.safety_axes = SafetyAxes::OneSided;
    robot.joint_limits = JointLimitForm::Damper {
        gain: 10.0,
        speed_gain: None,
    };
    robot.posture_metric = PostureMetric::Inertia;
    robot.task_damping = 1e-2;
    robot.safety_activation = 0.02;
    robot.tolerances.violation_margin = 1e-3;
    robot.weights.posture = 1e-2 * 125.0 / 1875.0;
    // No wall-clock limit: a loaded test machine must not turn a preempted solve into a timeout.
    robot.solver.time_limit = f64::INFINITY;
    let mut robot_weighted = robot.clone();
    robot_weighted.resolution = Resolution::Weighted;
    // The crate's defaults: the safety level as a 3-D objective, every strict level a QP of its own.
    let mut defaults = QpSettings::default();
    defaults.solver.time_limit = f64::INFINITY;
    let mut defaults_weighted = defaults.clone();
    defaults_weighted.resolution = Resolution::Weighted;
    vec![
        Config {
            name: "robot, strict",
            settings: robot,
            unique: Some(ClarabelProblem::Task),
        },
        Config {
            name: "robot, weighted",
            settings: robot_weighted,
            unique: Some(ClarabelProblem::Weighted),
        },
        Config {
            name: "defaults, strict",
            settings: defaults,
            unique: None,
        },
        Config {
            name: "defaults, weighted",
            settings: defaults_weighted,
            unique: Some(ClarabelProblem::Weighted),
        },
    ]
}

/// u = (τ − c)/w of the cycle's scaling (0 where the box has no width).
fn scaled(s: &TorqueScaling, tau: &DVector<f64>) -> Vec<f64> {
    (0..tau.len())
        .map(|i| {
            let w = s.half_width[i];
            if w > 0.0 {
                (tau[i] - s.centre[i]) / w
            } else {
                0.0
            }
        })
        .collect()
}

/// x = (u, slacks) for an exported QP whose variables after u are slacks: each slack at the smallest
/// value its rows allow at u (the objectives rise in every slack on its feasible side).
fn with_slacks(e: &ExportedQp, u: &[f64]) -> Vec<f64> {
    let n = u.len();
    let mut x = u.to_vec();
    x.resize(e.n(), 0.0);
    let mut au = vec![0.0; e.m()];
    e.a.mul_add(&x, &mut au);
    for k in n..e.n() {
        let mut lo: f64 = 0.0;
        for idx in e.a.colptr[k]..e.a.colptr[k + 1] {
            let (r, a) = (e.a.rowval[idx], e.a.nzval[idx]);
            // A_u·u + a·s ≤ b with a < 0: s ≥ (b − A_u·u)/a.
            if a < 0.0 {
                lo = lo.max((e.b[r] - au[r]) / a);
            }
        }
        x[k] = lo;
    }
    x
}

/// ½ xᵀ P x from P's upper triangle.
fn half_quad(p: &Csc, x: &[f64]) -> f64 {
    let mut v = 0.0;
    for j in 0..p.ncols {
        for k in p.colptr[j]..p.colptr[j + 1] {
            let i = p.rowval[k];
            v += if i == j { 0.5 } else { 1.0 } * p.nzval[k] * x[i] * x[j];
        }
    }
    v
}

/// Σ(½s² + s): level 1's objective (one term per slack), the one-sided level 2's (s₂*).
fn violation_objective(s: &[f64]) -> f64 {
    s.iter().map(|&v| 0.5 * v * v + v).sum()
}

/// What one level showed over a configuration's cycles.
#[derive(Default, Clone, Copy)]
struct LevelStats {
    /// Cycles the fast controller answered the level by a fast path, by Clarabel, or had it
    /// inactive (or posed no QP for it).
    fast: usize,
    clarabel: usize,
    inactive: usize,
    /// Fast-path cycles of a minimal-violation level with s* > 0 (level 1) or s₂* > 0.
    positive: usize,
    /// Against the reference, over the exact chains (this level and every level above it answered
    /// by a fast path or inactive): the largest |Δf| and |Δs| as fractions of their tolerances, and
    /// |Δf| itself.
    exact: usize,
    f_ratio: f64,
    f_diff: f64,
    s_ratio: f64,
    s_diff: f64,
    /// Against the reference where Clarabel answered this level or one above in the fast
    /// controller (reported: Clarabel's own accuracy, not a fast path's), relative to max(1, |f|).
    mixed_rel: f64,
    /// Against Clarabel at the controller's settings, relative to max(1, |f|) (level 1: as a
    /// fraction of [`default_tol`], asserted).
    fallback_rel: f64,
    fallback_s: f64,
}

impl LevelStats {
    fn count(&mut self, status: LevelStatus) {
        match status {
            LevelStatus::FastPath => self.fast += 1,
            LevelStatus::Solved => self.clarabel += 1,
            _ => self.inactive += 1,
        }
    }

    /// Objective f of the fast controller against the reference's f_ref.
    fn objective(&mut self, exact: bool, f: f64, f_ref: f64, tol: f64) {
        let d = (f - f_ref).abs();
        if exact {
            self.exact += 1;
            self.f_ratio = self.f_ratio.max(d / tol);
            self.f_diff = self.f_diff.max(d);
        } else {
            self.mixed_rel = self.mixed_rel.max(d / f_ref.abs().max(1.0));
        }
    }

    fn slack(&mut self, exact: bool, s: f64, s_ref: f64, tol: f64) {
        if exact {
            let d = (s - s_ref).abs();
            self.s_ratio = self.s_ratio.max(d / tol);
            self.s_diff = self.s_diff.max(d);
        }
    }
}

/// The seeded cycles, grouped by problem (a controller's problem is fixed).
fn groups(settings: &QpSettings) -> Vec<(QpProblem, Vec<CycleInput>)> {
    let (hard, nominal) = (Scenario::hard(), Scenario::nominal());
    let mut barrier = Scenario::nominal();
    barrier.barrier = true;
    barrier.p_user = 1.0;
    barrier.p_near_limit = 0.05;
    let mut r = rng(41);
    let mut random = |sc: &Scenario, count: usize, close_head: bool| {
        (0..count)
            .map(|_| {
                let mut inp = CycleInput::new(N, 6);
                fill(&mut r, &mut inp, sc);
                if close_head {
                    // Head within 0.1-0.25 m, inside d_min = 0.15 m for a third of the cycles: the
                    // barrier binds and is often infeasible together with the box.
                    inp.barrier.distance = 0.1 + 0.15 * (inp.barrier.distance - 0.1) / 0.9;
                }
                inp
            })
            .collect::<Vec<_>>()
    };
    // Joints at their limits moving towards them under 2 % rate limits: s* > 0 in many cycles.
    let hard_cycles = random(&hard, 600, false);
    let nominal_cycles = random(&nominal, 600, false);
    let barrier_cycles = random(&barrier, 600, true);
    // Closed loops on the synthetic model, a user passing by, with and without the barrier.
    let mut recorder = QpController::new(record_problem(N, 6), settings.clone()).unwrap();
    let mut recorded = record(12, 600, &mut recorder, true);
    recorded.extend(record(13, 600, &mut recorder, false));
    vec![
        (problem(&hard, N), hard_cycles),
        (problem(&nominal, N), nominal_cycles),
        (problem(&barrier, N), barrier_cycles),
        (record_problem(N, 6), recorded),
    ]
}

/// Every level a fast path answers, against Clarabel on the same level problem. Three controllers
/// per problem see the same seeded cycles (random WAM-sized states: joints at their limits under
/// tight rate limits, free motion, the barrier with the head inside d_min; and closed loops on the
/// synthetic model), in four configurations (the robot's, strict and weighted; the crate's
/// defaults, strict and weighted): one with the fast paths; the reference, without them and with
/// Clarabel at 1e-12 (every active level through Clarabel); and the fallback as it runs, without
/// them at the controller's own Clarabel settings. Per level, against the reference, wherever the
/// level and every level above it were answered by fast paths (so that both controllers solve the
/// same level problem, up to the fast paths' own accuracy in the levels above):
///
/// * level 1: s* per slack and Σ(½s*² + s*), the cycles with s* > 0 among them (rows infeasible
///   together with the box, answered by the vertex or lower-bound certificates);
/// * the one-sided level 2: s₂* and ½s₂*² + s₂*;
/// * every other level (the safety, task and posture QPs, the weighted QP): the reference's
///   objective at its solution against the same exported QP's objective at the fast controller's
///   torque (its slack at the smallest value the rows allow);
/// * the torque, where that level's optimum is unique (the damped task level, the weighted QP):
///   ½‖x_fast − x_ref‖²_P ≤ 4·tol in the level's own metric P (f(x) − f* ≥ ½‖x − x*‖²_P on the
///   feasible set, so each point within tol of f* is within √(2·tol) of x* in that metric); |Δτ|
///   in N·m is printed beside it.
///
/// Tolerances: [`objective_tol`] and [`slack_tol`], from the fast paths' and the reference's
/// tolerances. Against the fallback, level 1 is asserted within [`default_tol`] (objective) and
/// [`default_slack_tol`] (slacks); the other levels and the torques are printed, as Clarabel's own
/// accuracy at its default settings, which is coarser than the fast paths' in three ways:
///
/// * at its relative gap of 1e-8 it resolves level 1's objective to 1e-8 of its value, which
///   reaches 4e5 where joints move at up to their speed limits within 1 mm of their position
///   limits (s* of hundreds of row units): slacks that are 0 stay at 1e-4 (the 1e-12 reference
///   agrees with the fast paths' slacks to 7.1e-8);
/// * where two slacks trade through u the objective is flat to first order, so a slack is resolved
///   only to √(2·gap) (hence [`default_slack_tol`]);
/// * at its absolute gap of 1e-8, on a weighted QP whose scaled objective is 1e-6 (the task nearly
///   met), it stops where the objective is flat at a torque up to 1 N·m from the optimum (on the
///   synthetic closed loops, where the fast path is within 4e-5 N·m of the reference).
///
/// The levels below a Clarabel answer keep its s* and optima, so the two controllers then pose
/// slightly different level problems, and those levels differ by more than Clarabel's tolerance of
/// their own (printed as "below a Clarabel answer"). Cycles where a Clarabel-only controller does
/// not reach `Optimal` (its fallback) are left out and counted.
#[test]
fn fast_paths_agree_with_clarabel_level_by_level() {
    let started = std::time::Instant::now();
    for config in configs() {
        let strict = config.settings.resolution == Resolution::Strict;
        let one_sided = config.settings.safety_axes == SafetyAxes::OneSided;
        // Level 1, 2, 3, 4, weighted.
        let mut stats = [LevelStats::default(); 5];
        let (mut torque_ratio, mut torque_nm) = (0.0f64, 0.0f64);
        // Per group of cycles (see `groups`).
        let mut torque_fallback_nm = [0.0f64; 4];
        let (mut cycles, mut left_out, mut without_clarabel) = (0usize, 0usize, 0usize);
        let mut reference_settings = config.settings.clone();
        reference_settings.solver.tol_gap_abs = REFERENCE_TOL;
        reference_settings.solver.tol_gap_rel = REFERENCE_TOL;
        reference_settings.solver.tol_feas = REFERENCE_TOL;
        reference_settings.solver.max_iter = 200;
        reference_settings.solver.accept_almost_solved = true;
        for (group, (p, states)) in groups(&config.settings).into_iter().enumerate() {
            let mut fast = QpController::new(p.clone(), config.settings.clone()).unwrap();
            let mut reference = QpController::new(p.clone(), reference_settings.clone()).unwrap();
            reference.set_level_solver(LevelSolverKind::Clarabel);
            let mut fallback = QpController::new(p.clone(), config.settings.clone()).unwrap();
            fallback.set_level_solver(LevelSolverKind::Clarabel);
            for inp in &states {
                let tf = fast.solve(inp).clone();
                let tel = fast.telemetry().clone();
                assert_eq!(tel.outcome, Outcome::Optimal, "{}", config.name);
                let (sf, s2f) = {
                    let (s, s2) = fast.minimal_violations();
                    (s.to_vec(), s2)
                };
                reference.solve(inp);
                fallback.solve(inp);
                if reference.telemetry().outcome != Outcome::Optimal
                    || fallback.telemetry().outcome != Outcome::Optimal
                {
                    left_out += 1;
                    continue;
                }
                cycles += 1;
                if tel.solver_calls == 0 {
                    without_clarabel += 1;
                }
                let rtel = reference.telemetry().clone();
                let scaling = reference.torque_scaling();
                let uf = scaled(&scaling, &tf);
                let (sr, s2r) = {
                    let (s, s2) = reference.minimal_violations();
                    (s.to_vec(), s2)
                };
                let (sd, s2d) = {
                    let (s, s2) = fallback.minimal_violations();
                    (s.to_vec(), s2)
                };
                // Whether every level so far was answered by a fast path (or inactive).
                let mut chain = true;
                let mut link = |status: LevelStatus| {
                    chain &= matches!(status, LevelStatus::FastPath | LevelStatus::Inactive);
                    chain
                };

                // Level 1: s* per slack and its objective.
                let status = tel.level(Level::Hard).status;
                stats[0].count(status);
                let exact = link(status);
                if rtel.level(Level::Hard).status == LevelStatus::Solved {
                    let e = reference.export(ClarabelProblem::Hard);
                    let (f, f_ref) = (violation_objective(&sf), violation_objective(&sr));
                    let s = &mut stats[0];
                    if exact && status == LevelStatus::FastPath && sf.iter().any(|&v| v > 0.0) {
                        s.positive += 1;
                    }
                    s.objective(exact, f, f_ref, objective_tol(&e, f_ref));
                    for k in 0..sf.len() {
                        s.slack(exact, sf[k], sr[k], slack_tol(&e));
                    }
                    let f_def = violation_objective(&sd);
                    s.fallback_rel = s.fallback_rel.max((f - f_def).abs() / default_tol(f_def));
                    let tol = default_slack_tol(f_def);
                    for k in 0..sf.len() {
                        s.fallback_s = s.fallback_s.max((sf[k] - sd[k]).abs() / tol);
                    }
                } else {
                    assert_eq!(status, LevelStatus::Inactive, "{}", config.name);
                }

                // Level 2 (strict).
                if strict {
                    let status = tel.level(Level::Safety).status;
                    stats[1].count(status);
                    let exact = link(status);
                    let s = &mut stats[1];
                    if rtel.level(Level::Safety).status != LevelStatus::Solved {
                        assert_eq!(status, LevelStatus::Inactive, "{}", config.name);
                    } else if one_sided {
                        let e = reference.export(ClarabelProblem::Safety);
                        if exact && status == LevelStatus::FastPath && s2f > 0.0 {
                            s.positive += 1;
                        }
                        let (f, f_ref) = (violation_objective(&[s2f]), violation_objective(&[s2r]));
                        s.objective(exact, f, f_ref, objective_tol(&e, f_ref));
                        s.slack(exact, s2f, s2r, slack_tol(&e));
                        let f_def = violation_objective(&[s2d]);
                        s.fallback_rel = s.fallback_rel.max((f - f_def).abs() / f_def.max(1.0));
                    } else {
                        let e = reference.export(ClarabelProblem::Safety);
                        let f_ref = e.objective_at(&e.x);
                        let f = e.objective_at(&with_slacks(&e, &uf));
                        s.objective(exact, f, f_ref, objective_tol(&e, f_ref));
                        let d = fallback.export(ClarabelProblem::Safety);
                        let (f, f_def) =
                            (d.objective_at(&with_slacks(&d, &uf)), d.objective_at(&d.x));
                        s.fallback_rel =
                            s.fallback_rel.max((f - f_def).abs() / f_def.abs().max(1.0));
                    }
                }

                // The QP levels: levels 3 and 4 (strict), the weighted QP.
                let qp_levels: &[(usize, ClarabelProblem, LevelStatus)] = if strict {
                    &[
                        (2, ClarabelProblem::Task, tel.level(Level::Task).status),
                        (
                            3,
                            ClarabelProblem::Posture,
                            tel.level(Level::Posture).status,
                        ),
                    ]
                } else {
                    &[(4, ClarabelProblem::Weighted, tel.weighted.status)]
                };
                for &(k, problem, status) in qp_levels {
                    // A level the reference poses no QP for (the posture below the damped task
                    // level, which acts through q̈⁰) has nothing to compare.
                    let posed = match problem {
                        ClarabelProblem::Weighted => rtel.weighted.status,
                        _ => rtel.levels[problem.index()].status,
                    };
                    if posed != LevelStatus::Solved {
                        stats[k].inactive += 1;
                        continue;
                    }
                    stats[k].count(status);
                    let exact = link(status);
                    let e = reference.export(problem);
                    let xf = with_slacks(&e, &uf);
                    let f_ref = e.objective_at(&e.x);
                    stats[k].objective(exact, e.objective_at(&xf), f_ref, objective_tol(&e, f_ref));
                    let d = fallback.export(problem);
                    let (f, f_def) = (d.objective_at(&with_slacks(&d, &uf)), d.objective_at(&d.x));
                    stats[k].fallback_rel = stats[k]
                        .fallback_rel
                        .max((f - f_def).abs() / f_def.abs().max(1.0));
                    let nm = |a: &[f64], b: &[f64]| {
                        (0..N)
                            .map(|i| ((a[i] - b[i]) * scaling.half_width[i]).abs())
                            .fold(0.0, f64::max)
                    };
                    if config.unique == Some(problem) || problem == ClarabelProblem::Posture {
                        let d = nm(&uf, &scaled(&scaling, fallback.torque()));
                        torque_fallback_nm[group] = torque_fallback_nm[group].max(d);
                        if exact {
                            let dx: Vec<f64> = xf.iter().zip(&e.x).map(|(a, b)| a - b).collect();
                            if config.unique == Some(problem) {
                                let tol = objective_tol(&e, f_ref);
                                torque_ratio = torque_ratio.max(half_quad(&e.p, &dx) / (4.0 * tol));
                            }
                            torque_nm = torque_nm.max(nm(&xf, &e.x));
                        }
                    }
                }
            }
        }
        let names = ["level 1", "level 2", "level 3", "level 4", "weighted"];
        println!(
            "{}: {cycles} cycles ({left_out} left out: a Clarabel-only controller fell back), \
             {without_clarabel} answered without any Clarabel solve",
            config.name
        );
        for (k, s) in stats.iter().enumerate() {
            if s.fast + s.clarabel == 0 {
                continue;
            }
            let positive = if k < 2 {
                format!(", {} of them with s > 0", s.positive)
            } else {
                String::new()
            };
            println!(
                "  {}: answered by a fast path {}, by Clarabel {}, inactive {}; against the 1e-12 reference \
                 over {} exact chains{positive}: |Δf| ≤ {:.1e} ({:.3} of its tolerance), |Δs| ≤ {:.1e} \
                 ({:.3}); below a Clarabel answer |Δf| ≤ {:.1e} (relative); against the fallback \
                 {:.1e}{}",
                names[k],
                s.fast,
                s.clarabel,
                s.inactive,
                s.exact,
                s.f_diff,
                s.f_ratio,
                s.s_diff,
                s.s_ratio,
                s.mixed_rel,
                s.fallback_rel,
                if k == 0 {
                    format!(" of its tolerance (slacks {:.3})", s.fallback_s)
                } else {
                    " (relative)".into()
                }
            );
        }
        let fallback_nm = format!(
            "against the fallback |Δτ| ≤ {:.2e} / {:.2e} / {:.2e} / {:.2e} N·m (limits / free / barrier / \
             closed loops)",
            torque_fallback_nm[0],
            torque_fallback_nm[1],
            torque_fallback_nm[2],
            torque_fallback_nm[3]
        );
        match config.unique {
            Some(p) => println!(
                "  torque ({}, unique), exact chains: ½‖Δx‖²_P at {torque_ratio:.3} of 4·tol, |Δτ| ≤ \
                 {torque_nm:.2e} N·m; {fallback_nm}",
                p.name()
            ),
            None => println!(
                "  torque (reported): exact chains |Δτ| ≤ {torque_nm:.2e} N·m; {fallback_nm}"
            ),
        }
        for (k, s) in stats.iter().enumerate() {
            assert!(
                s.f_ratio <= 1.0 && s.s_ratio <= 1.0,
                "{}: {}: objective at {} and slack at {} of their tolerances",
                config.name,
                names[k],
                s.f_ratio,
                s.s_ratio
            );
        }
        assert!(
            stats[0].fallback_rel <= 1.0 && stats[0].fallback_s <= 1.0,
            "{}: level 1 against the fallback",
            config.name
        );
        assert!(
            torque_ratio <= 1.0,
            "{}: torque at {torque_ratio} of its tolerance",
            config.name
        );
        // Coverage: every level compared over fast-path answers, level 1 with s* > 0 among them.
        assert!(stats[0].exact > 1000, "{}: level 1", config.name);
        assert!(stats[0].positive > 300, "{}: level 1, s* > 0", config.name);
        let levels: &[usize] = match (strict, config.unique) {
            (true, Some(_)) => &[1, 2],
            (true, None) => &[1, 2, 3],
            (false, _) => &[4],
        };
        for &k in levels {
            assert!(stats[k].exact > 500, "{}: {}", config.name, names[k]);
        }
        if one_sided && strict {
            assert!(stats[1].positive > 100, "{}: s₂* > 0", config.name);
        }
    }
    println!("{:.1} s", started.elapsed().as_secs_f64());
}

/// Every checkpoint is exact: with any one of them left out (`Checkpoints::ALL.without`) the
/// cascade reaches the same final optimum. On the configurations whose final level is strictly
/// convex (its optimum unique), in every cycle where the full cascade took the checkpoint and
/// neither controller called Clarabel, the two torques are compared on the final level of a
/// reference (Clarabel on every level at 1e-12, as in
/// `fast_paths_agree_with_clarabel_level_by_level`): each is within `objective_tol` of the
/// optimum in objective, so by strong convexity ½‖x_a − x_b‖²_P ≤ 4·tol.
#[test]
fn each_checkpoint_left_out_gives_the_same_optimum() {
    const STATES: usize = 150;
    for config in configs() {
        let Some(problem) = config.unique else {
            continue;
        };
        let mut reference_settings = config.settings.clone();
        reference_settings.level_solver = LevelSolverKind::Clarabel;
        reference_settings.solver.tol_gap_abs = REFERENCE_TOL;
        reference_settings.solver.tol_gap_rel = REFERENCE_TOL;
        reference_settings.solver.tol_feas = REFERENCE_TOL;
        reference_settings.solver.max_iter = 200;
        reference_settings.solver.accept_almost_solved = true;
        let (mut hits, mut compared) = ([0usize; 6], [0usize; 6]);
        let mut worst = 0.0f64;
        for (p, states) in groups(&config.settings) {
            let mut all = QpController::new(p.clone(), config.settings.clone()).unwrap();
            let mut reference = QpController::new(p.clone(), reference_settings.clone()).unwrap();
            let mut without: Vec<QpController> = Checkpoint::ALL
                .iter()
                .map(|&c| {
                    let mut s = config.settings.clone();
                    s.checkpoints = Checkpoints::ALL.without(c);
                    QpController::new(p.clone(), s).unwrap()
                })
                .collect();
            for inp in states.iter().take(STATES) {
                let before = all.telemetry().checkpoints.hit;
                let ta = all.solve(inp).clone();
                let tel = all.telemetry().clone();
                assert_eq!(tel.outcome, Outcome::Optimal, "{}", config.name);
                reference.solve(inp);
                let optimal = reference.telemetry().outcome == Outcome::Optimal;
                let e = reference.export(problem);
                let scaling = reference.torque_scaling();
                let xa = with_slacks(&e, &scaled(&scaling, &ta));
                for (k, &c) in Checkpoint::ALL.iter().enumerate() {
                    let tw = without[k].solve(inp).clone();
                    let wtel = without[k].telemetry();
                    assert_eq!(wtel.outcome, Outcome::Optimal, "{}", config.name);
                    if tel.checkpoints.hit[c.index()] == before[c.index()] {
                        continue;
                    }
                    hits[k] += 1;
                    if !optimal || tel.solver_calls > 0 || wtel.solver_calls > 0 {
                        continue;
                    }
                    compared[k] += 1;
                    let xw = with_slacks(&e, &scaled(&scaling, &tw));
                    let dx: Vec<f64> = xa.iter().zip(&xw).map(|(a, b)| a - b).collect();
                    let tol = objective_tol(&e, e.objective_at(&e.x));
                    let ratio = half_quad(&e.p, &dx) / (4.0 * tol);
                    worst = worst.max(ratio);
                    assert!(
                        ratio <= 1.0,
                        "{}: without {}: ½‖Δx‖²_P at {ratio} of 4·tol",
                        config.name,
                        c.name()
                    );
                }
            }
        }
        println!(
            "{}: per checkpoint (hits, compared): {:?}; worst ½‖Δx‖²_P at {worst:.3} of 4·tol",
            config.name,
            Checkpoint::ALL
                .iter()
                .enumerate()
                .map(|(k, c)| (c.name(), hits[k], compared[k]))
                .collect::<Vec<_>>()
        );
        // Coverage: every checkpoint that hits is compared somewhere.
        for k in 0..6 {
            assert!(
                hits[k] == 0 || compared[k] > 0,
                "{}: {} hit {} times, never compared",
                config.name,
                Checkpoint::ALL[k].name(),
                hits[k]
            );
        }
        assert!(compared.iter().sum::<usize>() > 200, "{}", config.name);
    }
}
