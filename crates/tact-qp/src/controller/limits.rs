//! Level 1's soft rows over u: the joint limits on the next step and the distance barrier.
//!
//! Joint limits on the next step (q̇⁺ = q̇ + q̈ dt, q⁺ = q + q̇⁺ dt), narrowed by the dampers of
//! [`JointLimitForm::Damper`], give each joint an interval of q̈; the barrier
//! h = d − d_min gives ḧ + k1 ḣ + k0 h ≥ 0 with ḧ ≈ nᵀ(J_O q̈ + J̇_O q̇), at x_O and at each further
//! barrier point. Both are linear in u (q̈ = d0 + T u), so each becomes a row a·u ≤ b, divided by
//! ‖a‖ so that a violation is measured in the same units for every row and Clarabel's tolerances
//! mean the same on each. Rows the box already satisfies are dropped (left as the vacuous
//! 0·u ≤ 1, since the pattern is fixed).
//!
//! The 2n + 1 + k rows (k further barrier points) are: upper joint rows 0..n, lower joint rows
//! n..2n, x_O's barrier row 2n, the further points' rows 2n + 1 .. 2n + 1 + k. Each joint has one
//! slack for both its rows (they cannot both be violated), each barrier row one of its own: n + 1
//! + k slacks.

use nalgebra::DMatrix;

use super::SAFETY_ROWS;
use super::scaling::Scaling;
use crate::dense::{cholesky, cholesky_solve};
use crate::input::CycleInput;
use crate::problem::QpProblem;
use crate::settings::JointLimitForm;

/// Level 1's rows, normalised, and their minimal violation.
pub(super) struct HardRows {
    /// Next-step joint-limit bounds on q̈ [rad/s²].
    qdd_lo: Vec<f64>,
    qdd_hi: Vec<f64>,
    /// The rows over u in "≤" form, unit norm: `coeffs` · u ≤ `bounds` (2n + 1 + k rows).
    coeffs: DMatrix<f64>,
    bounds: Vec<f64>,
    /// Whether each row is in the problem (false: the box makes it redundant, or it is absent).
    enabled: Vec<bool>,
    /// The barrier row over q̈, nᵀ J_O (aᵀ q̈ ≥ β).
    barrier_qdd: Vec<f64>,
    /// Offset added to every bound: −Lσ (L = number of levels below level 1), so that the
    /// relaxations s* + (k − 1)σ of the lower levels end at s* on the exact rows.
    pub(super) bound_offset: f64,
    /// κ/σ of [`crate::Tolerances::violation_margin`]: a kept violation s* is relaxed by
    /// s*·κ·(k − 1) at level k (so by s*·κ/σ·extra for a row relaxed by `extra`).
    pub(super) margin_ratio: f64,
    /// The minimal violation s* kept for the levels below, per slack (n joints, then the barrier
    /// rows).
    pub(super) min_violation: Vec<f64>,
    /// The projection's scratch: the rows a point violates, their Gram matrix and the
    /// violations (one row each).
    violated_rows: DMatrix<f64>,
    violated_gram: DMatrix<f64>,
    violated_residual: Vec<f64>,
}

/// Number of level-1 rows for `n` joints and `points` further barrier points: 2n + 1 + k.
pub(super) fn rows(n: usize, points: usize) -> usize {
    2 * n + 1 + points
}

/// Number of level-1 slacks: one per joint, one per barrier row (n + 1 + k).
pub(super) fn slacks(n: usize, points: usize) -> usize {
    n + 1 + points
}

/// One barrier row's data, borrowed from the input (x_O's from the safety level and the barrier,
/// a further point's from its [`crate::BarrierPoint`]).
struct BarrierRow<'a> {
    enabled: bool,
    distance: f64,
    min_distance: f64,
    normal: &'a [f64],
    jacobian: &'a DMatrix<f64>,
    jdot_qdot: &'a [f64],
    obstacle_velocity: &'a [f64],
}

/// How the level-1 rows enter a QP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum RowForm {
    /// Level 1: a·u − `scale`·s'_k ≤ b with the row's slack s_k = `scale`·s'_k (variable n + k).
    WithSlack { scale: f64 },
    /// A level below: a·u ≤ b + s*(1 + `extra`·κ/σ) + `extra`.
    Relaxed { extra: f64 },
}

/// The bound a point is tested against on the level-1 rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Level1Rows {
    /// Their own (tightened) bounds: s = 0.
    Unrelaxed,
    /// Relaxed by this cycle's minimal violation s*.
    WithMinViolation,
}

impl HardRows {
    /// The rows of `n` joints and 1 + `points` barrier rows.
    pub(super) fn new(n: usize, points: usize) -> Self {
        let v = |k| vec![0.0; k];
        let rows = rows(n, points);
        Self {
            qdd_lo: v(n),
            qdd_hi: v(n),
            coeffs: DMatrix::zeros(rows, n),
            bounds: v(rows),
            enabled: vec![false; rows],
            barrier_qdd: v(n),
            bound_offset: 0.0,
            margin_ratio: 0.0,
            min_violation: v(slacks(n, points)),
            violated_rows: DMatrix::zeros(rows, n),
            violated_gram: DMatrix::zeros(rows, rows),
            violated_residual: v(rows),
        }
    }

    /// Number of further barrier points k.
    pub(super) fn points(&self) -> usize {
        self.count() - 2 * self.qdd_lo.len() - 1
    }

    /// Whether any row can bind this cycle (else level 1 is inactive).
    pub(super) fn any_enabled(&self) -> bool {
        self.enabled.iter().any(|&b| b)
    }

    /// Number of rows, 2n + 1 + k.
    fn count(&self) -> usize {
        self.enabled.len()
    }

    /// The slack of a row: its joint, or n + i for barrier row i (x_O's is 0).
    fn slack_of(&self, row: usize) -> usize {
        let n = self.qdd_lo.len();
        if row < 2 * n { row % n } else { row - n }
    }

    /// Next-step bounds on q̈ from the position and speed limits (and the dampers).
    pub(super) fn set_acceleration_bounds(
        &mut self,
        problem: &QpProblem,
        input: &CycleInput,
        form: JointLimitForm,
        mass_inv: &DMatrix<f64>,
    ) {
        let p = problem;
        let dt = p.dt;
        let (damper, speed_damper) = match form {
            JointLimitForm::NextStep => (None, None),
            JointLimitForm::Damper { gain, speed_gain } => (Some(gain), Some(speed_gain)),
        };
        for i in 0..self.qdd_lo.len() {
            let (q, qd, vmax) = (input.q[i], input.qdot[i], p.qdot_max[i]);
            let mut lo = f64::NEG_INFINITY;
            let mut hi = f64::INFINITY;
            if vmax.is_finite() {
                lo = lo.max((-vmax - qd) / dt);
                hi = hi.min((vmax - qd) / dt);
                let speed_gain = match speed_damper {
                    Some(Some(k)) => k,
                    // √(j / (2 q̇_max)), j = Δτ_max (M⁻¹)_ii / dt = τ̇_max (M⁻¹)_ii.
                    Some(None) if vmax > 0.0 => {
                        (p.tau_rate_max[i] * mass_inv[(i, i)] / (2.0 * vmax)).sqrt()
                    }
                    _ => f64::INFINITY,
                };
                if speed_gain.is_finite() {
                    // q̈ ≤ k_v (q̇_max − q̇): the speed limit is approached exponentially.
                    lo = lo.max(speed_gain * (-vmax - qd));
                    hi = hi.min(speed_gain * (vmax - qd));
                }
            }
            if p.q_min[i].is_finite() {
                lo = lo.max((p.q_min[i] - q - qd * dt) / (dt * dt));
                if let Some(k) = damper {
                    // q̇⁺ ≥ −k (q⁺ − q_min), q⁺ = q + q̇⁺ dt.
                    lo = lo.max((-k * (q + qd * dt - p.q_min[i]) - qd) / (dt * (1.0 + k * dt)));
                }
            }
            if p.q_max[i].is_finite() {
                hi = hi.min((p.q_max[i] - q - qd * dt) / (dt * dt));
                if let Some(k) = damper {
                    // q̇⁺ ≤ k (q_max − q⁺).
                    hi = hi.min((k * (p.q_max[i] - q - qd * dt) - qd) / (dt * (1.0 + k * dt)));
                }
            }
            self.qdd_lo[i] = lo;
            self.qdd_hi[i] = hi;
        }
    }

    /// The joint rows over u: row i of T u ≤ q̈_hi − d0 and −(row i of T) u ≤ −(q̈_lo − d0).
    pub(super) fn set_joint_rows(&mut self, scaling: &Scaling) {
        let n = self.qdd_lo.len();
        let qdd_per_u = &scaling.qdd_per_u;
        for i in 0..n {
            let norm = (0..n)
                .map(|j| qdd_per_u[(i, j)].powi(2))
                .sum::<f64>()
                .sqrt();
            let (min, max) = scaling.row_range(|j| qdd_per_u[(i, j)]);
            let up_bound = self.qdd_hi[i] - scaling.qdd_at_centre[i];
            let lo_bound = self.qdd_lo[i] - scaling.qdd_at_centre[i];
            let up_on = norm > 0.0 && up_bound.is_finite() && !(max <= up_bound);
            let lo_on = norm > 0.0 && lo_bound.is_finite() && !(min >= lo_bound);
            self.enabled[i] = up_on;
            self.enabled[n + i] = lo_on;
            for j in 0..n {
                self.coeffs[(i, j)] = if up_on { qdd_per_u[(i, j)] / norm } else { 0.0 };
                self.coeffs[(n + i, j)] = if lo_on {
                    -qdd_per_u[(i, j)] / norm
                } else {
                    0.0
                };
            }
            self.bounds[i] = if up_on { up_bound / norm } else { 1.0 };
            self.bounds[n + i] = if lo_on { -lo_bound / norm } else { 1.0 };
        }
    }

    /// The barrier rows: x_O's and each further point's, h = d − d_min, ḣ = nᵀ(J q̇ − v),
    /// ḧ ≈ nᵀ(J q̈ + J̇ q̇) ≥ −k1 ḣ − k0 h (the rate of the normal and the obstacle's acceleration
    /// are neglected). False when an enabled row has a zero normal.
    pub(super) fn set_barrier_rows(
        &mut self,
        problem: &QpProblem,
        input: &CycleInput,
        scaling: &Scaling,
    ) -> bool {
        let n = self.qdd_lo.len();
        let b = &input.barrier;
        let primary = BarrierRow {
            enabled: b.enabled,
            distance: b.distance,
            min_distance: problem.barrier.d_min,
            normal: b.normal.as_slice(),
            jacobian: &input.safety.jacobian,
            jdot_qdot: input.safety.jdot_qdot.as_slice(),
            obstacle_velocity: b.head_velocity.as_slice(),
        };
        if !self.set_barrier_row(2 * n, &primary, problem, input, scaling) {
            return false;
        }
        for (i, p) in b.points.iter().enumerate() {
            let row = BarrierRow {
                enabled: b.enabled && p.enabled,
                distance: p.distance,
                min_distance: p.min_distance,
                normal: p.normal.as_slice(),
                jacobian: &p.jacobian,
                jdot_qdot: p.jdot_qdot.as_slice(),
                obstacle_velocity: p.obstacle_velocity.as_slice(),
            };
            if !self.set_barrier_row(2 * n + 1 + i, &row, problem, input, scaling) {
                return false;
            }
        }
        true
    }

    /// One barrier row at `row` (see [`HardRows::set_barrier_rows`]).
    fn set_barrier_row(
        &mut self,
        row: usize,
        barrier: &BarrierRow,
        problem: &QpProblem,
        input: &CycleInput,
        scaling: &Scaling,
    ) -> bool {
        let n = self.qdd_lo.len();
        self.enabled[row] = false;
        self.bounds[row] = 1.0;
        for j in 0..n {
            self.coeffs[(row, j)] = 0.0;
        }
        let b = barrier;
        let gains = &problem.barrier;
        if !b.enabled {
            return true;
        }
        let normal_norm = (0..SAFETY_ROWS)
            .map(|k| b.normal[k].powi(2))
            .sum::<f64>()
            .sqrt();
        if !(normal_norm > 1e-9) {
            return false;
        }
        let normal = [
            b.normal[0] / normal_norm,
            b.normal[1] / normal_norm,
            b.normal[2] / normal_norm,
        ];
        let jacobian = b.jacobian;
        for j in 0..n {
            self.barrier_qdd[j] = (0..SAFETY_ROWS).map(|k| normal[k] * jacobian[(k, j)]).sum();
        }
        let mut hdot = 0.0;
        for k in 0..SAFETY_ROWS {
            let mut v = -b.obstacle_velocity[k];
            for j in 0..n {
                v += jacobian[(k, j)] * input.qdot[j];
            }
            hdot += normal[k] * v;
        }
        let n_jdot_qdot: f64 = (0..SAFETY_ROWS).map(|k| normal[k] * b.jdot_qdot[k]).sum();
        let beta = -(n_jdot_qdot + gains.k1 * hdot + gains.k0 * (b.distance - b.min_distance));
        // a·q̈ ≥ β  ⇔  −(a T) u ≤ −(β − a·d0).
        let qdd_per_u = &scaling.qdd_per_u;
        let a_d0: f64 = (0..n)
            .map(|j| self.barrier_qdd[j] * scaling.qdd_at_centre[j])
            .sum();
        let bound = beta - a_d0;
        let mut norm: f64 = 0.0;
        for j in 0..n {
            let v: f64 = (0..n)
                .map(|i| self.barrier_qdd[i] * qdd_per_u[(i, j)])
                .sum();
            self.coeffs[(row, j)] = v;
            norm += v * v;
        }
        let norm = norm.sqrt();
        let (min, _) = scaling.row_range(|j| self.coeffs[(row, j)]);
        if norm > 0.0 && !(min >= bound) {
            self.enabled[row] = true;
            for j in 0..n {
                self.coeffs[(row, j)] /= -norm;
            }
            self.bounds[row] = -bound / norm;
        } else {
            for j in 0..n {
                self.coeffs[(row, j)] = 0.0;
            }
        }
        true
    }

    /// Largest violation of the rows (at their shifted bounds) by u, per slack.
    pub(super) fn violation(&self, u: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|s| *s = 0.0);
        for r in 0..self.count() {
            if !self.enabled[r] {
                continue;
            }
            let v = self.excess(r, u);
            let k = self.slack_of(r);
            out[k] = out[k].max(v);
        }
    }

    /// a·u of row `r`.
    fn value(&self, r: usize, u: &[f64]) -> f64 {
        let mut v = 0.0;
        for j in 0..self.coeffs.ncols() {
            v += self.coeffs[(r, j)] * u[j];
        }
        v
    }

    /// a·u − (b + offset) of row `r`: > 0 where u violates the tightened row.
    fn excess(&self, r: usize, u: &[f64]) -> f64 {
        let mut v = -(self.bounds[r] + self.bound_offset);
        for j in 0..self.coeffs.ncols() {
            v += self.coeffs[(r, j)] * u[j];
        }
        v
    }

    /// Does u meet every enabled row at the bound `rows` names?
    pub(super) fn met_by(&self, u: &[f64], rows: Level1Rows) -> bool {
        for r in 0..self.count() {
            if !self.enabled[r] {
                continue;
            }
            let v = self.value(r, u);
            let mut bound = self.bounds[r] + self.bound_offset;
            if rows == Level1Rows::WithMinViolation {
                bound += self.min_violation[self.slack_of(r)];
            }
            if !(v <= bound) {
                return false;
            }
        }
        true
    }

    /// Grows s* where B + s* rounds below a·u, so that u passes the exact test `a·u ≤ B + s*` of
    /// the levels below.
    pub(super) fn cover_rounding(&mut self, u: &[f64]) {
        for r in 0..self.count() {
            if !self.enabled[r] {
                continue;
            }
            let v = self.value(r, u);
            let bound = self.bounds[r] + self.bound_offset;
            let k = self.slack_of(r);
            if !(v <= bound + self.min_violation[k]) {
                self.min_violation[k] = v - bound + 4.0 * f64::EPSILON * (v.abs() + bound.abs());
            }
        }
    }

    /// Whether some slack's lower bound is > 0: a joint whose two rows conflict
    /// (a·u ≤ B⁺ + s and −a·u ≤ B⁻ + s with B⁺ + B⁻ < 0) needs s ≥ −(B⁺ + B⁻)/2 whatever u, so
    /// s* > 0 for certain.
    pub(super) fn slack_certainly_positive(&self) -> bool {
        let n = self.qdd_lo.len();
        let mut any = false;
        for k in 0..n {
            if !(self.enabled[k] && self.enabled[n + k]) {
                continue;
            }
            let sum = self.bounds[k] + self.bounds[n + k] + 2.0 * self.bound_offset;
            if sum < 0.0 {
                any = true;
            }
        }
        any
    }

    /// Moves u onto the rows it violates (minimum-norm correction, rows aimed at `target`
    /// inside their bound), then clamps into the box shrunk by `shrink`; two passes. A
    /// heuristic that only produces a candidate point; feasibility is checked by the caller.
    pub(super) fn project(&mut self, scaling: &Scaling, u: &mut [f64], shrink: f64, target: f64) {
        let n = self.qdd_lo.len();
        for _pass in 0..2 {
            let mut k = 0;
            for r in 0..self.count() {
                if !self.enabled[r] {
                    continue;
                }
                let v = self.excess(r, u);
                if v > -target {
                    for j in 0..n {
                        self.violated_rows[(k, j)] = self.coeffs[(r, j)];
                    }
                    self.violated_residual[k] = v + target;
                    k += 1;
                }
            }
            if k == 0 {
                return;
            }
            for a in 0..k {
                for b in 0..k {
                    let mut g = if a == b { 1e-12 } else { 0.0 };
                    for j in 0..n {
                        g += self.violated_rows[(a, j)] * self.violated_rows[(b, j)];
                    }
                    self.violated_gram[(a, b)] = g;
                }
            }
            if !cholesky(&mut self.violated_gram, k) {
                return;
            }
            cholesky_solve(&self.violated_gram, k, &mut self.violated_residual[..k]);
            for j in 0..n {
                let mut d = 0.0;
                for a in 0..k {
                    d += self.violated_rows[(a, j)] * self.violated_residual[a];
                }
                u[j] -= d;
            }
            scaling.clamp_u(u, shrink);
        }
    }

    /// Writes the rows into a QP's A and b from row `row0` on, in the form `form` says; a row
    /// that is disabled is written as the vacuous 0·u ≤ 1.
    pub(super) fn write(&self, a: &mut DMatrix<f64>, b: &mut [f64], row0: usize, form: RowForm) {
        let n = self.qdd_lo.len();
        for r in 0..self.count() {
            let row = row0 + r;
            if !self.enabled[r] {
                for j in 0..n {
                    a[(row, j)] = 0.0;
                }
                b[row] = 1.0;
                continue;
            }
            for j in 0..n {
                a[(row, j)] = self.coeffs[(r, j)];
            }
            let bound = self.bounds[r] + self.bound_offset;
            b[row] = match form {
                RowForm::WithSlack { scale } => {
                    a[(row, n + self.slack_of(r))] = -scale;
                    bound
                }
                RowForm::Relaxed { extra } => {
                    let kept = self.min_violation[self.slack_of(r)];
                    bound + kept * (1.0 + self.margin_ratio * extra) + extra
                }
            };
        }
    }
}
