//! The prioritised QP controller (control mode (b)); the formulation is in the crate docs.
//!
//! The controller is a [`Model`] (what a cycle reads and never writes: the problem's constants,
//! the settings, what the layout fixed) and a [`Workspace`] (every buffer a cycle writes, all
//! allocated at construction), as Pinocchio's `Model` and `Data` or MuJoCo's `mjModel` and
//! `mjData`. Each step of a cycle is a function of the two, one module per algorithm:
//!
//! 1. [`prepare`] checks the input and factors M; [`scaling`] intersects the torque and rate
//!    boxes and maps torques to the scaled variable u ∈ [−1, 1]; [`limits`] turns the joint limits
//!    and the barrier into the level-1 rows over u; [`objectives`] writes levels 2-4 as
//!    least-squares residuals over q̈ and over u.
//! 2. [`cascade`] resolves the levels in one loop, the same for both resolutions: each level is
//!    a description (objective, rows, kept rows, margins from its depth); a level is answered by
//!    one of its checkpoints or its QP is solved by the primary solver (the active-set method or
//!    Clarabel), and its optimum is kept. The closed forms without inequalities come first
//!    ([`hierarchy`] for the strict null-space hierarchy, the weighted one in the cascade).
//! 3. [`layout`] fixed at construction the row order in which the cascade writes a level's QP.
//! 4. [`fallback`] gives the safe torque when anything fails.

use std::time::{Duration, Instant};

use nalgebra::DVector;

use crate::deadline::DeadlineClock;
use crate::export::ClarabelProblem;
use crate::input::CycleInput;
use crate::problem::QpProblem;
use crate::qp::{BuildError, DenseQp, clarabel_settings};
use crate::settings::{
    Checkpoint, FaultInjection, Level, LevelSolverKind, QpSettings, Resolution, SafetyAxes,
};
use crate::telemetry::{DeadlineEvent, FallbackKind, LevelTelemetry, Outcome, Telemetry};

mod cascade;
mod fallback;
mod hierarchy;
mod layout;
mod limits;
mod objectives;
mod prepare;
mod scaling;

use hierarchy::NullSpaceChain;
use layout::Solvers;
use limits::HardRows;
use objectives::{Objectives, OneSidedRow, TaskDamping};
use prepare::Dynamics;
use scaling::Scaling;

/// Number of safety rows: x_O is a point, so its acceleration has 3 linear components.
const SAFETY_ROWS: usize = 3;

/// What a cycle reads and never writes.
struct Model {
    problem: QpProblem,
    settings: QpSettings,
    faults: FaultInjection,
    /// Kept safety rows (zero cone) of levels 3 and 4: 3, or 0 with a one-sided safety level
    /// (whose row is kept as an inequality instead). Fixed by the layout.
    kept_safety_rows: usize,
}

impl Model {
    /// The primary solver of every level: the settings' (Clarabel under fault injection, whose
    /// faults sit in Clarabel and would be skipped).
    fn primary(&self) -> LevelSolverKind {
        if self.faults.any() {
            LevelSolverKind::Clarabel
        } else {
            self.settings.level_solver
        }
    }

    /// Whether checkpoint `c` may be taken: it is on and the primary solver is the active-set
    /// method.
    fn checkpoint_on(&self, c: Checkpoint) -> bool {
        self.primary() == LevelSolverKind::ActiveSet && self.settings.checkpoints.contains(c)
    }

    /// The safety level is one-sided: level 2 and the weighted QP carry its slack (fixed at
    /// construction, like the layout).
    fn one_sided_safety(&self) -> bool {
        self.settings.safety_axes == SafetyAxes::OneSided
    }
}

/// Everything a cycle writes, allocated at construction.
struct Workspace {
    /// What the preparation derives from the input.
    prep: Prepared,
    /// The level QPs' dense data and their Clarabel solvers.
    solvers: Solvers,
    /// The cascade's vectors.
    scratch: Scratch,
    /// The cascade's own buffers.
    cascade: cascade::Buffers,
    /// The last cycle's telemetry and the cumulative counters.
    telemetry: Telemetry,
}

/// Everything derived from one cycle's input, grouped by the step that computes it.
struct Prepared {
    /// Number of joints.
    n: usize,
    /// Task dimension.
    task_dim: usize,
    dynamics: Dynamics,
    scaling: Scaling,
    hard: HardRows,
    objectives: Objectives,
    one_sided: OneSidedRow,
    chain: NullSpaceChain,
    damping: TaskDamping,
    /// Copies of τ_prev and h (candidate points of level 1).
    tau_prev: Vec<f64>,
    bias: Vec<f64>,
}

impl Prepared {
    fn new(n: usize, task_dim: usize, points: usize) -> Self {
        Self {
            n,
            task_dim,
            dynamics: Dynamics::new(n),
            scaling: Scaling::new(n),
            hard: HardRows::new(n, points),
            objectives: Objectives::new(n, task_dim),
            one_sided: OneSidedRow::new(n),
            chain: NullSpaceChain::new(n, task_dim),
            damping: TaskDamping::new(n),
            tau_prev: vec![0.0; n],
            bias: vec![0.0; n],
        }
    }
}

/// Per-cycle vectors shared by the resolution steps.
struct Scratch {
    /// A joint acceleration q̈: the closed form, or a level's optimum mapped to q̈.
    qdd: Vec<f64>,
    /// Work space of max(n, task dimension, 3) entries (residuals, intermediate products).
    work_rows: Vec<f64>,
    /// Work space of n entries (null-space coordinates, intermediate products).
    work_joints: Vec<f64>,
    /// The torque of the step in progress [N·m].
    tau: Vec<f64>,
    /// The torque of this cycle's closed form [N·m] (the first candidate of every level).
    tau_closed_form: Vec<f64>,
    /// A scaled torque u (candidate or level-1 solution).
    u: Vec<f64>,
    /// The level-1 point of this cycle.
    u_hard: Vec<f64>,
    /// The optimum of the last level solved, whose residuals the levels below keep.
    u_kept: Vec<f64>,
    /// Violation of the level-1 rows per slack (n joints, then the barrier rows).
    violation: Vec<f64>,
    /// The optimum of the last level finished this cycle (`best`), the answer when the budget
    /// runs out.
    u_best: Vec<f64>,
    best: Option<Level>,
}

impl Scratch {
    fn new(n: usize, task_dim: usize, points: usize) -> Self {
        let rows = n.max(task_dim).max(SAFETY_ROWS);
        Self {
            qdd: vec![0.0; n],
            work_rows: vec![0.0; rows],
            work_joints: vec![0.0; n],
            tau: vec![0.0; n],
            tau_closed_form: vec![0.0; n],
            u: vec![0.0; n],
            u_hard: vec![0.0; n],
            u_kept: vec![0.0; n],
            violation: vec![0.0; limits::slacks(n, points)],
            u_best: vec![0.0; n],
            best: None,
        }
    }
}

/// Control mode (b): prioritised QPs over the joint torques, solved with Clarabel.
///
/// Build once with [`QpController::new`] from the problem's constants ([`QpProblem`]: dimensions,
/// control period, limits, gains), which it keeps; then call [`QpController::solve`] every cycle
/// with a [`CycleInput`] made by [`CycleInput::new`] with the same dimensions. See the crate docs.
pub struct QpController {
    model: Model,
    ws: Workspace,
    torque: DVector<f64>,
    /// The cycle's deadline, shared with every solver.
    clock: DeadlineClock,
}

impl QpController {
    /// Builds the controller for `problem` (n joints and a task of dimension m = 3 or 6, any
    /// value ≥ 1 works; the problem is checked against its documented ranges and kept), with
    /// every Clarabel solver and every buffer allocated here, once.
    pub fn new(problem: QpProblem, settings: QpSettings) -> Result<Self, BuildError> {
        problem.validate()?;
        settings.validate()?;
        let (n, task_dim) = (problem.n(), problem.task_dim());
        let clock = DeadlineClock::new();
        let points = problem.barrier_points();
        let solvers = layout::build(n, task_dim, points, &settings, &clock)?;
        let one_sided = settings.safety_axes == SafetyAxes::OneSided;
        Ok(Self {
            model: Model {
                problem,
                faults: FaultInjection::default(),
                kept_safety_rows: if one_sided { 0 } else { SAFETY_ROWS },
                settings,
            },
            ws: Workspace {
                prep: Prepared::new(n, task_dim, points),
                solvers,
                scratch: Scratch::new(n, task_dim, points),
                cascade: cascade::Buffers::new(n),
                telemetry: Telemetry::default(),
            },
            torque: DVector::zeros(n),
            clock,
        })
    }

    /// Number of joints.
    pub fn n(&self) -> usize {
        self.ws.prep.n
    }

    /// Task dimension.
    pub fn task_dim(&self) -> usize {
        self.ws.prep.task_dim
    }

    /// The problem (fixed at construction).
    pub fn problem(&self) -> &QpProblem {
        &self.model.problem
    }

    /// The settings.
    pub fn settings(&self) -> &QpSettings {
        &self.model.settings
    }

    /// Switches between strict and weighted resolution (both are built; no allocation).
    pub fn set_resolution(&mut self, r: Resolution) {
        self.model.settings.resolution = r;
    }

    /// Sets the lowest level solved (see [`QpSettings::lowest_level`]).
    pub fn set_lowest_level(&mut self, l: Level) {
        self.model.settings.lowest_level = l;
    }

    /// Forgets what the last cycles leave for the next one (the active-set paths' working sets,
    /// the SVDs' starting V), so that the cycles after are a fresh controller's, bit for bit: to
    /// repeat a run. Allocation-free; the telemetry's counters are kept.
    pub fn reset(&mut self) {
        for qp in self.ws.solvers.all_mut() {
            qp.clear_guess();
        }
        self.ws.prep.chain.forget_warm_start();
    }

    /// Sets the primary solver of every level (both are built; no allocation).
    pub fn set_level_solver(&mut self, kind: LevelSolverKind) {
        self.model.settings.level_solver = kind;
    }

    /// Sets the checkpoints the active-set cascade may take.
    pub fn set_checkpoints(&mut self, c: crate::Checkpoints) {
        self.model.settings.checkpoints = c;
    }

    /// Sets the weights of the weighted resolution (validated like at construction).
    pub fn set_weights(&mut self, w: crate::Weights) -> Result<(), BuildError> {
        let mut s = self.model.settings.clone();
        s.weights = w;
        s.validate()?;
        self.model.settings = s;
        Ok(())
    }

    /// Injects faults for tests (allocates; not meant for the control loop).
    pub fn set_fault_injection(&mut self, f: FaultInjection) {
        self.model.faults = f;
        let mut cs = clarabel_settings(&self.model.settings.solver);
        if f.force_timeout {
            cs.time_limit = 0.0;
        }
        for qp in self.ws.solvers.all_mut() {
            // Only mutable settings change, so this cannot be refused.
            let _ = qp.set_settings(cs.clone());
        }
        self.clock.set_fail(f.force_solver_failure);
    }

    /// Telemetry of the last cycle and cumulative counters.
    pub fn telemetry(&self) -> &Telemetry {
        &self.ws.telemetry
    }

    /// The torque of the last cycle [N·m].
    pub fn torque(&self) -> &DVector<f64> {
        &self.torque
    }

    /// The minimal violations of the last cycle in the rows' normalised units (a row divided by
    /// the 2-norm of its coefficients over the scaled torques): s* per level-1 slack (n joints,
    /// then x_O's barrier row, then the further barrier points' in their order;
    /// [`Telemetry::hard_violation`] is their largest) and s₂* of the one-sided
    /// safety row (0 when the row is off or met; [`Telemetry::safety_violation`] is it in m/s²).
    /// Level 1's optimum is Σ(½s*² + s*), the one-sided level 2's ½s₂*² + s₂*, which is how the
    /// tests compare them with Clarabel's. Meaningful after an [`Outcome::Optimal`] cycle.
    pub fn minimal_violations(&self) -> (&[f64], f64) {
        (
            &self.ws.prep.hard.min_violation,
            self.ws.prep.one_sided.min_violation,
        )
    }

    /// Sizes (variables, constraint rows, stored entries of P and A) of the five Clarabel
    /// problems: level 1, 2, 3, 4, weighted.
    pub fn problem_sizes(&self) -> [(usize, usize, usize, usize); 5] {
        self.ws.solvers.all().map(|q| {
            let (p, a) = q.nnz();
            (q.nv, q.m, p, a)
        })
    }

    /// Runs one control cycle and returns the joint torque [N·m] to apply. Never panics on any
    /// input and never returns a non-finite torque; see [`Telemetry`] for what happened. The
    /// cycle's budget ([`QpSettings::budget`]) counts from this call.
    pub fn solve(&mut self, input: &CycleInput) -> &DVector<f64> {
        self.solve_from(input, Instant::now())
    }

    /// [`QpController::solve`] with the cycle's budget counted from `start` (the start of the
    /// caller's control cycle, which did its own work before).
    pub fn solve_from(&mut self, input: &CycleInput, start: Instant) -> &DVector<f64> {
        let budget = self
            .model
            .settings
            .budget
            .filter(|_| self.model.settings.solver.time_limit.is_finite())
            .map(|f| Duration::from_secs_f64(f * self.model.problem.dt));
        self.clock.arm(start, budget);
        let tel = &mut self.ws.telemetry;
        tel.deadline = None;
        tel.cycles += 1;
        tel.resolution = Some(self.model.settings.resolution);
        tel.levels = [LevelTelemetry::default(); 4];
        tel.weighted = LevelTelemetry::default();
        tel.hard_violation = 0.0;
        tel.safety_violation = 0.0;
        tel.unconstrained = false;
        tel.rate_limit_relaxed = false;
        tel.solver_calls = 0;
        tel.solver_time = 0.0;
        self.ws.scratch.best = None;
        let (model, ws) = (&self.model, &mut self.ws);
        let result = prepare::run(model, ws, input).and_then(|()| cascade::run(model, ws));
        let one_sided = &self.ws.prep.one_sided;
        if one_sided.on {
            // Reported in m/s²: the row is stored divided by its norm.
            self.ws.telemetry.safety_violation = one_sided.min_violation * one_sided.norm;
        }
        let result = match result {
            Err(FallbackKind::Deadline) => self.at_deadline(),
            r => r.and_then(|()| self.finish()),
        };
        match result {
            Ok(()) => {
                self.ws.telemetry.outcome = match self.ws.telemetry.deadline {
                    Some(event) => Outcome::Deadline(event),
                    None => Outcome::Optimal,
                }
            }
            Err(kind) => {
                self.ws.telemetry.outcome = Outcome::Fallback(kind);
                self.ws.telemetry.fallbacks.bump(kind);
                let n = self.ws.prep.n;
                fallback::safe_torque(&self.model.problem, input, n, &mut self.torque);
            }
        }
        self.clock.arm(start, None);
        self.ws.telemetry.cycle_time = start.elapsed().as_secs_f64();
        &self.torque
    }

    /// The budget ran out (`telemetry.deadline` says where): the optimum of the last level
    /// finished, if level 1 finished, else the fallback (`Err`).
    fn at_deadline(&mut self) -> Result<(), FallbackKind> {
        let cause = self
            .ws
            .telemetry
            .deadline
            .map(|e| e.cause)
            .unwrap_or(crate::DeadlineCause::BeforeSolve(ClarabelProblem::Hard));
        self.ws.telemetry.deadline_events.bump(cause);
        let answer = self.ws.scratch.best;
        let event = DeadlineEvent { cause, answer };
        self.ws.telemetry.deadline = Some(event);
        if answer.is_none() {
            return Err(FallbackKind::Deadline);
        }
        let scratch = &mut self.ws.scratch;
        self.ws
            .prep
            .scaling
            .tau_of_u(&scratch.u_best, &mut scratch.tau);
        self.finish()
    }

    /// Clamps the solution (in `scratch.tau`) onto the exact box and checks it: the levels work
    /// in a box shrunk by margins and Clarabel meets it only to its tolerance.
    fn finish(&mut self) -> Result<(), FallbackKind> {
        let scaling = &self.ws.prep.scaling;
        if self.model.faults.force_nan_output {
            self.ws.scratch.tau[0] = f64::NAN;
        }
        for i in 0..self.ws.prep.n {
            let t = self.ws.scratch.tau[i];
            if !t.is_finite() {
                return Err(FallbackKind::NonFiniteOutput);
            }
            self.torque[i] = scaling.clamp_tau(i, t);
        }
        Ok(())
    }

    /// Read-only view for `crate::export`: the five Clarabel problems (levels 1-4, weighted) and
    /// the torque scaling τ = c + w ∘ u of the last cycle.
    pub(crate) fn export_view(&self) -> ([&DenseQp; 5], &[f64], &[f64]) {
        let (centre, half_width) = self.ws.prep.scaling.torque_map();
        (self.ws.solvers.all(), centre, half_width)
    }
}
