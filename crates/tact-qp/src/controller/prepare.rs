//! Per-cycle preparation: input checks, the factorisation of M, and the order in which the other
//! preparation steps ([`super::scaling`], [`super::limits`], [`super::objectives`]) run.
//!
//! Every check happens before anything is solved, so that a bad input gives the fallback torque
//! and never a half-solved one: non-finite values give [`FallbackKind::NonFiniteInput`],
//! inconsistent ones (buffers of the wrong size, an M or W_T that is not symmetric positive
//! definite, an enabled barrier without a normal) [`FallbackKind::InvalidInput`]. The problem's
//! constants (limits, step, gains) were checked once, in [`super::QpController::new`].

use nalgebra::{DMatrix, DVector};

use super::{Model, Workspace};
use crate::dense::{cholesky, is_symmetric};
use crate::input::CycleInput;
use crate::telemetry::FallbackKind;

/// The joint-space inertia of this cycle.
pub(super) struct Dynamics {
    /// M.
    pub(super) mass: DMatrix<f64>,
    /// Its Cholesky factor L, M = L Lᵀ (lower triangle).
    pub(super) mass_factor: DMatrix<f64>,
    /// M⁻¹.
    mass_inv: DMatrix<f64>,
    /// L⁻¹ (lower triangle), the way to M⁻¹ = L⁻ᵀ L⁻¹.
    factor_inv: DMatrix<f64>,
}

/// Checks the input and derives from it everything the resolutions need.
pub(super) fn run(m: &Model, ws: &mut Workspace, input: &CycleInput) -> Result<(), FallbackKind> {
    let settings = &m.settings;
    let prep = &mut ws.prep;
    let (n, task_dim) = (prep.n, prep.task_dim);
    prep.one_sided.on = false;
    prep.one_sided.min_violation = 0.0;
    prep.hard.margin_ratio = settings.tolerances.violation_margin / settings.tolerances.soft_margin;
    if !input.has_shape(n, task_dim) || input.barrier.points.len() != prep.hard.points() {
        return Err(FallbackKind::InvalidInput);
    }
    if !is_finite(input) {
        return Err(FallbackKind::NonFiniteInput);
    }
    let invalid = FallbackKind::InvalidInput;
    if !prep.dynamics.factor(&input.mass, n) {
        return Err(invalid);
    }
    if !prep
        .objectives
        .factor_task_weight(&input.task.weight, task_dim)
    {
        return Err(invalid);
    }
    let problem = &m.problem;
    if prep.scaling.set_box(problem, input, settings.torque_scale) {
        ws.telemetry.rate_limit_relaxed = true;
    }
    prep.scaling
        .set_acceleration_map(&prep.dynamics.mass_inv, &input.bias);
    prep.hard.set_acceleration_bounds(
        problem,
        input,
        settings.joint_limits,
        &prep.dynamics.mass_inv,
    );
    prep.hard.set_joint_rows(&prep.scaling);
    if !prep.hard.set_barrier_rows(problem, input, &prep.scaling) {
        return Err(invalid);
    }
    prep.set_objectives(problem, input, settings);
    prep.hard.min_violation.iter_mut().for_each(|v| *v = 0.0);
    prep.tau_prev.copy_from_slice(input.tau_prev.as_slice());
    prep.bias.copy_from_slice(input.bias.as_slice());
    Ok(())
}

impl Dynamics {
    pub(super) fn new(n: usize) -> Self {
        let m = || DMatrix::zeros(n, n);
        Self {
            mass: m(),
            mass_factor: m(),
            mass_inv: m(),
            factor_inv: m(),
        }
    }

    /// M = L Lᵀ and M⁻¹; false when M is not symmetric positive definite.
    fn factor(&mut self, mass: &DMatrix<f64>, n: usize) -> bool {
        let scale = (0..n).fold(0.0f64, |a, i| a.max(mass[(i, i)].abs()));
        if !is_symmetric(mass, n, 1e-8) || scale <= 0.0 {
            return false;
        }
        self.mass_factor.copy_from(mass);
        if !cholesky(&mut self.mass_factor, n) {
            return false;
        }
        // M⁻¹ = L⁻ᵀ L⁻¹ from the triangular inverse: a third of the work of n solves with L.
        let (l, li) = (&self.mass_factor, &mut self.factor_inv);
        for j in 0..n {
            li[(j, j)] = 1.0 / l[(j, j)];
            for i in (j + 1)..n {
                let mut s = 0.0;
                for k in j..i {
                    s += l[(i, k)] * li[(k, j)];
                }
                li[(i, j)] = -s / l[(i, i)];
            }
        }
        for j in 0..n {
            for i in j..n {
                let mut s = 0.0;
                for k in i..n {
                    s += li[(k, i)] * li[(k, j)];
                }
                self.mass_inv[(i, j)] = s;
                self.mass_inv[(j, i)] = s;
            }
        }
        self.mass.copy_from(mass);
        true
    }
}

/// Every value the cycle reads is finite; the barrier is only read when it is enabled.
fn is_finite(input: &CycleInput) -> bool {
    let finite = |v: &DVector<f64>| v.iter().all(|x| x.is_finite());
    let finite_matrix = |v: &DMatrix<f64>| v.iter().all(|x| x.is_finite());
    let state = finite_matrix(&input.mass)
        && finite(&input.bias)
        && finite(&input.q)
        && finite(&input.qdot)
        && finite(&input.tau_prev)
        && finite_matrix(&input.task.jacobian)
        && finite(&input.task.jdot_qdot)
        && finite(&input.task.acc_des)
        && finite_matrix(&input.task.weight)
        && finite_matrix(&input.safety.jacobian)
        && finite(&input.safety.jdot_qdot)
        && finite(&input.safety.acc_des)
        && finite(&input.safety.direction)
        && input.safety.activity.is_finite()
        && finite(&input.posture.q_rest);
    let b = &input.barrier;
    let barrier =
        !b.enabled || (b.distance.is_finite() && finite(&b.normal) && finite(&b.head_velocity));
    let points = !b.enabled
        || b.points.iter().all(|p| {
            !p.enabled
                || (p.distance.is_finite()
                    && p.min_distance.is_finite()
                    && finite(&p.normal)
                    && finite_matrix(&p.jacobian)
                    && finite(&p.jdot_qdot)
                    && finite(&p.obstacle_velocity))
        });
    state && barrier && points
}
