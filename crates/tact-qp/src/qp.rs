//! One Clarabel solver with a fixed sparsity pattern, built once and updated every cycle.
//!
//! Each cycle the controller writes the QP data into dense scratch matrices (`p`: upper triangle
//! used, `a`) and vectors (`q`, `b`); [`DenseQp::upload`] gathers the entries of the fixed pattern
//! into preallocated value vectors and hands them to Clarabel's `update_P/q/A/b`, which copy them
//! into the solver's own buffers (presolve, equilibration and zero dropping are off, so the
//! updates are accepted and the pattern never changes). Pattern entries that are zero in a cycle
//! stay stored as explicit zeros.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::DMatrix;

use crate::active::{ActiveSet, QpData};
use crate::deadline::DeadlineClock;
use crate::kkt::ExactKkt;
use crate::settings::SolverSettings;

/// Error while building a solver.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BuildError {
    /// n = 0 or task dimension = 0.
    BadDimension,
    /// A setting is out of range (the message names it).
    BadSetting(&'static str),
    /// A field of the [`crate::QpProblem`] is out of range or of the wrong length (the message
    /// names it).
    BadProblem(&'static str),
    /// Clarabel refused the problem or its settings (message from Clarabel).
    Solver(String),
    /// Clarabel would not accept data updates for this problem.
    UpdatesNotAllowed,
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BuildError::BadDimension => {
                write!(f, "number of joints and task dimension must be > 0")
            }
            BuildError::BadSetting(s) => write!(f, "setting out of range: {s}"),
            BuildError::BadProblem(s) => write!(f, "problem field out of range: {s}"),
            BuildError::Solver(s) => write!(f, "Clarabel: {s}"),
            BuildError::UpdatesNotAllowed => write!(f, "Clarabel does not allow data updates"),
        }
    }
}

impl std::error::Error for BuildError {}

/// Clarabel settings used by every solver of the crate.
pub(crate) fn clarabel_settings(s: &SolverSettings) -> DefaultSettings<f64> {
    DefaultSettings {
        max_iter: s.max_iter,
        time_limit: s.time_limit,
        verbose: false,
        tol_gap_abs: s.tol_gap_abs,
        tol_gap_rel: s.tol_gap_rel,
        tol_feas: s.tol_feas,
        tol_ktratio: s.tol_ktratio,
        static_regularization_constant: s.static_regularization,
        iterative_refinement_enable: s.iterative_refinement,
        presolve_enable: false,
        equilibrate_enable: false,
        input_sparse_dropzeros: false,
        direct_solve_method: "qdldl".to_string(),
        max_threads: 1,
        ..DefaultSettings::default()
    }
}

/// Result of one Clarabel solve.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SolveInfo {
    pub status: SolverStatus,
    pub iterations: u32,
    pub solve_time: f64,
    /// Clarabel solves it took: 2 when it was repeated with iterative refinement.
    pub solves: u32,
}

pub(crate) struct DenseQp {
    pub nv: usize,
    pub m: usize,
    /// Dense scratch of P (nv×nv); only the upper triangle inside the pattern is read.
    pub p: DMatrix<f64>,
    pub q: Vec<f64>,
    /// Dense scratch of A (m×nv); only entries inside the pattern are read.
    pub a: DMatrix<f64>,
    pub b: Vec<f64>,
    p_pos: Vec<(usize, usize)>,
    a_pos: Vec<(usize, usize)>,
    p_nz: Vec<f64>,
    a_nz: Vec<f64>,
    pub solver: DefaultSolver<f64>,
    /// The same problem with iterative refinement on, when `solver` has it off: a solve that
    /// ends in anything but `Solved` (or a deadline or time limit) is repeated here once.
    refined: Option<DefaultSolver<f64>>,
    /// The exact active-set fast path and its guess.
    aset: ActiveSet,
    /// The exact KKT solve on the active-set path's working set (for a singular P).
    exact: ExactKkt,
    /// The last solution (Clarabel's or the active-set path's).
    x_out: Vec<f64>,
    /// The cycle's deadline, read by Clarabel's termination callback.
    clock: DeadlineClock,
    /// The last solution came from `refined`.
    last_refined: bool,
}

fn solve_once(solver: &mut DefaultSolver<f64>) -> SolveInfo {
    if let Some(t) = solver.timers.as_mut() {
        t.reset_timer("post-process");
    }
    solver.solve();
    let s = &solver.solution;
    SolveInfo {
        status: s.status,
        iterations: s.iterations,
        solve_time: s.solve_time,
        solves: 1,
    }
}

fn csc_from_mask(
    m: usize,
    n: usize,
    mask: &dyn Fn(usize, usize) -> bool,
) -> (CscMatrix<f64>, Vec<(usize, usize)>) {
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut pos = Vec::new();
    colptr.push(0);
    for j in 0..n {
        for i in 0..m {
            if mask(i, j) {
                rowval.push(i);
                pos.push((i, j));
            }
        }
        colptr.push(rowval.len());
    }
    // Placeholder values: ones on the P diagonal, small elsewhere. They are never solved with
    // (every cycle overwrites them) but keep the first KKT factorisation regular.
    let nz = pos
        .iter()
        .map(|&(i, j)| if i == j { 1.0 } else { 1e-3 })
        .collect();
    (CscMatrix::new(m, n, colptr, rowval, nz), pos)
}

impl DenseQp {
    /// `p_mask(i, j)` (asked for i ≤ j only) and `a_mask(i, j)` give the fixed pattern.
    pub fn new(
        nv: usize,
        m: usize,
        p_mask: &dyn Fn(usize, usize) -> bool,
        a_mask: &dyn Fn(usize, usize) -> bool,
        cones: &[SupportedConeT<f64>],
        settings: DefaultSettings<f64>,
        clock: &DeadlineClock,
    ) -> Result<Self, BuildError> {
        let (p_csc, p_pos) = csc_from_mask(nv, nv, &|i, j| i <= j && p_mask(i, j));
        let (a_csc, a_pos) = csc_from_mask(m, nv, a_mask);
        let q = vec![0.0; nv];
        let b = vec![1.0; m];
        let refined = if settings.iterative_refinement_enable {
            None
        } else {
            let s = DefaultSettings {
                iterative_refinement_enable: true,
                ..settings.clone()
            };
            Some(Self::ready(&p_csc, &q, &a_csc, &b, cones, s, clock)?)
        };
        let solver = Self::ready(&p_csc, &q, &a_csc, &b, cones, settings, clock)?;
        Ok(Self {
            nv,
            m,
            p: DMatrix::zeros(nv, nv),
            q,
            a: DMatrix::zeros(m, nv),
            b,
            p_nz: vec![0.0; p_pos.len()],
            a_nz: vec![0.0; a_pos.len()],
            p_pos,
            a_pos,
            solver,
            refined,
            aset: ActiveSet::new(nv, m),
            exact: ExactKkt::new(nv, m),
            x_out: vec![0.0; nv],
            clock: clock.clone(),
            last_refined: false,
        })
    }

    /// A solver for the pattern, ready for data updates in the control loop.
    fn ready(
        p_csc: &CscMatrix<f64>,
        q: &[f64],
        a_csc: &CscMatrix<f64>,
        b: &[f64],
        cones: &[SupportedConeT<f64>],
        settings: DefaultSettings<f64>,
        clock: &DeadlineClock,
    ) -> Result<DefaultSolver<f64>, BuildError> {
        let mut solver = DefaultSolver::new(p_csc, q, a_csc, b, cones, settings)
            .map_err(|e| BuildError::Solver(e.to_string()))?;
        // Clarabel 0.11 reports `solve_time`, and checks `time_limit` against it, as the sum of
        // all its root timers: the one-time "setup" timer of the constructor and the
        // "post-process" timer, which `solve` never resets, so it accumulates over every solve a
        // reused solver ever ran (after enough cycles every solve would end in `MaxTime`). Reset
        // "setup" here and "post-process" before each solve (no allocation: the keys exist).
        // One solve of the placeholder problem, so that Clarabel's timer maps exist: its first
        // solve allocates one map more than every later one (its "solve" timer's entries), and a
        // control cycle should see the steady count (measured: 1 block of 404 bytes per solve).
        solver.solve();
        if let Some(t) = solver.timers.as_mut() {
            t.reset_timer("setup");
            t.reset_timer("post-process");
        }
        if !solver.is_data_update_allowed() {
            return Err(BuildError::UpdatesNotAllowed);
        }
        // Boxed once here; each cycle only moves the deadline it reads.
        solver.set_termination_callback(clock.callback());
        Ok(solver)
    }

    /// Number of stored entries of P (upper triangle) and A.
    pub fn nnz(&self) -> (usize, usize) {
        (self.p_pos.len(), self.a_pos.len())
    }

    /// Copies the scratch data into the solver (no allocation).
    pub fn upload(&mut self) -> bool {
        for (k, &(i, j)) in self.p_pos.iter().enumerate() {
            self.p_nz[k] = self.p[(i, j)];
        }
        for (k, &(i, j)) in self.a_pos.iter().enumerate() {
            self.a_nz[k] = self.a[(i, j)];
        }
        self.solver.update_P(&self.p_nz).is_ok()
            && self.solver.update_q(&self.q).is_ok()
            && self.solver.update_A(&self.a_nz).is_ok()
            && self.solver.update_b(&self.b).is_ok()
    }

    pub fn solve(&mut self) -> SolveInfo {
        let mut info = solve_once(&mut self.solver);
        let retry = !matches!(
            info.status,
            SolverStatus::Solved | SolverStatus::MaxTime | SolverStatus::CallbackTerminated
        );
        let mut from_refined = false;
        if let (true, Some(refined)) = (retry, self.refined.as_mut()) {
            let uploaded = refined.update_P(&self.p_nz).is_ok()
                && refined.update_q(&self.q).is_ok()
                && refined.update_A(&self.a_nz).is_ok()
                && refined.update_b(&self.b).is_ok();
            if uploaded {
                let again = solve_once(refined);
                info = SolveInfo {
                    status: again.status,
                    iterations: info.iterations + again.iterations,
                    solve_time: info.solve_time + again.solve_time,
                    solves: 2,
                };
                from_refined = true;
            }
        }
        let solver = match (&self.refined, from_refined) {
            (Some(r), true) => r,
            _ => &self.solver,
        };
        self.x_out.copy_from_slice(&solver.solution.x);
        self.last_refined = from_refined;
        info
    }

    /// The last solution (of Clarabel, or of [`DenseQp::solve_active_set`]).
    pub fn x(&self) -> &[f64] {
        &self.x_out
    }

    /// The exact active-set fast path on the scratch data (see `crate::active`); `n_eq` leading
    /// rows are equalities (the problem's zero cone). On success the optimum is in [`DenseQp::x`].
    pub fn solve_active_set(&mut self, n_eq: usize, max_steps: usize) -> bool {
        let data = QpData::new(&self.p, &self.q, &self.a, &self.b, n_eq);
        let ok = self.aset.solve(data, max_steps);
        if ok {
            self.x_out.copy_from_slice(&self.aset.x);
        }
        ok
    }

    /// The QP's optimum on the working set of the active-set path's last success or record (see
    /// `crate::kkt`), for a P that may be singular, regularised by `prox` (see
    /// `ExactKkt::solve`). On success the optimum is in [`DenseQp::x`].
    pub fn solve_exact_on_guess(&mut self, n_eq: usize, prox: Option<(f64, &[f64])>) -> bool {
        let data = QpData::new(&self.p, &self.q, &self.a, &self.b, n_eq);
        let ok = self.exact.solve(data, self.aset.guess(), prox);
        if ok {
            self.x_out.copy_from_slice(&self.exact.x);
        }
        ok
    }

    /// The guess at x = 0 of a minimal-violation QP whose variables from `first` on are slacks
    /// with sign rows −s_j ≤ 0 (one negative entry, b = 0): for each slack, the row that would
    /// need it largest there (a row a·x − c s_j ≤ b, c > 0, with −b/c > 0 largest), else its sign
    /// row. A function of the QP's data alone.
    pub fn guess_at_origin(&mut self, first: usize) {
        let (a, b, nv, m) = (&self.a, &self.b, self.nv, self.m);
        self.aset.clear_guess();
        for j in first..nv {
            let (mut pick, mut need) = (usize::MAX, 0.0);
            for i in 0..m {
                if !(a[(i, j)] < 0.0) {
                    continue;
                }
                let sign_row = (0..nv).all(|t| t == j || a[(i, t)] == 0.0);
                if sign_row && b[i] == 0.0 {
                    if pick == usize::MAX {
                        pick = i;
                    }
                    continue;
                }
                let v = b[i] / a[(i, j)];
                if v > need {
                    need = v;
                    pick = i;
                }
            }
            if pick != usize::MAX {
                self.aset.add_to_guess(pick);
            }
        }
    }

    /// Forgets the active-set path's guess (see [`crate::QpController::reset`]).
    pub fn clear_guess(&mut self) {
        self.aset.clear_guess();
    }

    /// Records the rows active at the last Clarabel solution as the next guess.
    pub fn record_active(&mut self, n_eq: usize) {
        self.aset.record(&self.a, &self.b, n_eq, &self.x_out);
    }

    /// Replaces the Clarabel settings (allocates; not for the cycle).
    pub fn set_settings(&mut self, s: DefaultSettings<f64>) -> bool {
        let refined = match self.refined.as_mut() {
            Some(r) => r
                .update_settings(DefaultSettings {
                    iterative_refinement_enable: true,
                    ..s.clone()
                })
                .is_ok(),
            None => true,
        };
        self.solver.update_settings(s).is_ok() && refined
    }

    /// The solver whose solution is the last one (the twin with refinement when it re-solved).
    pub fn last_solver(&self) -> &DefaultSolver<f64> {
        match (&self.refined, self.last_refined) {
            (Some(r), true) => r,
            _ => &self.solver,
        }
    }

    /// Whether the cycle's deadline has passed.
    pub fn deadline_passed(&self) -> bool {
        self.clock.passed()
    }

    /// Whether the last solve was stopped by the deadline (not by fault injection).
    pub fn stopped_by_deadline(&self) -> bool {
        self.last_solver().solution.status == SolverStatus::CallbackTerminated
            && !self.clock.failing()
    }
}
