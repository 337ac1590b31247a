//! The torque box of the cycle and the scaled variable u that every QP works in.
//!
//! The box is the torque box ∩ the rate box around τ_prev. Clarabel works on τ = c + w ∘ u, with
//! c and w the centre and half-width of the box, so that the box is u ∈ [−1, 1] whatever the
//! joint's torque range (a side without bound uses [`crate::QpSettings::torque_scale`] as w):
//! joints of 80 N·m and 1 N·m then weigh alike in the solver's tolerances. With
//! q̈ = M⁻¹(τ − h), accelerations are affine in u: q̈ = d0 + T u.

use nalgebra::{DMatrix, DVector};

use super::{Prepared, Scratch};
use crate::input::CycleInput;
use crate::problem::QpProblem;

/// The box and the maps between τ, u and q̈.
pub(super) struct Scaling {
    /// The box of this cycle, torque box ∩ rate box [N·m].
    tau_lo: Vec<f64>,
    tau_hi: Vec<f64>,
    /// c and w of τ = c + w ∘ u.
    centre: Vec<f64>,
    half_width: Vec<f64>,
    /// The box over u: −1, 0 or −∞, and 1, 0 or +∞.
    u_lo: Vec<f64>,
    u_hi: Vec<f64>,
    /// T of q̈ = d0 + T u: M⁻¹ diag(w).
    pub(super) qdd_per_u: DMatrix<f64>,
    /// d0 of q̈ = d0 + T u: M⁻¹(c − h), the acceleration at the box centre.
    pub(super) qdd_at_centre: Vec<f64>,
}

impl Scaling {
    pub(super) fn new(n: usize) -> Self {
        let v = |k| vec![0.0; k];
        Self {
            tau_lo: v(n),
            tau_hi: v(n),
            centre: v(n),
            half_width: v(n),
            u_lo: v(n),
            u_hi: v(n),
            qdd_per_u: DMatrix::zeros(n, n),
            qdd_at_centre: v(n),
        }
    }

    /// Sets the box and the scaling from the torque and rate limits (Δτ_max = τ̇_max·dt); true
    /// when the two boxes do not meet (τ_prev outside the torque box by more than Δτ_max) and the
    /// torque box won.
    pub(super) fn set_box(
        &mut self,
        problem: &QpProblem,
        input: &CycleInput,
        torque_scale: f64,
    ) -> bool {
        let mut relaxed = false;
        for i in 0..self.centre.len() {
            let (tmin, tmax) = (problem.tau_min[i], problem.tau_max[i]);
            let (tp, d) = (input.tau_prev[i], problem.dtau_max(i));
            let (mut lo, mut hi) = (tmin.max(tp - d), tmax.min(tp + d));
            if lo > hi {
                // The torque limit is the actuator's; the rate limit only smooths.
                relaxed = true;
                if tp > tmax {
                    (lo, hi) = (tmax, tmax);
                } else {
                    (lo, hi) = (tmin, tmin);
                }
            }
            self.tau_lo[i] = lo;
            self.tau_hi[i] = hi;
            match (lo.is_finite(), hi.is_finite()) {
                (true, true) => {
                    self.centre[i] = 0.5 * (lo + hi);
                    self.half_width[i] = 0.5 * (hi - lo);
                    self.u_lo[i] = -1.0;
                    self.u_hi[i] = 1.0;
                }
                (true, false) => {
                    self.centre[i] = lo;
                    self.half_width[i] = torque_scale;
                    self.u_lo[i] = 0.0;
                    self.u_hi[i] = f64::INFINITY;
                }
                (false, true) => {
                    self.centre[i] = hi;
                    self.half_width[i] = torque_scale;
                    self.u_lo[i] = f64::NEG_INFINITY;
                    self.u_hi[i] = 0.0;
                }
                (false, false) => {
                    // Centred on h: u = 0 is then the torque that holds the arm still.
                    self.centre[i] = input.bias[i];
                    self.half_width[i] = torque_scale;
                    self.u_lo[i] = f64::NEG_INFINITY;
                    self.u_hi[i] = f64::INFINITY;
                }
            }
        }
        relaxed
    }

    /// T = M⁻¹ diag(w) and d0 = M⁻¹(c − h).
    pub(super) fn set_acceleration_map(&mut self, mass_inv: &DMatrix<f64>, bias: &DVector<f64>) {
        let n = self.centre.len();
        for i in 0..n {
            for j in 0..n {
                self.qdd_per_u[(i, j)] = mass_inv[(i, j)] * self.half_width[j];
            }
        }
        for i in 0..n {
            let mut acc = 0.0;
            for j in 0..n {
                acc += mass_inv[(i, j)] * (self.centre[j] - bias[j]);
            }
            self.qdd_at_centre[i] = acc;
        }
    }

    /// τ = c + w ∘ u.
    pub(super) fn tau_of_u(&self, u: &[f64], tau: &mut [f64]) {
        for i in 0..self.centre.len() {
            tau[i] = self.centre[i] + self.half_width[i] * u[i];
        }
    }

    /// u of a torque; false when a joint with a zero-width box is asked another torque.
    pub(super) fn u_of_tau(&self, tau: &[f64], u: &mut [f64]) -> bool {
        for i in 0..self.centre.len() {
            if self.half_width[i] > 0.0 {
                u[i] = (tau[i] - self.centre[i]) / self.half_width[i];
            } else {
                if tau[i] != self.centre[i] {
                    return false;
                }
                u[i] = 0.0;
            }
        }
        true
    }

    /// u of a torque, with u = 0 for joints whose box has zero width.
    pub(super) fn u_of_tau_lenient(&self, tau: &[f64], u: &mut [f64]) {
        for i in 0..self.centre.len() {
            u[i] = if self.half_width[i] > 0.0 {
                (tau[i] - self.centre[i]) / self.half_width[i]
            } else {
                0.0
            };
        }
    }

    /// Entry j of a row a over q̈ written over u, (a T)_j = Σ_l a_l T_lj (a_l = `row(l)`).
    pub(super) fn row_over_u(&self, row: impl Fn(usize) -> f64, j: usize) -> f64 {
        let mut v = 0.0;
        for l in 0..self.centre.len() {
            v += row(l) * self.qdd_per_u[(l, j)];
        }
        v
    }

    /// q̈ = d0 + T u.
    pub(super) fn qdd_of_u(&self, u: &[f64], qdd: &mut [f64]) {
        let n = self.centre.len();
        for i in 0..n {
            let mut s = self.qdd_at_centre[i];
            for j in 0..n {
                s += self.qdd_per_u[(i, j)] * u[j];
            }
            qdd[i] = s;
        }
    }

    /// Whether u lies in the box shrunk by `shrink` (joints with a zero-width box are not
    /// tested: their u is 0 by construction).
    pub(super) fn contains(&self, u: &[f64], shrink: f64) -> bool {
        for i in 0..self.centre.len() {
            if self.half_width[i] == 0.0 {
                continue;
            }
            if self.u_hi[i].is_finite() && u[i] > self.u_hi[i] - shrink {
                return false;
            }
            if self.u_lo[i].is_finite() && u[i] < self.u_lo[i] + shrink {
                return false;
            }
        }
        true
    }

    /// Box rows at `row0` (2n rows) of a QP's A and b: u ≤ u_hi − shrink, −u ≤ −(u_lo + shrink);
    /// vacuous (0 ≤ 1) where the side is unbounded.
    pub(super) fn write_box(&self, a: &mut DMatrix<f64>, b: &mut [f64], row0: usize, shrink: f64) {
        let n = self.u_hi.len();
        for i in 0..n {
            if self.u_hi[i].is_finite() {
                a[(row0 + i, i)] = 1.0;
                b[row0 + i] = self.u_hi[i] - shrink;
            } else {
                a[(row0 + i, i)] = 0.0;
                b[row0 + i] = 1.0;
            }
            if self.u_lo[i].is_finite() {
                a[(row0 + n + i, i)] = -1.0;
                b[row0 + n + i] = -(self.u_lo[i] + shrink);
            } else {
                a[(row0 + n + i, i)] = 0.0;
                b[row0 + n + i] = 1.0;
            }
        }
    }

    /// c and w of τ = c + w ∘ u.
    pub(super) fn torque_map(&self) -> (&[f64], &[f64]) {
        (&self.centre, &self.half_width)
    }

    /// τ clamped onto the box of joint `i`.
    pub(super) fn clamp_tau(&self, i: usize, tau: f64) -> f64 {
        tau.max(self.tau_lo[i]).min(self.tau_hi[i])
    }

    /// Clamps u into the box shrunk by `shrink`.
    pub(super) fn clamp_u(&self, u: &mut [f64], shrink: f64) {
        for i in 0..self.centre.len() {
            if self.u_hi[i].is_finite() {
                u[i] = u[i].min(self.u_hi[i] - shrink);
            }
            if self.u_lo[i].is_finite() {
                u[i] = u[i].max(self.u_lo[i] + shrink);
            }
        }
    }

    /// Smallest and largest value of the row a·u over the box (a_j = `coeff(j)`): a row that the
    /// box already satisfies is left out of the QPs.
    pub(super) fn row_range(&self, coeff: impl Fn(usize) -> f64) -> (f64, f64) {
        let (mut lo, mut hi) = (0.0, 0.0);
        for j in 0..self.centre.len() {
            let a = coeff(j);
            if a > 0.0 {
                hi += a * self.u_hi[j];
                lo += a * self.u_lo[j];
            } else if a < 0.0 {
                hi += a * self.u_lo[j];
                lo += a * self.u_hi[j];
            }
        }
        (lo, hi)
    }
}

/// `scratch.tau` = M `scratch.qdd` + h, through the cycle's factor M = L Lᵀ.
pub(super) fn tau_from_qdd(prep: &Prepared, scratch: &mut Scratch) {
    let n = prep.n;
    let (factor, scaling) = (&prep.dynamics.mass_factor, &prep.scaling);
    // τ − c = M (q̈ − d0)  since q̈ = M⁻¹(τ − h) and d0 = M⁻¹(c − h).
    let shifted = &mut scratch.work_joints;
    for i in 0..n {
        shifted[i] = scratch.qdd[i] - scaling.qdd_at_centre[i];
    }
    // y = Lᵀ (q̈ − d0), then τ − c = L y.
    let y = &mut scratch.work_rows;
    for i in 0..n {
        let mut s = 0.0;
        for k in i..n {
            s += factor[(k, i)] * shifted[k];
        }
        y[i] = s;
    }
    for i in 0..n {
        let mut s = 0.0;
        for k in 0..=i {
            s += factor[(i, k)] * y[k];
        }
        scratch.tau[i] = scaling.centre[i] + s;
    }
}
