//! Read-only export of the Clarabel problems, exactly as the controller's solvers hold them, so
//! that other solvers and tools outside the project can solve the same QPs (used by
//! `solver-bench`).
//!
//! Each of the five problems (levels 1-4 and the weighted QP) is Clarabel's standard form
//!
//! ```text
//! minimise ½ xᵀ P x + qᵀ x   subject to   A x + s = b,  s ∈ K,
//! ```
//!
//! with P stored as its upper triangle, A and P in compressed sparse column form with the fixed
//! pattern of the problem (entries that are zero in a cycle stay stored), and K a product of
//! zero cones (equalities A x = b) and nonnegative cones (A x ≤ b), in row order. The decision
//! variable is x = (u, s): the scaled torques u (τ = c + w ∘ u, see [`TorqueScaling`]), then the
//! problem's slacks if it has any (level 1: one per joint and one per barrier row; the one-sided
//! safety level and the weighted QP with a one-sided safety row: one). Clarabel's equilibration
//! and presolve are off in this crate, so the data exported is the data Clarabel iterated on.
//!
//! The same problem in OSQP's form l ≤ A x ≤ u (same P, q, A) is given by
//! [`ExportedQp::osqp_bounds`]: zero-cone rows l = u = b, nonnegative rows l = −∞, u = b.
//!
//! Exporting allocates (it copies the data out); it is meant for recording, not for the control
//! loop. Data and solution are those of each solver's last solve: call it right after the cycle
//! whose problems you want, and use [`QpController::solved_last_cycle`] to know which of the five
//! Clarabel solved in that cycle (a fast path skips Clarabel).

use clarabel::solver::{DefaultSettings, SolverStatus, SupportedConeT};

use crate::controller::QpController;

/// One of the controller's five Clarabel problems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ClarabelProblem {
    /// Level 1 (hard): minimal violation of the joint-limit and barrier rows under the torque box.
    Hard,
    /// Level 2 (safety), strict resolution.
    Safety,
    /// Level 3 (task), strict resolution.
    Task,
    /// Level 4 (posture), strict resolution.
    Posture,
    /// The weighted QP (weighted resolution, after level 1).
    Weighted,
}

impl ClarabelProblem {
    /// All five, in the controller's order.
    pub const ALL: [ClarabelProblem; 5] = [
        ClarabelProblem::Hard,
        ClarabelProblem::Safety,
        ClarabelProblem::Task,
        ClarabelProblem::Posture,
        ClarabelProblem::Weighted,
    ];

    /// A short name: `hard`, `safety`, `task`, `posture`, `weighted`.
    pub fn name(self) -> &'static str {
        match self {
            ClarabelProblem::Hard => "hard",
            ClarabelProblem::Safety => "safety",
            ClarabelProblem::Task => "task",
            ClarabelProblem::Posture => "posture",
            ClarabelProblem::Weighted => "weighted",
        }
    }

    /// Index in [`ClarabelProblem::ALL`].
    pub fn index(self) -> usize {
        match self {
            ClarabelProblem::Hard => 0,
            ClarabelProblem::Safety => 1,
            ClarabelProblem::Task => 2,
            ClarabelProblem::Posture => 3,
            ClarabelProblem::Weighted => 4,
        }
    }
}

/// A sparse matrix in compressed sparse column form (0-based indices), as Clarabel stores it.
#[derive(Debug, Clone, PartialEq)]
pub struct Csc {
    /// Number of rows.
    pub nrows: usize,
    /// Number of columns.
    pub ncols: usize,
    /// Column pointers (ncols + 1): the entries of column j are `colptr[j]..colptr[j + 1]`.
    pub colptr: Vec<usize>,
    /// Row index of each stored entry.
    pub rowval: Vec<usize>,
    /// Value of each stored entry (explicit zeros included).
    pub nzval: Vec<f64>,
}

impl Csc {
    /// y += M x (M this matrix as stored; for an upper triangle this is not the symmetric product).
    pub fn mul_add(&self, x: &[f64], y: &mut [f64]) {
        for j in 0..self.ncols {
            for k in self.colptr[j]..self.colptr[j + 1] {
                y[self.rowval[k]] += self.nzval[k] * x[j];
            }
        }
    }
}

/// A block of Clarabel's cone layout, in row order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cone {
    /// `dim` equality rows: A x = b.
    Zero(usize),
    /// `dim` inequality rows: A x ≤ b.
    Nonnegative(usize),
}

impl Cone {
    /// Number of rows of the block.
    pub fn dim(self) -> usize {
        match self {
            Cone::Zero(d) | Cone::Nonnegative(d) => d,
        }
    }
}

/// τ = c + w ∘ u: how the scaled torque variables u of the last cycle map to torques [N·m].
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueScaling {
    /// Centre of each joint's torque box (torque box ∩ rate box) [N·m].
    pub centre: Vec<f64>,
    /// Half-width (or [`crate::QpSettings::torque_scale`] on an unbounded side) [N·m].
    pub half_width: Vec<f64>,
}

/// One QP as its Clarabel solver holds it, with Clarabel's result of its last solve.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportedQp {
    /// Which problem.
    pub problem: ClarabelProblem,
    /// P (n×n), upper triangle.
    pub p: Csc,
    /// q (n).
    pub q: Vec<f64>,
    /// A (m×n).
    pub a: Csc,
    /// b (m).
    pub b: Vec<f64>,
    /// The cone layout of the m rows.
    pub cones: Vec<Cone>,
    /// Clarabel's status of the last solve.
    pub status: SolverStatus,
    /// Its iterations.
    pub iterations: u32,
    /// Its own solve time \[s\].
    pub solve_time: f64,
    /// Its primal solution x (n).
    pub x: Vec<f64>,
    /// Its dual solution z (m), the rows' multipliers: P x + q + Aᵀ z = 0 at the optimum, z ≥ 0 on
    /// the nonnegative cones.
    pub z: Vec<f64>,
    /// Its objective ½ xᵀ P x + qᵀ x at x.
    pub objective: f64,
}

impl ExportedQp {
    /// Number of variables.
    pub fn n(&self) -> usize {
        self.q.len()
    }

    /// Number of constraint rows.
    pub fn m(&self) -> usize {
        self.b.len()
    }

    /// OSQP's bounds l ≤ A x ≤ u of the same problem: zero-cone rows l = u = b, nonnegative rows
    /// l = −∞ (`f64::NEG_INFINITY`; OSQP itself uses −1e30), u = b.
    pub fn osqp_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let mut l = Vec::with_capacity(self.m());
        let mut row = 0;
        for c in &self.cones {
            for _ in 0..c.dim() {
                l.push(match c {
                    Cone::Zero(_) => self.b[row],
                    Cone::Nonnegative(_) => f64::NEG_INFINITY,
                });
                row += 1;
            }
        }
        (l, self.b.clone())
    }

    /// ½ xᵀ P x + qᵀ x (P symmetric, from its upper triangle).
    pub fn objective_at(&self, x: &[f64]) -> f64 {
        let mut v = 0.0;
        for j in 0..self.p.ncols {
            for k in self.p.colptr[j]..self.p.colptr[j + 1] {
                let i = self.p.rowval[k];
                let pij = self.p.nzval[k];
                v += if i == j {
                    0.5 * pij * x[i] * x[i]
                } else {
                    pij * x[i] * x[j]
                };
            }
        }
        v + self.q.iter().zip(x).map(|(a, b)| a * b).sum::<f64>()
    }

    /// Largest violation of the constraints by x: max over rows of |A x − b| (zero cones) and
    /// (A x − b)⁺ (nonnegative cones); 0 when x is feasible.
    pub fn violation_at(&self, x: &[f64]) -> f64 {
        let mut ax = vec![0.0; self.m()];
        self.a.mul_add(x, &mut ax);
        let mut worst: f64 = 0.0;
        let mut row = 0;
        for c in &self.cones {
            for _ in 0..c.dim() {
                let r = ax[row] - self.b[row];
                worst = worst.max(match c {
                    Cone::Zero(_) => r.abs(),
                    Cone::Nonnegative(_) => r.max(0.0),
                });
                row += 1;
            }
        }
        worst
    }
}

impl QpController {
    /// `problem` as its Clarabel solver holds it now, with the result of its last solve (see the
    /// module docs). Allocates.
    pub fn export(&self, problem: ClarabelProblem) -> ExportedQp {
        let (qps, _, _) = self.export_view();
        let solver = qps[problem.index()].last_solver();
        let d = &solver.data;
        let csc = |m: &clarabel::algebra::CscMatrix<f64>| Csc {
            nrows: m.m,
            ncols: m.n,
            colptr: m.colptr.clone(),
            rowval: m.rowval.clone(),
            nzval: m.nzval.clone(),
        };
        let cones = d
            .cones
            .iter()
            .map(|c| match c {
                SupportedConeT::ZeroConeT(k) => Cone::Zero(*k),
                SupportedConeT::NonnegativeConeT(k) => Cone::Nonnegative(*k),
                // The crate builds zero and nonnegative cones only.
                _ => unreachable!("tact-qp builds zero and nonnegative cones only"),
            })
            .collect();
        let s = &solver.solution;
        ExportedQp {
            problem,
            p: csc(&d.P),
            q: d.q.clone(),
            a: csc(&d.A),
            b: d.b.clone(),
            cones,
            status: s.status,
            iterations: s.iterations,
            solve_time: s.solve_time,
            x: s.x.clone(),
            z: s.z.clone(),
            objective: s.obj_val,
        }
    }

    /// The problems Clarabel solved in the last cycle, in the order they were solved (none when
    /// every level took its fast path or was inactive).
    pub fn solved_last_cycle(&self) -> Vec<ClarabelProblem> {
        let t = self.telemetry();
        let mut out = Vec::new();
        for (k, l) in t.levels.iter().enumerate() {
            if l.solver_status.is_some() {
                out.push(ClarabelProblem::ALL[k]);
            }
        }
        if t.weighted.solver_status.is_some() {
            out.push(ClarabelProblem::Weighted);
        }
        out
    }

    /// τ = c + w ∘ u of the last cycle.
    pub fn torque_scaling(&self) -> TorqueScaling {
        let (_, c, w) = self.export_view();
        TorqueScaling {
            centre: c.to_vec(),
            half_width: w.to_vec(),
        }
    }

    /// The Clarabel settings every solver of this controller uses (equilibration and presolve
    /// off, zeros kept, single-threaded QDLDL), to solve exported problems the same way.
    pub fn clarabel_settings(&self) -> DefaultSettings<f64> {
        crate::qp::clarabel_settings(&self.settings().solver)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CycleInput, LevelSolverKind, QpProblem, QpSettings, Resolution};
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{DefaultSolver, IPSolver};

    /// Torque limits ±`tau` with a rate of `dtau` per 1 ms cycle, position limits ±1 rad, speed
    /// limits 2 rad/s.
    fn problem(tau: f64, dtau: f64) -> QpProblem {
        let n = 3;
        let mut p = QpProblem::new(n, 3);
        for i in 0..n {
            p.tau_min[i] = -tau;
            p.tau_max[i] = tau;
            p.tau_rate_max[i] = dtau / p.dt;
            p.q_min[i] = -1.0;
            p.q_max[i] = 1.0;
            p.qdot_max[i] = 2.0;
        }
        p
    }

    /// A state where the level-1 rows bind: a joint close to its upper limit moving towards it.
    fn input() -> CycleInput {
        let n = 3;
        let mut inp = CycleInput::new(n, 3);
        for i in 0..n {
            inp.mass[(i, i)] = 0.5 + 0.1 * i as f64;
            inp.task.jacobian[(i, i)] = 1.0;
            inp.task.acc_des[i] = 3.0 - i as f64;
        }
        inp.mass[(0, 1)] = 0.05;
        inp.mass[(1, 0)] = 0.05;
        inp.q[0] = 0.999;
        inp.qdot[0] = 1.5;
        inp
    }

    fn resolve(e: &ExportedQp, settings: DefaultSettings<f64>) -> Vec<f64> {
        let mat = |c: &Csc| {
            CscMatrix::new(
                c.nrows,
                c.ncols,
                c.colptr.clone(),
                c.rowval.clone(),
                c.nzval.clone(),
            )
        };
        let cones: Vec<SupportedConeT<f64>> = e
            .cones
            .iter()
            .map(|c| match *c {
                Cone::Zero(k) => SupportedConeT::ZeroConeT(k),
                Cone::Nonnegative(k) => SupportedConeT::NonnegativeConeT(k),
            })
            .collect();
        let mut s =
            DefaultSolver::new(&mat(&e.p), &e.q, &mat(&e.a), &e.b, &cones, settings).unwrap();
        s.solve();
        assert_eq!(s.solution.status, SolverStatus::Solved);
        s.solution.x.clone()
    }

    #[test]
    fn exported_problems_resolve_to_the_same_solution() {
        for resolution in [Resolution::Strict, Resolution::Weighted] {
            // Without the time limit (and so the budget): this checks the data, not the speed,
            // and test threads sharing two cores can stretch a solve past its 250 µs.
            let mut settings = QpSettings {
                resolution,
                level_solver: LevelSolverKind::Clarabel,
                ..QpSettings::default()
            };
            settings.solver.time_limit = f64::INFINITY;
            let mut c = QpController::new(problem(5.0, 2.0), settings).unwrap();
            let inp = input();
            c.solve(&inp);
            let solved = c.solved_last_cycle();
            assert!(solved.contains(&ClarabelProblem::Hard), "{solved:?}");
            assert!(solved.len() >= 2, "{solved:?}");
            for p in solved {
                let e = c.export(p);
                assert_eq!(e.status, SolverStatus::Solved);
                assert_eq!(e.cones.iter().map(|c| c.dim()).sum::<usize>(), e.m());
                assert_eq!(e.p.ncols, e.n());
                assert!(
                    (e.objective_at(&e.x) - e.objective).abs() < 1e-9 * (1.0 + e.objective.abs())
                );
                assert!(e.violation_at(&e.x) < 1e-6, "{p:?}");
                let x = resolve(&e, c.clarabel_settings());
                let dx = x
                    .iter()
                    .zip(&e.x)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(dx < 1e-12, "{p:?}: {dx}");
                let (l, u) = e.osqp_bounds();
                assert!(l.iter().zip(&u).all(|(l, u)| l <= u));
            }
            let s = c.torque_scaling();
            let tau = c.torque();
            assert_eq!(s.centre.len(), 3);
            assert!(tau.iter().zip(&s.centre).all(|(t, c)| (t - c).abs() <= 5.0));
        }
    }

    #[test]
    fn fast_paths_solve_nothing_in_free_motion() {
        let mut c = QpController::new(problem(50.0, 50.0), QpSettings::default()).unwrap();
        let mut inp = input();
        inp.q[0] = 0.0;
        inp.qdot[0] = 0.0;
        c.solve(&inp);
        assert!(c.solved_last_cycle().is_empty());
    }
}
