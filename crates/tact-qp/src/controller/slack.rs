//! Level 1 when s* > 0, exactly and without Clarabel where a certificate exists.
//!
//! s* is unique (the objective Σ(½s² + s) is strictly convex in s) and the level's point u only
//! has to attain it, so two certificates suffice, tried in this order:
//!
//! 1. **A lower bound attained.** A joint whose two rows conflict (a·u ≤ B⁺ + s and −a·u ≤ B⁻ + s
//!    with B⁺ + B⁻ < 0: a joint too fast to stop within its position limit in one step) needs
//!    s ≥ g = −(B⁺ + B⁻)/2 whatever u, every other slack s ≥ 0; the objective increases in each
//!    slack, so a point of the box that meets every row with these slacks (the two rows of a
//!    conflicting joint then meet as the equality a·u = (B⁺ − B⁻)/2) proves s* = g. It is looked
//!    for by the exact projection of the closed-form torque onto that set.
//! 2. **The level's KKT conditions.** Otherwise the active-set path on the level's QP with a
//!    small proximal term δ/2‖u − u_c‖² (strictly convex, so `crate::active` applies) finds the
//!    working set, and the level's own QP (δ = 0) is solved on it (`crate::kkt`; where the
//!    working rows leave part of u free, a point of the optimal set nearest the proximal point)
//!    and accepted only when every KKT condition of the level holds to 1e-9.
//!
//! Either way s* is taken as the larger of the certified value and the rows' violation at u (as
//! after Clarabel), so u meets every row relaxed by s* exactly.

use nalgebra::DMatrix;

use super::candidates::{Level1Rows, PROJECTION_STEPS, SafetyRow, fill_projection_rows};
use super::prepare::Prepared;
use crate::active::ActiveSet;
use crate::qp::DenseQp;

/// Weight δ of the proximal term of certificate 2 (the objective's slack diagonal is 1): small
/// enough that it does not move the working set off the optimum's (the multipliers are ≥ 1 on
/// the violated rows, δ‖u − u_c‖ ≤ 2δ√n; on the recordings 1e-3 missed a third of the cases that
/// 1e-5 finds), large enough for the active-set path's factorisations.
const PROXIMAL: f64 = 1e-5;
/// Proximal rounds (each centred on the last round's point) before Clarabel.
const PROXIMAL_ROUNDS: usize = 2;
/// ε of the exact KKT solve of certificate 2 (see `ExactKkt::solve`).
pub(super) const EXACT_PROXIMAL: f64 = 1e-8;
/// Working-set changes of certificate 2 (from the guess at u = 0, s = 0: the rows and box sides
/// of the vertex the guess lacks, and the rows it has wrong).
const VERTEX_STEPS: usize = 48;

/// Scratch of certificate 1.
pub(super) struct SlackScratch {
    /// The lower bound g of each slack (n joints + barrier).
    lower: Vec<f64>,
    /// The rows' violation at a point, per slack.
    violation: Vec<f64>,
    /// The projection min ½‖u − u_c‖²: P = I, q, rows (n equalities, box 2n, level-1 rows
    /// 2n + 1) and its active-set path.
    p: DMatrix<f64>,
    q: Vec<f64>,
    a: DMatrix<f64>,
    b: Vec<f64>,
    projection: ActiveSet,
}

impl SlackScratch {
    pub(super) fn new(n: usize) -> Self {
        let rows = 5 * n + 1;
        Self {
            lower: vec![0.0; n + 1],
            violation: vec![0.0; n + 1],
            p: DMatrix::identity(n, n),
            q: vec![0.0; n],
            a: DMatrix::zeros(rows, n),
            b: vec![0.0; rows],
            projection: ActiveSet::new(n, rows),
        }
    }
}

impl Prepared {
    /// The lower bounds g of certificate 1 into `slack.lower`; true when one is > 0 (s* > 0 for
    /// certain).
    pub(super) fn slack_lower_bounds(&mut self) -> bool {
        let n = self.n;
        let (hard, lower) = (&self.hard, &mut self.slack.lower);
        let mut any = false;
        lower.iter_mut().for_each(|v| *v = 0.0);
        for k in 0..n {
            if !(hard.enabled[k] && hard.enabled[n + k]) {
                continue;
            }
            let sum = hard.bounds[k] + hard.bounds[n + k] + 2.0 * hard.bound_offset;
            if sum < 0.0 {
                lower[k] = -0.5 * sum;
                any = true;
            }
        }
        any
    }

    /// Certificate 1: a point of the box shrunk by `shrink` meeting every level-1 row relaxed by
    /// the lower bounds, nearest to `tau`'s u. True: `u` holds it and s* is set.
    pub(super) fn attain_lower_bounds(&mut self, tau: &[f64], u: &mut [f64], shrink: f64) -> bool {
        let n = self.n;
        let (hard, scaling, work) = (&self.hard, &self.scaling, &mut self.slack);
        scaling.u_of_tau_lenient(tau, u);
        scaling.clamp_u(u, shrink);
        for j in 0..n {
            work.q[j] = -u[j];
        }
        let (a, b) = (&mut work.a, &mut work.b);
        a.fill(0.0);
        for k in 0..n {
            b[k] = 0.0;
            if work.lower[k] > 0.0 {
                // a·u ≤ B⁺ + g and −a·u ≤ B⁻ + g: a·u = (B⁺ − B⁻)/2.
                for j in 0..n {
                    a[(k, j)] = hard.coeffs[(k, j)];
                }
                b[k] = 0.5 * (hard.bounds[k] - hard.bounds[n + k]);
            }
        }
        fill_projection_rows(hard, scaling, a, b, n, shrink, Some(&work.lower));
        // From no guess, so that the point depends on the cycle's data alone (see `hard_vertex`).
        work.projection.clear_guess();
        let solved = work
            .projection
            .solve(&work.p, &work.q, a, b, n, PROJECTION_STEPS);
        if !solved {
            return false;
        }
        u.copy_from_slice(&work.projection.x);
        self.set_min_violation(u, None);
        self.feasible(u, shrink, Level1Rows::WithMinViolation, SafetyRow::Ignored)
    }

    /// s* per slack: the rows' violation at `u`, at least the certified slacks `s` (or the
    /// lower bounds of certificate 1), at least 0.
    fn set_min_violation(&mut self, u: &[f64], s: Option<&[f64]>) {
        let n = self.n;
        let (hard, work) = (&mut self.hard, &mut self.slack);
        hard.violation(u, &mut work.violation);
        for k in 0..=n {
            let certified = match s {
                Some(s) => s[k],
                None => work.lower[k],
            };
            hard.min_violation[k] = work.violation[k].max(certified).max(0.0);
        }
        // v − B rounds: where B + s* would round below v, s* grows by the rounding, so that u
        // passes the exact test `v ≤ B + s*` of the levels below.
        for r in 0..hard.count() {
            if !hard.enabled[r] {
                continue;
            }
            let mut v = 0.0;
            for j in 0..n {
                v += hard.coeffs[(r, j)] * u[j];
            }
            let bound = hard.bounds[r] + hard.bound_offset;
            let k = hard.slack_of(r);
            if !(v <= bound + hard.min_violation[k]) {
                hard.min_violation[k] = v - bound + 4.0 * f64::EPSILON * (v.abs() + bound.abs());
            }
        }
    }
}

impl Prepared {
    /// Certificate 2's point: `u` = the optimum in `x` (n torques, then the slacks, found by
    /// [`minimal_violation_kkt`]) clamped into the box shrunk by `shrink`, s* set from it. True
    /// when the point meets every level-1 row relaxed by s*.
    pub(super) fn accept_vertex(&mut self, x: &[f64], u: &mut [f64], shrink: f64) -> bool {
        let n = self.n;
        u.copy_from_slice(&x[..n]);
        self.scaling.clamp_u(u, shrink);
        self.set_min_violation(u, Some(&x[n..]));
        self.feasible(u, shrink, Level1Rows::WithMinViolation, SafetyRow::Ignored)
    }
}

/// Certificate 2 on a minimal-violation QP whose data are written (variables u (n), then the
/// slacks; P zero on u): the active-set path with the proximal term from the guess at the origin
/// (each slack's most demanding row at u = 0), centred on u = 0, then the QP's own KKT system on
/// its working set. True: [`DenseQp::x`] is an optimum. `centre` (n) is scratch. The QP's data
/// are as on entry.
pub(super) fn minimal_violation_kkt(qp: &mut DenseQp, n: usize, centre: &mut [f64]) -> bool {
    qp.guess_at_origin(n);
    centre.iter_mut().for_each(|v| *v = 0.0);
    for _ in 0..PROXIMAL_ROUNDS {
        for j in 0..n {
            qp.p[(j, j)] = PROXIMAL;
            qp.q[j] = -PROXIMAL * centre[j];
        }
        let found = qp.solve_active_set(0, VERTEX_STEPS);
        for j in 0..n {
            qp.p[(j, j)] = 0.0;
            qp.q[j] = 0.0;
        }
        if !found {
            return false;
        }
        // Centred on the proximal point, which lies within O(δ) of the optimal set: exact at a
        // vertex, and where the working rows leave u free (the optimum is then a set) a point of
        // that set to a stationarity residual of ε·O(δ).
        centre.copy_from_slice(&qp.x()[..n]);
        if qp.solve_exact_on_guess(0, Some((EXACT_PROXIMAL, centre))) {
            return true;
        }
    }
    false
}
